# SPDX-License-Identifier: MIT
"""O.bodies as the mirror of a polyell engine: one YADE body per particle, plus the walls.

Frames. polyell's state is (centroid, q_shape) with q_shape: shape frame -> world. Every particle
is a PolyEllipsoid body (the polyell YADE plugin's Shape), whose frame is its principal frame
with the origin at the centroid, so

    body.state.pos = centroid,    body.state.ori = q_shape (x) q_sb,

where q_sb = PolyEllipsoid.principalOri (body frame -> shape frame, constant per particle).
The physics stays in polyell's engine, so mirror bodies are non-dynamic and no YADE engine but
polyell's driver may move them (YADE's own loop with these bodies: polyell.yade.engines()).

Mass = density x exact volume; inertia = density x exact principal moments, expressed on
the body axes. The mapping (body ids, semi-axes, q_sb, walls) is stored as JSON in
O.tags["polyell"], so a scene saved with O.save() can be reattached after O.load().
"""
from __future__ import annotations

import json
import math

import numpy as np

from polyell.yade_bridge import frames

__all__ = ["Mirror", "TAG", "body", "centroid_pose", "make_material", "shape_pose"]

TAG = "polyell"


def make_material(density: float, young: float, poisson: float, friction: float, label: str = ""):
    """A YADE FrictMat (friction coefficient -> frictionAngle = atan(friction)), added to O."""
    from yade import wrapper  # noqa: PLC0415

    for name, v, ok in (("density", density, density > 0), ("young", young, young > 0),
                        ("poisson", poisson, -1 < poisson < 0.5), ("friction", friction, friction >= 0)):
        if not (math.isfinite(v) and ok):
            raise ValueError(f"material {name} is out of range, got {v!r}")
    mat = wrapper.FrictMat(density=density, young=young, poisson=poisson,
                           frictionAngle=math.atan(friction), label=label)
    wrapper.Omega().materials.append(mat)
    return mat


def _finite(name, value, shape):
    v = np.asarray(value, float)
    if v.shape != shape or not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be {len(v.ravel()) if v.ndim else 1} finite numbers of shape "
                         f"{shape}, got {value!r}")
    return v


def body(semi_axes, center, orientation=(1.0, 0.0, 0.0, 0.0), material=None, fixed=False,
         color=None):
    """A YADE Body with a PolyEllipsoid shape (the polyell YADE plugin's class).

    semi_axes: (x+, x-, y+, y-, z+, z-), m; center: the CENTROID, m (as in packing.csv);
    orientation: unit quaternion (w, x, y, z), shape frame -> world; material: a YADE Material,
    its label or id (None: the last one in O.materials, else yade.utils.defaultMaterial()).
    Mass = density x volume, State.inertia = density x principal moments, State.ori = the
    principal frame -> world, aspherical unless a sphere. fixed: all six DOFs blocked. ValueError
    names a bad value."""
    from yade import utils  # noqa: PLC0415
    from yade.minieigenHP import Vector6  # noqa: PLC0415

    from polyell.yade_bridge.plugin import require_plugin  # noqa: PLC0415

    wrapper = require_plugin()
    a = _finite("semi_axes", semi_axes, (6,))
    c = _finite("center", center, (3,))
    q = _finite("orientation", orientation, (4,))
    nq = float(np.linalg.norm(q))
    if not nq > 1e-12:
        raise ValueError(f"orientation must be a non-zero quaternion (w, x, y, z), got {orientation!r}")
    shape = wrapper.PolyEllipsoid(semiAxes=Vector6(*map(float, a)))  # ValueError names a bad axis
    if color is not None:
        shape.color = frames.to_vector3(color)
    b = wrapper.Body()
    b.shape = shape
    utils._commonBodySetup(b, shape.volume, shape.principalInertia,
                           -1 if material is None else material, pos=frames.to_vector3(c),
                           fixed=fixed)
    b.aspherical = bool(np.ptp(a) > 0)  # a sphere's rotation needs no aspherical integrator
    q_p = frames.from_quaternions([shape.principalOri])[0]  # principal -> shape
    b.state.ori = b.state.refOri = frames.to_quaternion(frames.quat_mul(q / nq, q_p))
    return b


def centroid_pose(b):
    """(centroid (3,), q_shape (4,): shape frame -> world) of a PolyEllipsoid body: a
    packing.csv row's pose."""
    ori = frames.from_quaternions([b.state.ori])[0]
    q_p = frames.from_quaternions([b.shape.principalOri])[0]
    q = frames.quat_mul(ori, frames.quat_conj(q_p))
    return frames.from_vectors([b.state.pos])[0], q / np.linalg.norm(q)


def shape_pose(b):
    """(origin (3,): where the octants meet, world; q_shape (4,): shape frame -> world) of a
    PolyEllipsoid body."""
    centroid, q = centroid_pose(b)
    offset = frames.from_vectors([b.shape.centroid])[0]
    return centroid - frames.quat_to_matrix(q) @ offset, q


