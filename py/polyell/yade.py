# SPDX-License-Identifier: MIT
"""polyell inside YADE: ``import polyell.yade as pe`` (in ``yade`` or a ``yade -x`` script).

    pe.monte_carlo(semi_axes, seed=1).run()    # MC relaxation of O.bodies (PolyEllipsoidMC)
    pe.deposition(semi_axes, seed=1)           # DEM gravitational deposition
    pe.dem(semi_axes, positions, orientations, container=(lo, hi))
    pe.run()                                   # O.run() until rest/convergence; reason
    pe.packing(), pe.packing_fraction(), pe.coordination_number()   # on current O.bodies
    pe.native_deposition(semi_axes, seed=1)    # the same with YADE's own engines

PolyEllipsoid bodies in YADE's own loop (the polyell YADE plugin):

    b = pe.body(semi_axes, centroid, (w, x, y, z))   # a Body; pe.shape_pose(b) gives it back
    O.engines = pe.engines(gravity=(0, 0, -9.81)); O.dt = pe.time_step()

Bodies: one PolyEllipsoid body per particle (mass, principal inertia, FrictMat), walls as
Box bodies; engines: one PyRunner driving polyell's C++ engine (see
polyell.yade_bridge.driver for sub-steps, syncing and user edits).
"""
from __future__ import annotations

import numpy as np

from polyell.yade_bridge.bodies import body, centroid_pose, shape_pose
from polyell.yade_bridge.driver import Driver, attach, current, rebuild, run, sync
from polyell.yade_bridge.measure import coordination, packing_fraction as _packing_fraction
from polyell.yade_bridge.plugin import engines, require_plugin, time_step
from polyell.yade_bridge.relaxation import Relaxation, monte_carlo

__all__ = ["Driver", "Relaxation", "attach", "body", "centroid_pose", "coordination_number",
           "current", "dem", "deposition", "engines", "monte_carlo", "native_deposition", "packing",
           "packing_fraction", "reattach", "rebuild", "require_plugin", "run", "shape_pose", "sync",
           "time_step"]


def _api():
    """polyell's public names, falling back to polyell._core for names not re-exported yet."""
    import polyell  # noqa: PLC0415
    from polyell import _core  # noqa: PLC0415

    class _Api:
        def __getattr__(self, name):
            v = getattr(polyell, name, None)
            return v if v is not None else getattr(_core, name)

    return _Api()


def _container_bounds(scene):
    c = getattr(scene, "container", None)
    lo = getattr(c, "lo", None)
    hi = getattr(c, "hi", None)
    if lo is not None and hi is not None:
        return np.asarray(lo, float), np.asarray(hi, float)
    return None


def dem(semi_axes, positions, orientations, *, container, density: float = 2650.0,
        young: float = 1e9, poisson: float = 0.25, friction: float = 0.5,
        restitution: float = 0.5, local_damping: float = 0.0, rolling_friction: float = 0.0,
        rolling_damping: float = 0.3, velocities=None,
        angular_velocities=None, substeps: int = 200, sync_period: int = 5,
        max_speed=None, unbalanced_force: float = 1e-2, max_steps: int = 2_000_000,
        plot_period: int = 5, progress_seconds: float = 5.0, quiet: bool = False,
        state: bytes | None = None, **scene_options) -> Driver:
    """A polyell.DemScene of the given state (positions are CENTROIDS) in the open-top box
    container = (lo, hi), mirrored and attached. Units: SI (kg/m^3, Pa, m/s); rolling_friction
    is the dimensionless rolling resistance mu_r (0: off), rolling_damping its dashpot as a
    fraction of critical (see polyell.Material).

    state: a DemScene.save_state() snapshot (a checkpoint's state-*.bin) to continue from
    instead of positions/velocities: the run goes on bitwise as the one that wrote it (contact
    history, time step and step count included). ValueError if it was written by a scene of
    other shapes, material, container or options."""
    lo, hi = (np.asarray(v, float) for v in container)
    material = dict(density=density, young=young, poisson=poisson, friction=friction,
                    restitution=restitution, local_damping=local_damping,
                    rolling_friction=rolling_friction, rolling_damping=rolling_damping)
    make = _dem_factory(material, lo, hi, scene_options)
    if state is None:
        scene = make(positions, orientations, velocities, angular_velocities, semi_axes)
    else:
        scene = make(positions, orientations, None, None, semi_axes)
        scene.load_state(bytes(state))
    return _attach_dem(scene, semi_axes, (lo, hi), material, scene_options, make, substeps,
                       sync_period, max_speed, unbalanced_force, max_steps, plot_period,
                       progress_seconds, quiet)


