# SPDX-License-Identifier: MIT
"""polyell inside YADE: ``import polyell.yade as pe`` (in ``yade`` or a ``yade -x`` script).

    r = pe.monte_carlo(semi_axes, seed=1); r.run()   # MC relaxation (PolyEllipsoidMC)
    d = pe.deposition(semi_axes, seed=1); d.run()    # DEM deposition (PolyEllipsoidDeposition)
    pe.dem(semi_axes, positions, orientations, container=(lo, hi))
    pe.settle()                                # DEM on the bodies in O.bodies (after an MC run)
    pe.run()                                   # the current relaxation or deposit; its reason
    pe.packing(), pe.packing_fraction(), pe.coordination_number()   # on current O.bodies
    pe.native_deposition(semi_axes, seed=1)    # the same in YADE's own loop

Bodies: one PolyEllipsoid body per particle (mass, principal inertia, FrictMat); the
relaxation and the deposit are the polyell plugin's GlobalEngines on them (C++ per step, State
written back every iteration; see polyell.yade_bridge.relaxation and .deposition). A scene
saved with O.save() runs on after O.load(); pe.current() finds its engine again.

PolyEllipsoid bodies in YADE's own loop:

    b = pe.body(semi_axes, centroid, (w, x, y, z))   # a Body; pe.shape_pose(b) gives it back
    O.engines = pe.engines(gravity=(0, 0, -9.81)); O.dt = pe.time_step()
"""
from __future__ import annotations

import numpy as np

from polyell.yade_bridge import deposition as _deposition, relaxation as _relaxation
from polyell.yade_bridge.bodies import body, centroid_pose, shape_pose
from polyell.yade_bridge.deposition import Deposit, dem, deposition, settle
from polyell.yade_bridge.plugin import engines, require_plugin, time_step
from polyell.yade_bridge.relaxation import Relaxation, monte_carlo

__all__ = ["Deposit", "Relaxation", "body", "centroid_pose", "coordination_number", "current",
           "dem", "deposition", "engines", "monte_carlo",
           "native_deposition", "packing", "packing_fraction", "rebuild", "require_plugin", "run",
           "settle", "shape_pose", "time_step"]


def current():
    """The Relaxation or Deposit of the scene: the one made last in this session, or (after
    O.load()) rebuilt from the PolyEllipsoidMC / PolyEllipsoidDeposition in O.engines.
    RuntimeError when there is none."""
    from yade import wrapper  # noqa: PLC0415

    O = wrapper.Omega()
    names = [type(e).__name__ for e in O.engines]
    for module, name in ((_relaxation, "PolyEllipsoidMC"), (_deposition, "PolyEllipsoidDeposition")):
        h = module.current
        if h is not None and name in names and O.bodies[int(h.body_ids[0])] is not None:
            return h
    for e in O.engines:
        ids = [int(i) for i in getattr(e, "bodyIds", [])]
        if not ids:
            continue
        semi = np.array([list(O.bodies[i].shape.semiAxes) if hasattr(O.bodies[i].shape, "semiAxes")
                         else [O.bodies[i].shape.radius] * 6 for i in ids])
        if type(e).__name__ == "PolyEllipsoidMC":
            lo, hi = np.asarray(e.domainMin, float), np.asarray(e.domainMax, float)
            h = _relaxation.Relaxation(e, ids, semi, bool(O.periodic), (lo, hi - lo), True, 5.0)
            _relaxation.current = h
            return h
        if type(e).__name__ == "PolyEllipsoidDeposition":
            walls = [O.bodies[int(i)] for i in e.wallIds]
            lo = [min(float(w.state.pos[k]) for w in walls if w.shape.axis == k) for k in range(3)]
            hi = [max(float(w.state.pos[k]) for w in walls if w.shape.axis == k) for k in (0, 1)]
            top = max(float(O.bodies[i].state.pos[2]) for i in ids)
            h = _deposition.Deposit(e, ids, list(e.wallIds), semi, (lo, hi + [top]), True, 5.0)
            _deposition.current = h
            return h
    raise RuntimeError("no polyell relaxation or deposit in this scene (O.engines has no "
                       "PolyEllipsoidMC or PolyEllipsoidDeposition with bodies)")


def run(max_steps: int | None = None) -> str:
    """Run the current relaxation or deposit (see current()); its stop reason."""
    return current().run(max_steps)


def rebuild() -> list[int]:
    """Go on without the bodies erased from O.bodies: the engine restarts from the bodies that
    remain (DEM: without the contact springs). Returns the particle indices dropped."""
    from yade import wrapper  # noqa: PLC0415

    O = wrapper.Omega()
    h = current()
    keep = [k for k, i in enumerate(h.body_ids) if O.bodies[int(i)] is not None]
    gone = sorted(set(range(len(h.body_ids))) - set(keep))
    h.body_ids, h.semi_axes = h.body_ids[keep], h.semi_axes[keep]
    h.engine.reset()
    return gone


# --------------------------------------------------------------- results on current O.bodies

def packing():
    """polyell.io.Packing of the current scene as O.bodies has it now (centroids, q_shape)."""
    from polyell.io import Packing  # noqa: PLC0415

    h = current()
    state = h.state()
    return Packing(h.semi_axes, *state) if len(state) == 4 else Packing(h.semi_axes, *state, None, None)


def _run():
    """polyell.runs.Run of the current scene as O.bodies has it now."""
    from polyell import runs  # noqa: PLC0415

    h = current()
    p = packing()
    if isinstance(h, _relaxation.Relaxation):
        lo, size = h.box()
        return runs.Run("mc", "", p.semi_axes, p.positions, p.orientations, 0.0, box_lo=lo,
                        box_size=size, periodic=h.periodic,
                        container=None if h.periodic else (lo, lo + size))
    return runs.Run("dem", "", p.semi_axes, p.positions, p.orientations, 0.0, container=h.container)


def packing_fraction():
    """(value, definition) of the packing fraction of the bodies in O.bodies now
    (polyell.runs.packing_fraction)."""
    from polyell import runs  # noqa: PLC0415

    phi = runs.packing_fraction(_run())
    return phi.value, phi.definition


def coordination_number(min_contacts: int = 4):
    """(mean Z, info dict) from the geometric contacts of the bodies in O.bodies now
    (polyell.runs.coordination)."""
    from polyell import runs  # noqa: PLC0415

    z, info, _ = runs.coordination(_run(), min_contacts=min_contacts)
    return z, info


def native_deposition(*args, **kwargs):
    """YADE-native deposition of the same assembly; see polyell.yade_bridge.native."""
    from polyell.yade_bridge import native  # noqa: PLC0415

    return native.deposition(*args, **kwargs)

