# SPDX-License-Identifier: MIT
"""Monte Carlo relaxation of a poly-ellipsoid assembly, hosted in YADE.

    yade -n -x scripts/mc_relax.py [--shape prolate] [--n 200] [--seed 1] [--out DIR] ...
    yade scripts/mc_relax.py ...            (with the 3D view; press play or O.run())

polyell's C++ MonteCarloPacking does the relaxation (He et al. 1999, extended); O.bodies
mirrors it (one PolyEllipsoid body per particle), O.engines is one PyRunner taking
--substeps MC steps per YADE iteration. O.time counts MC steps. Outputs go to --out DIR
(see polyell.yade_bridge.cli). Exit status: 0 converged or step cap reached, 1 on error,
2 on bad options.
"""
import argparse
import os
import sys
import time

import numpy as np

# ----------------------------------------------------------------------------- parameters
SHAPE = "prolate"        # sphere | prolate | oblate | carrot | half-dome
N = 500                  # particles (as deposit.py; ~30 s to convergence on this machine)
SEED = 1                 # assembly (sizes) and initial placement seed
PHI0 = 0.86              # initial packing fraction of the start box, -
TOLERANCE = 1e-4         # converged when mean overlap / (R_i + R_j) < TOLERANCE, -
BOUNDARY = "periodic"    # periodic | walls
KERNEL_TOLERANCE = 1e-5  # contact-kernel residual of the relaxation (bench/run.py knobs), -
MAX_STEPS = 100_000      # MC step budget
SUBSTEPS = 10            # MC steps per YADE iteration (PyRunner call)
SYNC_PERIOD = 5          # YADE iterations between O.bodies updates
DENSITY = 2650.0         # kg/m^3 (mass and inertia of the mirror bodies only)
CHECKPOINT_EVERY = 0     # MC steps between checkpoints (0: none)
OUT = "mc_out"

PROG = "mc_relax.py"


def options(argv):
    from polyell import SHAPES
    from polyell.yade_bridge.cli import checked, non_negative, parse_args_resuming, positive

    p = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("--shape", choices=sorted(SHAPES), default=SHAPE, help="particle shape")
    p.add_argument("--n", type=positive(int), default=N, help="number of particles")
    p.add_argument("--seed", type=non_negative(int), default=SEED, help="random seed (assembly and start)")
    p.add_argument("--out", default=OUT, metavar="DIR", help="output folder")
    p.add_argument("--phi0", type=checked(float, lambda v: 0 < v < 1, "in (0, 1)"), default=PHI0,
                   help="initial packing fraction of the start box (-)")
    p.add_argument("--tolerance", type=positive(float), default=TOLERANCE,
                   help="convergence: mean relative overlap (-)")
    p.add_argument("--boundary", choices=("periodic", "walls"), default=BOUNDARY, help="box boundary")
    p.add_argument("--kernel-tolerance", type=checked(float, lambda v: 0 < v <= 1e-2, "in (0, 1e-2]"),
                   default=KERNEL_TOLERANCE,
                   help="contact-kernel residual of the relaxation, relative to the pair size (-); "
                        "the depth error is about its square")
    p.add_argument("--max-steps", type=positive(int), default=MAX_STEPS, help="MC step budget (steps)")
    p.add_argument("--substeps", type=positive(int), default=SUBSTEPS,
                   help="MC steps per YADE iteration (steps)")
    p.add_argument("--sync-period", type=positive(int), default=SYNC_PERIOD,
                   help="YADE iterations between O.bodies updates")
    p.add_argument("--density", type=positive(float), default=DENSITY,
                   help="particle density for the YADE bodies (kg/m^3)")
    p.add_argument("--threads", type=non_negative(int), default=0, help="OpenMP threads (0: default)")
    p.add_argument("--checkpoint-every", type=non_negative(int), default=CHECKPOINT_EVERY,
                   help="MC steps between checkpoints in DIR/checkpoint (0: none)")
    p.add_argument("--resume", metavar="DIR", default=None,
                   help="continue from DIR/checkpoint (written by --checkpoint-every) exactly where it "
                        "was; options not given take the checkpointed run's values, --out is DIR")
    p.add_argument("--vtk-every", type=non_negative(int), default=0,
                   help="MC steps between VTK snapshots in DIR/vtk (0: final state only)")
    p.add_argument("--no-vtk", action="store_true", help="skip the final VTK files")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    return parse_args_resuming(p, argv)


