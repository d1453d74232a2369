# SPDX-License-Identifier: MIT
"""Gravitational deposition (DEM) of a poly-ellipsoid assembly into an open-top box, in YADE.

    yade -n -x scripts/deposit.py [--shape prolate] [--n 50] [--seed 1] [--out DIR] ...
    yade -n -x scripts/deposit.py --from MC_DIR      (settle an mc_relax.py packing)
    yade -n -x scripts/deposit.py --engine yade      (YADE's own engines, same particles)

--engine polyell (default): polyell's C++ DemScene (Hertz-Mindlin, exact poly-ellipsoid
contacts) on the PolyEllipsoid bodies of O.bodies in the plugin's PolyEllipsoidDeposition
GlobalEngine, --substeps DEM steps per YADE iteration, State written back in C++. --engine yade: YADE's own loop (collider, interaction loop, NewtonIntegrator) on
PolyEllipsoid bodies with the polyell plugin's functors, every shape; --law polyell (the same
Hertz-Mindlin as polyell's engine, stiffness following the local curvature) or yade (YADE's
Ip2_FrictMat_FrictMat_MindlinPhys + Law2_ScGeom_MindlinPhys_Mindlin, stiffness fixed at
first contact).
Particles start at rest without overlap in a column (the same placement for both engines);
the run stops at rest (max speed and unbalanced force below their limits) or at the step cap.
Outputs go to --out DIR (see polyell.yade_bridge.cli). Exit status: 0 done, 1 error, 2 bad
options.
"""
import argparse
import os
import sys
import time

import numpy as np

# ----------------------------------------------------------------------------- parameters
SHAPE = "prolate"          # sphere | prolate | oblate | carrot | half-dome
N = 500                    # particles (as mc_relax.py; ~40 s to rest on this machine)
SEED = 1                   # assembly (sizes) and placement seed
ENGINE = "polyell"         # polyell | yade
LAW = "polyell"            # --engine yade: polyell | yade (YADE's Hertz-Mindlin)
DENSITY = 2650.0           # kg/m^3
YOUNG = 1e9                # Pa (softer than sand for speed: max overlap at rest ~1% of r for n=500)
POISSON = 0.25             # -
FRICTION = 0.5             # Coulomb coefficient (-)
RESTITUTION = 0.5          # normal coefficient of restitution (-)
LOCAL_DAMPING = 0.0        # Cundall local damping fraction (-)
ROLLING_FRICTION = 0.0     # rolling resistance mu_r (-): torque cap mu_r R_r F_n; 0: off
ROLLING_DAMPING = 0.3      # rolling dashpot, fraction of critical (-); only with mu_r > 0
GRAVITY = 9.81             # m/s^2, along -z
UNBALANCED_FORCE = 1e-2    # rest when YADE's unbalanced-force ratio is below this (-)
MAX_SPEED = None           # rest speed, m/s; None: 1e-2 sqrt(g <d>)
MAX_STEPS = 400_000        # DEM step budget
SUBSTEPS = 200             # DEM steps per YADE iteration
CHECKPOINT_EVERY = 0       # DEM steps between checkpoints (0: none)
MAX_START_OVERLAP = 0.02   # --from: refuse pair overlaps beyond this x (R_i + R_j) (-)
OUT = "deposit_out"

PROG = "deposit.py"