def _dem_factory(material: dict, lo, hi, scene_options: dict):
    """callable(positions, orientations, velocities, angular velocities, semi_axes) -> DemScene."""
    polyell = _api()
    mat = polyell.Material(**material)

    def make(pos, ori, vel, ang, axes):
        s = polyell.DemScene(axes, pos, ori, mat, polyell.Container(lo, hi), **scene_options)
        if vel is not None:
            _set(s, "velocities", vel)
            _set(s, "angular_velocities", ang)
        return s

    return make


def deposition(semi_axes, seed: int = 0, *, container_width=None, density: float = 2650.0,
               young: float = 1e9, poisson: float = 0.25, friction: float = 0.5,
               restitution: float = 0.5, local_damping: float = 0.0,
               rolling_friction: float = 0.0, rolling_damping: float = 0.3, substeps: int = 200,
               sync_period: int = 5, max_speed=None, unbalanced_force: float = 1e-2,
               max_steps: int = 2_000_000, plot_period: int = 5, progress_seconds: float = 5.0,
               quiet: bool = False, **scene_options) -> Driver:
    """polyell.deposition_scene (particles at rest in a column over an open-top square box of
    side container_width, m; default ~ sqrt(n) / 2 mean diameters), mirrored and attached.
    Material arguments as for dem()."""
    polyell = _api()

    a = np.asarray(semi_axes, float)
    if container_width is None:
        container_width = default_container_width(a)
    material = dict(density=density, young=young, poisson=poisson, friction=friction,
                    restitution=restitution, local_damping=local_damping,
                    rolling_friction=rolling_friction, rolling_damping=rolling_damping)
    scene = polyell.deposition_scene(a, polyell.Material(**material), float(container_width),
                                     int(seed), **scene_options)
    bounds = _container_bounds(scene)
    if bounds is None:
        pos = np.asarray(scene.positions, float)
        top = float((pos[:, 2] + a.max(axis=1) * 2).max())
        w = float(container_width) / 2
        bounds = (np.array([-w, -w, 0.0]), np.array([w, w, top]))
    lo, hi = bounds
    make = _dem_factory(material, lo, hi, scene_options)
    return _attach_dem(scene, a, (lo, hi), material, scene_options, make, substeps, sync_period,
                       max_speed, unbalanced_force, max_steps, plot_period, progress_seconds,
                       quiet)


def default_container_width(semi_axes) -> float:
    """Square container side (m) for a roughly cubic bed: (total volume / 0.6)^(1/3), at
    least three times the largest particle extent."""
    from polyell import PolyEllipsoid  # noqa: PLC0415

    a = np.asarray(semi_axes, float)
    volume = sum(PolyEllipsoid(row).volume for row in a)
    extent = float(np.max(a[:, 0::2] + a[:, 1::2]))
    return float(max((volume / 0.6) ** (1.0 / 3.0), 3.0 * extent))


