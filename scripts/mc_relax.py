# SPDX-License-Identifier: MIT
"""Monte Carlo relaxation of a poly-ellipsoid assembly, hosted in YADE.

    yade -n -x scripts/mc_relax.py [--shape prolate] [--n 200] [--seed 1] [--out DIR] ...
    yade scripts/mc_relax.py ...            (with the 3D view; press play or O.run())

The relaxation (He et al. 1999, extended) runs on the PolyEllipsoid bodies of O.bodies in
the polyell plugin's PolyEllipsoidMC GlobalEngine (polyell's C++ MonteCarloPacking, --substeps
MC steps per YADE iteration, poses written to the bodies' State); a PyRunner records progress.
Outputs go to --out DIR (see polyell.yade_bridge.cli). Exit status: 0 converged or step cap reached, 1 on error,
2 on bad options.
"""
import argparse
import os
import sys
import time


# ----------------------------------------------------------------------------- parameters
SHAPE = "prolate"        # sphere | prolate | oblate | carrot | half-dome
N = 500                  # particles (as deposit.py; ~30 s to convergence on this machine)
SEED = 1                 # assembly (sizes) and initial placement seed
PHI0 = 0.86              # initial packing fraction of the start box, -
TOLERANCE = 1e-4         # converged when mean overlap / (R_i + R_j) < TOLERANCE, -
BOUNDARY = "periodic"    # periodic | walls
KERNEL_TOLERANCE = 1e-5  # contact-kernel residual of the relaxation (bench/run.py knobs), -
MAX_STEPS = 100_000      # MC step budget
SUBSTEPS = 10            # MC steps per YADE iteration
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
    mc_options = dict(tolerance=args.tolerance, kernel_tolerance=args.kernel_tolerance,
                      threads=args.threads)
    steps_before = 0  # steps done before the engine's own count began
    if args.resume:
        packing, state = cli.load_checkpoint(args.resume, "monte_carlo")
        semi_axes = packing.semi_axes
        engine_state = cli.load_engine_state(args.resume, state)
        if engine_state is None:  # restarted from packing.csv: the engine counts from 0
            steps_before = int(state["steps"])
        r = pe.monte_carlo(semi_axes, seed=args.seed, positions=packing.positions,
                           orientations=packing.orientations, box_lo=state["box_lo"],
                           box_size=state["box_size"], state=engine_state,
                           boundary=args.boundary, substeps=args.substeps, density=args.density,
                           quiet=args.quiet, **mc_options)
    else:
        semi_axes = polyell.assembly(args.shape, args.n, args.seed)
        r = pe.monte_carlo(semi_axes, seed=args.seed, phi0=args.phi0, boundary=args.boundary,
                           substeps=args.substeps, density=args.density, quiet=args.quiet,
                           **mc_options)

    def engine_state():
        return r.engine.saveState() if r.steps > 0 or args.resume else None

    cli.PeriodicOutputs(
        args.out, steps=lambda: steps_before + r.steps,
        state=lambda: (r.semi_axes, *r.state(), None, None),
        extra=lambda: {"method": "monte_carlo", "box_lo": r.box()[0], "box_size": r.box()[1],
                       "parameters": params},
        checkpoint_every=args.checkpoint_every, vtk_every=args.vtk_every,
        engine_state=engine_state).install()
    cli.install_signal_handlers()
    reason = r.run(max(1, args.max_steps - steps_before - r.steps))

    pos, ori = r.state()
    box_lo, box_size = r.box()
    periodic = args.boundary == "periodic"
    phi, phi_def = packing_fraction(r.semi_axes, pos, ori, box_lo=box_lo, box_size=box_size,
                                    periodic=periodic)
    z, z_info, contacts = coordination(r.semi_axes, pos, ori, box_lo=box_lo, box_size=box_size,
                                       periodic=periodic, contacts=r.contacts(),
                                       source="MonteCarloPacking.contacts(): gap <= 1e-2 x mean "
                                              "equivalent radius, overlaps included")
    container = (box_lo, box_lo + box_size) if not periodic else None
    e = r.engine
    summary = {
        "method": "monte_carlo", "shape": args.shape, "n": int(len(r.semi_axes)), "seed": args.seed,
        "engine": "polyell", "packing_fraction": phi, "packing_fraction_definition": phi_def,
        "box_packing_fraction": float(e.packingFraction),
        "coordination_number": z, "coordination": z_info,
        "steps": steps_before + r.steps, "converged": r.converged,
        "mean_relative_overlap": float(e.meanOverlap),
        "stop_reason": reason, "wall_seconds": time.perf_counter() - t_start,
        "box_lo": box_lo, "box_size": box_size, "boundary": args.boundary,
        "yade": {"iterations": int(O.iter), "time": float(O.time), "dt": float(O.dt),
                 "engine": "PolyEllipsoidMC"},
        "parameters": params,
    }
    cli.write_outputs(args.out, semi_axes=r.semi_axes, positions=pos, orientations=ori,
                      contacts=contacts, summary=summary, container=container, vtk=not args.no_vtk)
    if not args.quiet:
        print(f"[polyell] {reason}: phi = {phi}, Z = {z:.3f}, steps = {summary['steps']}, "
              f"outputs in {os.path.abspath(args.out)}", flush=True)
    if reason == "interrupted":
        sys.exit(128 + int(cli.install_signal_handlers.received))


if __name__ == "__main__":
    from polyell.yade_bridge.cli import run_main

    run_main(PROG, main, sys.argv[1:])