def options(argv):
    from polyell import SHAPES
    from polyell.yade_bridge.cli import checked, non_negative, parse_args_resuming, positive

    p = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("--shape", choices=sorted(SHAPES), default=SHAPE, help="particle shape")
    p.add_argument("--n", type=positive(int), default=N, help="number of particles")
    p.add_argument("--seed", type=non_negative(int), default=SEED, help="random seed (assembly and placement)")
    p.add_argument("--out", default=OUT, metavar="DIR", help="output folder")
    p.add_argument("--engine", choices=("polyell", "yade"), default=ENGINE,
                   help="polyell's DEM engine, or YADE's own loop on PolyEllipsoid bodies")
    p.add_argument("--law", choices=("polyell", "yade"), default=LAW,
                   help="--engine yade: polyell's Hertz-Mindlin (curvature followed) or YADE's "
                        "(Ip2_FrictMat_FrictMat_MindlinPhys, stiffness fixed at first contact)")
    p.add_argument("--from", dest="from_dir", metavar="DIR", default=None,
                   help="start from DIR/packing.csv (e.g. an mc_relax.py output) instead of an "
                        "assembly; --shape/--n are then taken from the file")
    p.add_argument("--density", type=positive(float), default=DENSITY, help="density (kg/m^3)")
    p.add_argument("--young", type=positive(float), default=YOUNG, help="Young's modulus (Pa)")
    p.add_argument("--poisson", type=checked(float, lambda v: -1 < v < 0.5, "in (-1, 0.5)"),
                   default=POISSON, help="Poisson's ratio (-)")
    p.add_argument("--friction", type=non_negative(float), default=FRICTION,
                   help="Coulomb friction coefficient (-)")
    p.add_argument("--restitution", type=checked(float, lambda v: 0 < v <= 1, "in (0, 1]"),
                   default=RESTITUTION, help="normal coefficient of restitution (-)")
    p.add_argument("--local-damping", type=checked(float, lambda v: 0 <= v < 1, "in [0, 1)"),
                   default=LOCAL_DAMPING, help="Cundall local damping fraction (-)")
    p.add_argument("--rolling-friction", type=non_negative(float), default=ROLLING_FRICTION,
                   help="rolling resistance coefficient mu_r (-): elastic-plastic rolling torque "
                        "capped at mu_r R_r F_n (Ai et al. 2011, type C); 0: off (--law polyell)")
    p.add_argument("--rolling-damping", type=non_negative(float), default=ROLLING_DAMPING,
                   help="rolling dashpot as a fraction of critical (-), with --rolling-friction > 0")
    p.add_argument("--gravity", type=positive(float), default=GRAVITY, help="gravity along -z (m/s^2)")
    p.add_argument("--container-width", type=positive(float), default=None,
                   help="side of the square container (m); default from n and sizes")
    p.add_argument("--unbalanced-force", type=positive(float), default=UNBALANCED_FORCE,
                   help="rest: unbalanced-force ratio below this (-)")
    p.add_argument("--max-speed", type=positive(float), default=MAX_SPEED,
                   help="rest: every particle slower than this (m/s); default 1e-2 sqrt(g <d>)")
    p.add_argument("--max-steps", type=positive(int), default=MAX_STEPS, help="DEM step budget (steps)")
    p.add_argument("--substeps", type=positive(int), default=SUBSTEPS,
                   help="DEM steps per YADE iteration (polyell engine) (steps)")
    p.add_argument("--threads", type=non_negative(int), default=0, help="OpenMP threads (0: default)")
    p.add_argument("--max-start-overlap", type=non_negative(float), default=MAX_START_OVERLAP,
                   help="--from: largest allowed start overlap / (R_i + R_j) (-)")
    p.add_argument("--checkpoint-every", type=non_negative(int), default=CHECKPOINT_EVERY,
                   help="DEM steps between checkpoints in DIR/checkpoint (0: none; polyell engine)")
    p.add_argument("--resume", metavar="DIR", default=None,
                   help="continue from DIR/checkpoint (written by --checkpoint-every) exactly where it "
                        "was; options not given take the checkpointed run's values, --out is DIR")
    p.add_argument("--vtk-every", type=non_negative(int), default=0,
                   help="DEM steps between VTK snapshots in DIR/vtk (0: final state only; polyell engine)")
    p.add_argument("--no-vtk", action="store_true", help="skip the final VTK files")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    args = p.parse_args(argv)
    if args.engine == "yade" and (args.resume or args.checkpoint_every):
        p.error("--resume and --checkpoint-every need --engine polyell")
    if args.engine == "yade" and args.law == "yade" and args.rolling_friction > 0:
        p.error("--rolling-friction needs --law polyell (YADE's Mindlin has no such sub-model here)")
    if args.from_dir and args.resume:
        p.error("--from and --resume exclude each other")
    return parse_args_resuming(p, argv)