def main(argv):
    from yade import wrapper

    import polyell
    import polyell.yade as pe
    from polyell.yade_bridge import cli
    from polyell.yade_bridge.measure import coordination, packing_fraction

    args = options(argv)
    O = wrapper.Omega()
    t_start = time.perf_counter()
    params = {k: v for k, v in vars(args).items()}
    mc_options = dict(phi0=args.phi0, tolerance=args.tolerance, boundary=args.boundary,
                      kernel_tolerance=args.kernel_tolerance, threads=args.threads)
    steps_before = 0
    if args.resume:
        packing, state = cli.load_checkpoint(args.resume, "monte_carlo")
        semi_axes = packing.semi_axes
        steps_before = int(state["steps"])
        engine_state = cli.load_engine_state(args.resume, state)
        drv = pe.monte_carlo(semi_axes, seed=args.seed, positions=packing.positions,
                             orientations=packing.orientations, box_lo=state["box_lo"],
                             box_size=state["box_size"], state=engine_state, substeps=args.substeps,
                             sync_period=args.sync_period, max_steps=max(1, args.max_steps - steps_before),
                             density=args.density, quiet=args.quiet, **mc_options)
    else:
        semi_axes = polyell.assembly(args.shape, args.n, args.seed)
        drv = pe.monte_carlo(semi_axes, seed=args.seed, substeps=args.substeps,
                             sync_period=args.sync_period, max_steps=args.max_steps,
                             density=args.density, quiet=args.quiet, **mc_options)

    a = drv.adapter
    cli.PeriodicOutputs(
        args.out, steps=lambda: steps_before + a.steps - a.steps0,
        state=lambda: (a.semi_axes, *a.state()),
        extra=lambda: {"method": "monte_carlo", "box_lo": np.asarray(a.mc.box_lo),
                       "box_size": np.asarray(a.mc.box_size), "parameters": params},
        checkpoint_every=args.checkpoint_every, vtk_every=args.vtk_every,
        engine_state=a.mc.save_state).install()
    cli.install_signal_handlers()
    reason = pe.run()
    if cli.install_signal_handlers.received:
        reason = "interrupted"

    a = drv.adapter
    pos, ori, _, _ = a.state()
    box_lo, box_size = np.asarray(a.mc.box_lo, float), np.asarray(a.mc.box_size, float)
    periodic = args.boundary == "periodic"
    phi, phi_def = packing_fraction(a.semi_axes, pos, ori, box_lo=box_lo, box_size=box_size,
                                    periodic=periodic)
    contacts = dict(a.mc.contacts())
    z, z_info, contacts = coordination(a.semi_axes, pos, ori, box_lo=box_lo, box_size=box_size,
                                       periodic=periodic, contacts=contacts,
                                       source="MonteCarloPacking.contacts(): gap <= 1e-2 x mean "
                                              "equivalent radius, overlaps included")
    container = (box_lo, box_lo + box_size) if not periodic else None
    summary = {
        "method": "monte_carlo", "shape": args.shape, "n": int(len(a.semi_axes)), "seed": args.seed,
        "engine": "polyell", "packing_fraction": phi, "packing_fraction_definition": phi_def,
        "box_packing_fraction": float(a.mc.packing_fraction),
        "coordination_number": z, "coordination": z_info,
        "steps": steps_before + a.steps - a.steps0, "converged": bool(a.mc.converged),
        "mean_relative_overlap": float(a.mc.mean_relative_overlap),
        "stop_reason": reason, "wall_seconds": time.perf_counter() - t_start,
        "box_lo": box_lo, "box_size": box_size, "boundary": args.boundary,
        "yade": {"iterations": int(O.iter), "time": float(O.time), "dt": float(O.dt),
                 "syncs": drv.syncs},
        "parameters": params,
    }
    cli.write_outputs(args.out, semi_axes=a.semi_axes, positions=pos, orientations=ori,
                      contacts=contacts, summary=summary, container=container, vtk=not args.no_vtk)
    if not args.quiet:
        print(f"[polyell] {reason}: phi = {phi}, Z = {z:.3f}, steps = {summary['steps']}, "
              f"outputs in {os.path.abspath(args.out)}", flush=True)
    if reason == "interrupted":
        sys.exit(128 + int(cli.install_signal_handlers.received))


if __name__ == "__main__":
    from polyell.yade_bridge.cli import run_main

    run_main(PROG, main, sys.argv[1:])
