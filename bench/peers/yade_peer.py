# SPDX-License-Identifier: MIT
"""YADE peer for bench/run.py, run as ``yade -n -x bench/peers/yade_peer.py IN.npz OUT.json``.

IN.npz holds the exact start state polyell used (semi_axes, centroids, orientations, container
lo/hi, material, dt, rest thresholds, step cap, optional fixed step count, optional
representation and law). The particles are deposited in YADE's own loop through
polyell.yade_bridge.native: representation "polyell" (PolyEllipsoid bodies, law "polyell" or
"yade"), "yade-sphere" (YADE Sphere bodies, YADE's Hertz-Mindlin) or "level-set"; default
yade-sphere for spheres, level-set otherwise (the historical peers). start_kick = 1 gives the
bodies polyell's leap-frog start (v(-dt/2) = g dt/2 against YADE's 0), so a deposit from rest
follows polyell's. OUT.json gets steps, wall seconds of O.run, microseconds per particle-step,
stop reason, contacts and the final centroids / orientations.
"""
import json
import sys
import time

import numpy as np

from polyell.io import atomic_write
from polyell.yade_bridge import native


def main(argv):
    from yade import wrapper

    src, dst = argv[1], argv[2]
    d = np.load(src)
    a, x, q = d["semi_axes"], d["positions"], d["orientations"]
    n = len(a)
    fixed_steps = int(d["fixed_steps"]) if "fixed_steps" in d else 0
    spheres = bool(np.allclose(a, a[:, :1]))
    representation = str(d["representation"]) if "representation" in d else (
        "yade-sphere" if spheres else "level-set")
    law = str(d["law"]) if "law" in d else "polyell"
    sc = native.deposition(
        a, x, q, container=(d["lo"], d["hi"]), density=float(d["density"]), young=float(d["young"]),
        poisson=float(d["poisson"]), friction=float(d["friction"]),
        restitution=float(d["restitution"]), max_speed=float(d["max_speed"]),
        unbalanced_force=float(d["unbalanced_force"]),
        max_iterations=fixed_steps or int(d["max_steps"]), check_period=int(d["check_every"]),
        grid_cells=int(d["grid_cells"]) if "grid_cells" in d else None, quiet=True,
        representation=representation, law=law)
    O = wrapper.Omega()
    if float(d["dt"]) > 0:
        O.dt = float(d["dt"])
    if "start_kick" in d and int(d["start_kick"]):
        for i in sc.body_ids:
            O.bodies[int(i)].state.vel = (0.0, 0.0, 9.81 * O.dt / 2)
    if fixed_steps:
        sc.max_speed = -1.0  # never at rest: run exactly the fixed number of steps
    warmup = int(d["warmup_steps"]) if "warmup_steps" in d else 0
    for _ in range(warmup):  # not timed: the collider's first sort, the cold queries
        O.step()
    t0 = time.perf_counter()
    if fixed_steps:
        # O.step() in a loop: O.run(k, True) returns on a ~40 ms poll, which dominates short runs.
        for _ in range(fixed_steps):
            O.step()
    else:
        O.run(int(d["max_steps"]), True)
    wall = time.perf_counter() - t0
    pos, ori, vel, _ = sc.state()
    steps = int(O.iter) - warmup
    out = {
        "n": n, "steps": steps, "wall_seconds": wall, "dt": O.dt,
        "us_per_particle_step": 1e6 * wall / max(steps * n, 1),
        "stop_reason": sc.stop_reason or "step_cap", "positions": pos.tolist(),
        "orientations": ori.tolist(), "max_speed": float(np.max(np.linalg.norm(vel, axis=1))),
        "representation": representation, "law": sc.law,
        "contacts_per_particle": O.interactions.countReal() / n,
    }
    with atomic_write(dst) as f:
        json.dump(out, f)


main(sys.argv)