def start_state(args):
    """(semi_axes, positions, orientations, container (lo, hi), shape name, placement note)."""
    import polyell
    import polyell.yade as pe
    from polyell import io
    from polyell.yade_bridge import cli

    if args.from_dir:
        path = os.path.join(args.from_dir, "packing.csv")
        p = io.read_packing(path)
        shape = args.shape
        summary_path = os.path.join(args.from_dir, "summary.json")
        if os.path.exists(summary_path):
            shape = io.read_summary(summary_path).get("shape", shape)
        lo, hi = container_around(p.semi_axes, p.positions, p.orientations)
        cli.check_overlaps(p.semi_axes, p.positions, p.orientations, args.max_start_overlap, path)
        return p.semi_axes, p.positions, p.orientations, (lo, hi), shape, f"from {path}"
    a = polyell.assembly(args.shape, args.n, args.seed)
    width = args.container_width or pe.default_container_width(a)
    pos, ori, top = column(a, width, args.seed, args)
    lo = np.array([-width / 2, -width / 2, 0.0])
    hi = np.array([width / 2, width / 2, top])
    return a, pos, ori, (lo, hi), args.shape, "column placement"


def column(a, width, seed, args):
    """Start positions: polyell.deposition_scene's column when the engine has it."""
    import polyell.yade as pe

    api = pe._api()
    try:
        api.deposition_scene
    except AttributeError:
        return lattice_column(a, width, seed)
    mat = api.Material(density=args.density, young=args.young, poisson=args.poisson,
                       friction=args.friction, restitution=args.restitution,
                       local_damping=args.local_damping)
    scene = api.deposition_scene(a, mat, float(width), int(seed))
    pos = np.asarray(scene.positions, float)
    ori = np.asarray(scene.orientations, float)
    top = float((pos[:, 2] + 2.0 * a.max(axis=1)).max())
    return pos, ori, top


