# SPDX-License-Identifier: MIT
"""PolyEllipsoid bodies (the polyell YADE plugin's Shape) from polyell's particle terms, and back.

Frames. polyell's state is (centroid, q_shape) with q_shape: shape frame -> world (as in
packing.csv). A PolyEllipsoid body's frame is its principal frame with the origin at the
centroid, so

    body.state.pos = centroid,    body.state.ori = q_shape (x) PolyEllipsoid.principalOri,

principalOri being body (principal) frame -> shape frame, constant per particle. Mass = density x
exact volume; inertia = density x exact principal moments.
"""
from __future__ import annotations

import math

import numpy as np

from polyell.yade_bridge import frames

__all__ = ["MATERIAL_FIELDS", "bodies", "body", "centroid_pose", "centroid_poses", "frict_mat",
           "make_material", "resolved_material", "shape_pose"]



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


MATERIAL_FIELDS = ("density", "young", "poisson", "friction", "restitution", "local_damping",
                   "rolling_friction", "rolling_damping")


def resolved_material(material=None, **fields):
    """polyell.Material ``material`` (default Material()) with the fields that are not None
    replaced (ValueError naming a bad one)."""
    import polyell  # noqa: PLC0415

    m = polyell.Material() if material is None else material
    if not isinstance(m, polyell.Material):
        raise ValueError(f"material must be a polyell.Material, got {type(m).__name__}")
    return m.replace(**{k: v for k, v in fields.items() if v is not None})


def frict_mat(m, label: str = "polyell"):
    """The YADE FrictMat of polyell.Material m (elastic constants, friction, density), added
    to O.materials."""
    return make_material(density=m.density, young=m.young, poisson=m.poisson,
                         friction=m.friction, label=label)


def _finite(name, value, shape):
    v = np.asarray(value, float)
    if v.shape != shape or not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be {len(v.ravel()) if v.ndim else 1} finite numbers of shape "
                         f"{shape}, got {value!r}")
    return v


def _finite_rows(name, value, n, width):
    """value as an (n, width) float array; ValueError naming the shape or the first bad row."""
    v = np.asarray(value, float)
    if v.shape != (n, width):
        raise ValueError(f"{name} must be {n} rows of {width} numbers, got shape {v.shape}")
    bad = ~np.isfinite(v).all(axis=1)
    if bad.any():
        k = int(np.argmax(bad))
        raise ValueError(f"{name}[{k}] must be finite, got {v[k].tolist()}")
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
    a = _finite("semi_axes", semi_axes, (6,))
    c = _finite("center", center, (3,))
    q = _finite("orientation", orientation, (4,))
    nq = float(np.linalg.norm(q))
    if not nq > 1e-12:
        raise ValueError(f"orientation must be a non-zero quaternion (w, x, y, z), got {orientation!r}")
    return _new_body(a.tolist(), c.tolist(), (q / nq).tolist(), material, fixed, color)


def bodies(semi_axes, positions, orientations, material=None):
    """body() of each row (semi_axes (n, 6), positions = centroids (n, 3), orientations (n, 4)),
    the arrays checked once: a list of YADE Bodies for O.bodies.append."""
    n = len(semi_axes)
    a, c, q = (_finite_rows(name, v, n, width) for name, v, width in (
        ("semi_axes", semi_axes, 6), ("positions", positions, 3), ("orientations", orientations, 4)))
    nq = np.array([np.linalg.norm(r) for r in q])  # as body() does, to the last bit
    if not np.all(nq > 1e-12):
        k = int(np.argmin(nq > 1e-12))
        raise ValueError(f"orientations[{k}] must be a non-zero quaternion (w, x, y, z), got {q[k].tolist()}")
    q = q / nq[:, None]
    return [_new_body(ak, ck, qk, material) for ak, ck, qk in zip(a.tolist(), c.tolist(), q.tolist())]


def _new_body(a, c, q, material, fixed=False, color=None):
    """A PolyEllipsoid Body of checked plain-float semi-axes a, centroid c, unit q_shape q."""
    from yade import utils  # noqa: PLC0415
    from yade.minieigenHP import Vector6  # noqa: PLC0415

    from polyell.yade_bridge.plugin import require_plugin  # noqa: PLC0415

    wrapper = require_plugin()
    shape = wrapper.PolyEllipsoid(semiAxes=Vector6(*a))  # ValueError names a bad axis
    if color is not None:
        shape.color = frames.to_vector3(color)
    b = wrapper.Body()
    b.shape = shape
    utils._commonBodySetup(b, shape.volume, shape.principalInertia,
                           -1 if material is None else material, pos=frames.to_vector3(c),
                           fixed=fixed)
    b.aspherical = max(a) > min(a)  # a sphere's rotation needs no aspherical integrator
    q_p = frames.from_quaternions([shape.principalOri])[0]  # principal -> shape
    b.state.ori = b.state.refOri = frames.to_quaternion(frames.quat_mul(q, q_p))
    return b


def centroid_pose(b):
    """(centroid (3,), q_shape (4,): shape frame -> world) of a PolyEllipsoid body: a
    packing.csv row's pose."""
    x, q = centroid_poses([b])
    return x[0], q[0]


def centroid_poses(bodies):
    """(centroids (n, 3), q_shape (n, 4)) of PolyEllipsoid bodies: packing.csv's poses, in one
    array operation (State.ori is the principal frame -> world)."""
    bodies = list(bodies)
    ori = frames.from_quaternions([b.state.ori for b in bodies])
    q_p = frames.from_quaternions([b.shape.principalOri for b in bodies])
    q = frames.quat_mul(ori, frames.quat_conj(q_p))
    return frames.from_vectors([b.state.pos for b in bodies]), q / np.linalg.norm(q, axis=-1, keepdims=True)


def shape_pose(b):
    """(origin (3,): where the octants meet, world; q_shape (4,): shape frame -> world) of a
    PolyEllipsoid body."""
    centroid, q = centroid_pose(b)
    offset = frames.from_vectors([b.shape.centroid])[0]
    return centroid - frames.quat_to_matrix(q) @ offset, q