def _attach_dem(scene, semi_axes, container, material, scene_options, make, substeps,
                sync_period, max_speed, unbalanced_force, max_steps, plot_period,
                progress_seconds, quiet) -> Driver:
    from polyell.yade_bridge.bodies import make_material  # noqa: PLC0415

    mat = make_material(density=material["density"], young=material["young"],
                        poisson=material["poisson"], friction=material["friction"],
                        label="polyell")
    recipe = {"builder": "dem", "material": material, "scene_options": scene_options,
              "container": [np.asarray(c, float).tolist() for c in container]}
    drv = attach(scene, semi_axes=semi_axes, density=material["density"], material=mat,
                 container=container, substeps=substeps, sync_period=sync_period,
                 plot_period=plot_period, progress_seconds=progress_seconds, quiet=quiet,
                 factory=make, recipe=recipe, max_speed=max_speed,
                 unbalanced_force=unbalanced_force, max_steps=max_steps)
    _set_plots({"t": ("kinetic", "potential"), "t ": ("unbalanced",)})
    return drv


def reattach() -> Driver:
    """Rebuild the polyell engine of a scene loaded with O.load() from its bodies and O.tags.

    The engine restarts from the saved positions, orientations (and velocities for DEM); the
    DEM tangential contact history and the MC random stream are not part of the saved state.
    """
    import json  # noqa: PLC0415

    from yade import wrapper  # noqa: PLC0415

    from polyell.yade_bridge import driver  # noqa: PLC0415
    from polyell.yade_bridge.adapters import adapter_for  # noqa: PLC0415
    from polyell.yade_bridge.bodies import Mirror  # noqa: PLC0415

    O = wrapper.Omega()
    if driver.RECIPE_TAG not in O.tags.keys():
        raise RuntimeError("this YADE scene has no polyell engine recipe (O.tags['polyell.recipe']); "
                           "it was not made by polyell.yade")
    recipe = json.loads(O.tags[driver.RECIPE_TAG])
    mirror, kind = Mirror.from_tags()
    pos, ori, vel, ang, _ = mirror.read()
    stop = dict(recipe.get("stop_options", {}))
    lo, hi = recipe["container"]
    make = _dem_factory(recipe["material"], np.asarray(lo), np.asarray(hi), recipe["scene_options"])
    engine = make(pos, ori, vel, ang, mirror.semi_axes)
    adapter = adapter_for(engine, semi_axes=mirror.semi_axes, **stop)
    factory = make
    drv = Driver(adapter, mirror, recipe["substeps"], recipe["sync_period"],
                 recipe["plot_period"], recipe["progress_seconds"], factory=factory)
    driver.set_current(drv)
    return drv


def _set(obj, name, value):
    from polyell.yade_bridge.adapters import _assign  # noqa: PLC0415

    _assign(obj, name, np.ascontiguousarray(value, dtype=float))


def _set_plots(plots) -> None:
    from yade import plot  # noqa: PLC0415

    if not plot.plots:
        plot.plots = dict(plots)


# --------------------------------------------------------------- results on current O.bodies

def packing():
    """polyell.io.Packing of the attached scene as O.bodies has it now (centroids, q_shape)."""
    from polyell.io import Packing  # noqa: PLC0415

    m = current().mirror
    pos, ori, vel, ang, _ = m.read()
    return Packing(m.semi_axes, pos, ori, vel, ang)


def _box():
    lo, hi = (np.asarray(v, float) for v in current().mirror.container)
    return lo, hi - lo, False


def packing_fraction():
    """(value, definition) of the packing fraction of the bodies in O.bodies now."""
    p = packing()
    lo, size, periodic = _box()
    return _packing_fraction(p.semi_axes, p.positions, p.orientations, box_lo=lo, box_size=size,
                             periodic=periodic)


def coordination_number(min_contacts: int = 4):
    """(mean Z, info dict) from the geometric contacts of the bodies in O.bodies now."""
    p = packing()
    lo, size, periodic = _box()
    z, info, _ = coordination(p.semi_axes, p.positions, p.orientations, box_lo=lo, box_size=size,
                              periodic=periodic, min_contacts=min_contacts)
    return z, info


def native_deposition(*args, **kwargs):
    """YADE-native deposition of the same assembly; see polyell.yade_bridge.native."""
    from polyell.yade_bridge import native  # noqa: PLC0415

    return native.deposition(*args, **kwargs)