def lattice_column(a, width, seed):
    """Fallback placement (engine without deposition_scene): bounding spheres of the largest
    particle on a square lattice over the floor, layer by layer; uniform random orientations."""
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(len(a), 4))
    q /= np.linalg.norm(q, axis=1)[:, None]
    from polyell import PolyEllipsoid, io

    shapes = [PolyEllipsoid(r) for r in a]
    cell = 2.0 * max(s.bounding_radius for s in shapes) * 1.01
    per_row = max(1, int(width // cell))
    rot = io.quat_to_matrix(q)
    pos = np.empty((len(a), 3))
    for k, s in enumerate(shapes):
        i, j, layer = k % per_row, (k // per_row) % per_row, k // (per_row * per_row)
        origin = np.array([-width / 2 + (i + 0.5) * cell, -width / 2 + (j + 0.5) * cell,
                           (layer + 0.5) * cell])
        pos[k] = origin + rot[k] @ np.asarray(s.centroid)
    return pos, q, float(pos[:, 2].max() + cell)


def container_around(semi_axes, positions, orientations, clearance=1e-3):
    """Open box just enclosing the particles' exact AABBs (a settled MC packing)."""
    from polyell import PolyEllipsoid, io

    rot = io.quat_to_matrix(orientations)
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    for k, a in enumerate(semi_axes):
        s = PolyEllipsoid(a)
        origin = positions[k] - rot[k] @ np.asarray(s.centroid)
        blo, bhi = (np.asarray(v) for v in s.aabb(origin, orientations[k]))
        lo, hi = np.minimum(lo, blo), np.maximum(hi, bhi)
    pad = clearance * float(np.max(semi_axes))
    return lo - pad, hi + pad


def main(argv):
    from yade import wrapper

    import polyell.yade as pe
    from polyell.yade_bridge import cli, native
    from polyell.yade_bridge.measure import coordination, packing_fraction

    args = options(argv)
    O = wrapper.Omega()
    t_start = time.perf_counter()
    params = dict(vars(args))
    steps_before = 0
    if args.resume:
        packing, state = cli.load_checkpoint(args.resume, "dem_deposition")
        a, pos, ori = packing.semi_axes, packing.positions, packing.orientations
        container = (np.asarray(state["container_lo"]), np.asarray(state["container_hi"]))
        shape, note = state.get("shape", args.shape), f"resumed from {args.resume}"
        steps_before = int(state["steps"])
        vel, ang = packing.velocities, packing.angular_velocities
        engine_state = cli.load_engine_state(args.resume, state)
    else:
        a, pos, ori, container, shape, note = start_state(args)
        vel = ang = engine_state = None
    if engine_state is None:  # a snapshot's bodies may rest pressed into the walls
        cli.check_container(a, pos, ori, container[0], container[1], "start state")
    gravity = (0.0, 0.0, -args.gravity)
    material = dict(density=args.density, young=args.young, poisson=args.poisson,
                    friction=args.friction, restitution=args.restitution)

    if args.engine == "polyell":
        d = pe.dem(a, pos, ori, container=container, velocities=vel, angular_velocities=ang,
                   state=engine_state, local_damping=args.local_damping,
                   rolling_friction=args.rolling_friction, rolling_damping=args.rolling_damping,
                   substeps=args.substeps, max_speed=args.max_speed,
                   unbalanced_force=args.unbalanced_force, gravity=gravity, threads=args.threads,
                   quiet=args.quiet, **material)
        if engine_state is not None:
            steps_before = 0  # the engine's count goes on from the snapshot's
        cli.PeriodicOutputs(
            args.out, steps=lambda: steps_before + d.steps,
            state=lambda: (a, *d.state()),
            extra=lambda: {"method": "dem_deposition", "shape": shape,
                           "container_lo": container[0], "container_hi": container[1],
                           "parameters": params},
            checkpoint_every=args.checkpoint_every, vtk_every=args.vtk_every,
            engine_state=lambda: d.engine.saveState() if d.steps else None).install()
        cli.install_signal_handlers()
        reason = d.run(max(1, args.max_steps - steps_before - d.steps))
        pos, ori, vel, ang = d.state()
        contacts = d.contacts()
        steps = steps_before + d.steps
        e = d.engine
        extra = {"dt": float(e.dtStep), "energy": {k: float(v) for k, v in dict(e.energy()).items()},
                 "unbalanced_force": float(e.unbalanced), "max_speed": float(e.speed),
                 "engine": "PolyEllipsoidDeposition"}
    else:
        sc = native.deposition(a, pos, ori, container=container, gravity=gravity,
                               local_damping=args.local_damping, law=args.law,
                               rolling_friction=args.rolling_friction,
                               rolling_damping=args.rolling_damping, max_speed=args.max_speed,
                               unbalanced_force=args.unbalanced_force,
                               max_iterations=args.max_steps, quiet=args.quiet, **material)
        cli.install_signal_handlers()
        O.run()
        O.wait()
        reason = sc.stop_reason or "paused"
        pos, ori, vel, ang = sc.state()
        contacts = sc.contacts()
        steps = int(O.iter)
        extra = {"dt": float(O.dt), "bodies": "PolyEllipsoid", "law": sc.law}
    if cli.install_signal_handlers.received:
        reason = "interrupted"

    lo, hi = (np.asarray(v, float) for v in container)
    top = max(float(hi[2]), float(pos[:, 2].max() + a.max()))
    phi, phi_def = packing_fraction(a, pos, ori, box_lo=lo, box_size=np.r_[hi[:2], top] - lo,
                                    periodic=False)
    z, z_info, _ = coordination(a, pos, ori, box_lo=lo, box_size=np.r_[hi[:2], top] - lo,
                                periodic=False, contacts=contacts, min_contacts=2,
                                source=f"contacts of the {args.engine} DEM engine (overlap > 0)")
    summary = {
        "method": "dem_deposition", "shape": shape, "n": int(len(a)), "seed": args.seed,
        "engine": args.engine, "start": note,
        "packing_fraction": phi, "packing_fraction_definition": phi_def,
        "coordination_number": z, "coordination": z_info,
        "steps": steps, "stop_reason": reason, "wall_seconds": time.perf_counter() - t_start,
        "max_overlap": float(np.max(contacts["depth"])) if len(contacts["depth"]) else 0.0,
        "container_lo": lo, "container_hi": hi,
        "yade": {"iterations": int(O.iter), "time": float(O.time), "dt": float(O.dt)},
        "engine_details": extra, "parameters": params,
    }
    cli.write_outputs(args.out, semi_axes=a, positions=pos, orientations=ori, velocities=vel,
                      angular_velocities=ang, contacts=contacts, summary=summary,
                      container=container, vtk=not args.no_vtk)
    if not args.quiet:
        print(f"[polyell] {reason}: phi = {phi}, Z = {z:.3f}, steps = {steps}, "
              f"outputs in {os.path.abspath(args.out)}", flush=True)
    if reason == "interrupted":
        sys.exit(128 + int(cli.install_signal_handlers.received))


if __name__ == "__main__":
    from polyell.yade_bridge.cli import run_main

    run_main(PROG, main, sys.argv[1:])
