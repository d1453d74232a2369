#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Does the default Monte Carlo relaxation (the Fire finish) end jammed from every start?

For each of polyell.assembly's five shapes, start densities phi0 (a dilute placement whose
descent leaves a few overlaps among free particles, a moderate one and the default 0.86),
both boundaries (periodic, walls) and several seeds: converged or not, steps, wall time,
jamming cycles (the box's rescalings at minima), packing fraction, Z (gap 1e-2 <R>, all
particles) and the overlapping pairs at the end. A false jamming shows as "converged" at a
density near phi0 with a handful of overlapping pairs (what the rms over all particles did
before e64ada7: 300 carrots at phi0 0.5, seeds 3 and 5).

    PYTHONPATH=build/python /usr/bin/python3 bench/bench_jam_starts.py [--n 200] [--seeds 0 1 2]
                                                                      [--out bench_out/jam_starts]

Writes OUT/jam_starts.json (every run) and OUT/jam_starts.md (the table, one row per shape,
phi0 and boundary: mean and spread over the seeds).
"""
from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

import polyell
from polyell import _core
from polyell.io import atomic_write

SHAPES = ("sphere", "prolate", "oblate", "carrot", "half-dome")


def run(shape: str, n: int, phi0: float, boundary: str, seed: int, max_steps: int) -> dict:
    semi = polyell.assembly(shape, n, seed=seed)
    mc = _core.MonteCarloPacking(semi, seed=seed, threads=1, phi0=phi0, boundary=boundary)
    t0 = time.perf_counter()
    converged = mc.run(max_steps=max_steps)
    return {"shape": shape, "n": n, "phi0": phi0, "boundary": boundary, "seed": seed,
            "converged": bool(converged), "steps": mc.steps,
            "seconds": time.perf_counter() - t0, "cycles": mc.jamming_cycles,
            "phi": mc.packing_fraction, "z": mc.coordination_number(),
            "overlapping": mc.overlap_count}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--n", type=int, default=200)
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    p.add_argument("--phi0", type=float, nargs="+", default=[0.3, 0.5, 0.86])
    p.add_argument("--shapes", nargs="+", default=list(SHAPES), choices=SHAPES)
    p.add_argument("--max-steps", type=int, default=40_000)
    p.add_argument("--out", default=os.path.join("bench_out", "jam_starts"))
    args = p.parse_args()
    os.makedirs(args.out, exist_ok=True)
    rows = []
    for shape in args.shapes:
        for phi0 in args.phi0:
            for boundary in ("periodic", "walls"):
                for seed in args.seeds:
                    r = run(shape, args.n, phi0, boundary, seed, args.max_steps)
                    rows.append(r)
                    print(f"{shape:<10}{phi0:<6}{boundary:<10}{seed:<3}"
                          f"{'yes' if r['converged'] else 'NO':<4}{r['steps']:>7}{r['seconds']:>8.2f}"
                          f"{r['cycles']:>5}  phi {r['phi']:.4f}  Z {r['z']:.2f}  overlapping {r['overlapping']}",
                          flush=True)
    with atomic_write(os.path.join(args.out, "jam_starts.json")) as f:
        json.dump(rows, f, indent=1)
    lines = [f"n = {args.n}, seeds {args.seeds}, 1 thread, the default options but phi0 and the boundary",
             "", "| shape | phi0 | boundary | converged | steps | s | cycles | phi | Z | overlapping pairs |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for shape in args.shapes:
        for phi0 in args.phi0:
            for boundary in ("periodic", "walls"):
                g = [r for r in rows if (r["shape"], r["phi0"], r["boundary"]) == (shape, phi0, boundary)]

                def span(key, fmt):
                    v = np.array([r[key] for r in g], float)
                    return f"{v.mean():{fmt}} ± {(v.max() - v.min()) / 2:{fmt}}"

                lines.append(f"| {shape} | {phi0} | {boundary} | {sum(r['converged'] for r in g)}/{len(g)} | "
                             f"{span('steps', '.0f')} | {span('seconds', '.2f')} | {span('cycles', '.0f')} | "
                             f"{span('phi', '.4f')} | {span('z', '.2f')} | {min(r['overlapping'] for r in g)}–"
                             f"{max(r['overlapping'] for r in g)} |")
    with atomic_write(os.path.join(args.out, "jam_starts.md")) as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