class Mirror:
    """The YADE bodies of one polyell scene (particles in engine order, then walls)."""

    def __init__(self, semi_axes, density: float, material, color=(0.85, 0.6, 0.3)):
        from polyell import PolyEllipsoid  # noqa: PLC0415

        self.semi_axes = np.asarray(semi_axes, float).reshape(-1, 6)
        self.density = float(density)
        self.material = material
        self.color = tuple(color)
        self.shapes = [PolyEllipsoid(a) for a in self.semi_axes]
        self.body_ids = np.full(len(self.semi_axes), -1, dtype=np.int64)
        self.body_to_shape = np.tile([1.0, 0.0, 0.0, 0.0], (len(self.semi_axes), 1))
        self.wall_ids: list[int] = []
        self.container = None
        self._wall_thickness = None
        self._open_top = True
        # What was last written, to tell user edits apart from our own writes.
        self._written_pos = None
        self._written_ori = None

    @property
    def n(self) -> int:
        return len(self.semi_axes)

    # ------------------------------------------------------------------ building

    def build(self, positions, orientations, velocities=None, angular_velocities=None) -> None:
        """Append one body per particle to O.bodies (centroids, q_shape: shape -> world)."""
        from yade import wrapper  # noqa: PLC0415

        O = wrapper.Omega()
        positions = np.asarray(positions, float).reshape(self.n, 3)
        orientations = np.asarray(orientations, float).reshape(self.n, 4)
        bodies = []
        for k, shape in enumerate(self.shapes):
            b, q_sb = self._body(shape, wrapper)
            self.body_to_shape[k] = q_sb
            bodies.append(b)
        ids = O.bodies.append(bodies)
        self.body_ids[:] = ids
        self.write(positions, orientations, velocities, angular_velocities)

    def _body(self, shape, wrapper):
        """A PolyEllipsoid body of the particle (at the origin; write() places it) and q_sb."""
        b = body(shape.semi_axes, (0.0, 0.0, 0.0), material=self.material, color=self.color)
        b.dynamic = False
        q_sb = frames.from_quaternions([b.shape.principalOri])[0]  # body (principal) -> shape
        b.state.mass = self.density * float(shape.volume)
        b.state.inertia = frames.to_vector3(self.density * np.asarray(shape.principal_moments))
        return b, q_sb

    def add_container(self, lo, hi, thickness=None, open_top: bool = True) -> list[int]:
        """Box walls (YADE Box bodies, fixed, drawn as wire) around [lo, hi]; top left open."""
        from yade import utils  # noqa: PLC0415
        from yade import wrapper  # noqa: PLC0415

        self._wall_thickness = thickness
        self._open_top = open_top
        walls = [utils.box(center=c, extents=e, fixed=True, wire=True, color=(0.5, 0.5, 0.6),
                           material=self.material)
                 for c, e in self._wall_specs(lo, hi)]
        self.wall_ids = list(wrapper.Omega().bodies.append(walls))
        self.container = (np.asarray(lo, float).tolist(), np.asarray(hi, float).tolist())
        return self.wall_ids

    def _wall_specs(self, lo, hi):
        """(centre, half extents) of the floor, the four sides and (closed box) the lid."""
        lo, hi = np.asarray(lo, float), np.asarray(hi, float)
        size = hi - lo
        t = float(self._wall_thickness) if self._wall_thickness else 0.05 * float(size.min())
        c = 0.5 * (lo + hi)
        h = 0.5 * size
        specs = [((c[0], c[1], lo[2] - t / 2), (h[0] + t, h[1] + t, t / 2)),
                 ((lo[0] - t / 2, c[1], c[2]), (t / 2, h[1] + t, h[2])),
                 ((hi[0] + t / 2, c[1], c[2]), (t / 2, h[1] + t, h[2])),
                 ((c[0], lo[1] - t / 2, c[2]), (h[0], t / 2, h[2])),
                 ((c[0], hi[1] + t / 2, c[2]), (h[0], t / 2, h[2]))]
        if not self._open_top:
            specs.append(((c[0], c[1], hi[2] + t / 2), (h[0] + t, h[1] + t, t / 2)))
        return specs

    # ------------------------------------------------------------------ state transfer

    def _bodies(self, what: str):
        from yade import wrapper  # noqa: PLC0415

        O = wrapper.Omega()
        out = []
        missing = []
        for k, i in enumerate(self.body_ids):
            b = O.bodies[int(i)] if 0 <= i < len(O.bodies) else None
            if b is None:
                missing.append((k, int(i)))
            out.append(b)
        if missing:
            listed = ", ".join(f"body {i} (particle {k})" for k, i in missing[:5])
            more = f" and {len(missing) - 5} more" if len(missing) > 5 else ""
            raise DeletedBodiesError(
                f"polyell ({what}): {listed}{more} deleted from O.bodies, but polyell's engine "
                "still has these particles. Call polyell.yade.rebuild() to restart the engine "
                "from the bodies that remain, or re-create the scene.", [k for k, _ in missing])
        return out

    def write(self, positions, orientations, velocities=None, angular_velocities=None) -> None:
        """Engine state -> O.bodies (one batch; ~2 us per body and quantity)."""
        pos = np.asarray(positions, float).reshape(self.n, 3)
        ori = frames.quat_mul(np.asarray(orientations, float).reshape(self.n, 4), self.body_to_shape)
        ori /= np.linalg.norm(ori, axis=1)[:, None]
        bodies = self._bodies("syncing O.bodies")
        V3, Q = frames.to_vector3, frames.to_quaternion
        for k, b in enumerate(bodies):
            st = b.state
            st.pos = V3(pos[k])
            st.ori = Q(ori[k])
        if velocities is not None:
            vel = np.asarray(velocities, float).reshape(self.n, 3)
            ang = np.asarray(angular_velocities, float).reshape(self.n, 3)
            for k, b in enumerate(bodies):
                b.state.vel = V3(vel[k])
                b.state.angVel = V3(ang[k])
        self._written_pos, self._written_ori = pos.copy(), ori.copy()

    def read(self):
        """O.bodies -> (centroids (n, 3), q_shape (n, 4), velocities, angular velocities)."""
        bodies = self._bodies("reading O.bodies")
        pos = frames.from_vectors(b.state.pos for b in bodies)
        ori_body = frames.from_quaternions(b.state.ori for b in bodies)
        vel = frames.from_vectors(b.state.vel for b in bodies)
        ang = frames.from_vectors(b.state.angVel for b in bodies)
        ori = frames.quat_mul(ori_body, frames.quat_conj(self.body_to_shape))
        ori /= np.linalg.norm(ori, axis=1)[:, None]
        return pos, ori, vel, ang, ori_body

    def edits(self, tolerance: float = 1e-9):
        """Indices of particles whose body the user moved or turned since our last write.

        Raises DeletedBodiesError when bodies were erased.
        """
        if self._written_pos is None:
            return np.zeros(0, np.int64), None
        pos, ori, vel, ang, ori_body = self.read()
        scale = max(float(self.semi_axes.max()), 1e-300)
        dpos = np.linalg.norm(pos - self._written_pos, axis=1) / scale
        dori = 1.0 - np.abs(np.einsum("ij,ij->i", ori_body, self._written_ori))
        moved = np.flatnonzero((dpos > tolerance) | (dori > tolerance))
        return moved, (pos, ori, vel, ang)

    # ------------------------------------------------------------------ persistence

    def save_tags(self, kind: str) -> None:
        """Store the particle <-> body mapping in O.tags (saved by O.save)."""
        from yade import wrapper  # noqa: PLC0415

        data = {"version": 1, "kind": kind, "density": self.density,
                "body_ids": self.body_ids.tolist(), "semi_axes": self.semi_axes.tolist(),
                "body_to_shape": self.body_to_shape.tolist(), "wall_ids": self.wall_ids,
                "container": self.container, "open_top": self._open_top}
        wrapper.Omega().tags[TAG] = json.dumps(data)

    @classmethod
    def from_tags(cls):
        """The Mirror of the scene in O (after O.load()); ValueError when there is none."""
        from yade import wrapper  # noqa: PLC0415

        O = wrapper.Omega()
        if TAG not in O.tags.keys():
            raise ValueError("this scene has no polyell particles (O.tags['polyell'] is absent)")
        data = json.loads(O.tags[TAG])
        ids = data["body_ids"]
        material = O.bodies[ids[0]].material if ids and O.bodies[ids[0]] is not None else None
        m = cls(data["semi_axes"], data["density"], material)
        m.body_ids[:] = ids
        m.body_to_shape[:] = data["body_to_shape"]
        m.wall_ids = list(data["wall_ids"])
        m.container = data["container"]
        m._open_top = data.get("open_top", True)
        pos, _, _, _, ori_body = m.read()
        m._written_pos, m._written_ori = pos, ori_body
        return m, data["kind"]

    def drop(self, particles) -> None:
        """Forget particles (after their bodies were deleted); keeps the others' order."""
        keep = np.setdiff1d(np.arange(self.n), np.asarray(particles, np.int64))
        self.semi_axes = self.semi_axes[keep]
        self.shapes = [self.shapes[k] for k in keep]
        self.body_ids = self.body_ids[keep]
        self.body_to_shape = self.body_to_shape[keep]
        if self._written_pos is not None:
            self._written_pos = self._written_pos[keep]
            self._written_ori = self._written_ori[keep]


class DeletedBodiesError(RuntimeError):
    """Bodies of polyell particles were erased from O.bodies; ``particles`` lists them."""

    def __init__(self, message: str, particles):
        super().__init__(message)
        self.particles = list(particles)
