#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Memory per particle of both engines, and the largest n that fits in a given memory.

Each measurement runs in a child process of its own, so its peak resident set (VmHWM) is that
run's alone; the child's resident set just before the engine is built (the interpreter, numpy,
polyell and the input arrays) is subtracted. Per particle: the peak over n, and the slope between
the two largest sizes (what one more particle costs, the constant part removed); the largest n
that fits is (memory - the constant part) / slope.

- DEM: a bed. The start is the fast Monte Carlo preset in a hard-wall cube (a dense packing,
  made once per shape and size by a child of its own and cached under OUT/starts), handed to
  DemScene as particles in an open-top box of the same floor (bench/run.py's dense start); on one
  thread it settles under gravity until its contacts grow by less than 5 % over 250 steps (at
  most --dem-steps), so its candidate pairs and contact histories are those of a packed bed (the
  worst case: a pour holds fewer pairs).
- MC: the default (jammed) relaxation of polyell.assembly(shape, n, seed) in a periodic box, on
  two threads, to convergence or --mc-steps steps (its neighbour lists are largest at the end,
  the densest state).

    PYTHONPATH=build/python /usr/bin/python3 bench/bench_memory.py [--sizes 1000 10000 100000]
        [--shapes sphere carrot] [--memory-gib 24] [--out bench_out/memory]

Writes OUT/memory.json (every run) and OUT/memory.md (the table).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

import numpy as np


def _status_kib(field: str) -> int:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(field + ":"):
                return int(line.split()[1])
    raise RuntimeError(f"/proc/self/status has no {field}")


def child_start(shape: str, n: int, seed: int, path: str) -> dict:
    import polyell
    from polyell import _core
    from polyell.io import atomic_write
    semi = polyell.assembly(shape, n, seed=seed)
    mc = _core.MonteCarloPacking(semi, seed=seed, options=_core.McOptions.preset("fast"),
                                 boundary="walls", threads=2)
    t0 = time.perf_counter()
    if not mc.run(max_steps=50_000):
        raise RuntimeError(f"the fast MC start of {n} {shape} particles did not converge")
    lo = np.asarray(mc.box_lo, float)
    with atomic_write(path, "wb", encoding=None) as f:
        np.savez(f, semi=semi, x=mc.positions, q=mc.orientations, lo=lo,
                 hi=lo + np.asarray(mc.box_size, float))
    return {"steps": mc.steps, "seconds": time.perf_counter() - t0}


def child_dem(path: str, max_steps: int) -> dict:
    from polyell import _core
    d = np.load(path)
    semi, x, q, lo, hi = (np.array(d[k]) for k in ("semi", "x", "q", "lo", "hi"))
    base = _status_kib("VmRSS")
    scene = _core.DemScene(semi, x, q, _core.Material(), _core.Container(lo, hi), threads=1)
    steps, before = 0, 0
    while steps < max_steps:
        scene.step(250)
        steps += 250
        now = len(scene.contacts()["i"])
        if 0 < now < 1.05 * before:
            break
        before = now
    st = scene.stats()
    return {"base_kib": base, "peak_kib": _status_kib("VmHWM"),
            "candidate_pairs": int(st["candidate_pairs"]),
            "contacts": int(len(scene.contacts()["i"])), "steps": steps}


def child_mc(shape: str, n: int, seed: int, max_steps: int) -> dict:
    import polyell
    from polyell import _core
    semi = polyell.assembly(shape, n, seed=seed)
    base = _status_kib("VmRSS")
    mc = _core.MonteCarloPacking(semi, seed=seed, threads=2)
    t0 = time.perf_counter()
    converged = mc.run(max_steps=max_steps)
    return {"base_kib": base, "peak_kib": _status_kib("VmHWM"), "converged": bool(converged),
            "steps": mc.steps, "seconds": time.perf_counter() - t0,
            "overlapping_pairs": int(mc.overlap_count)}


def in_child(*args: str) -> dict:
    """Run this script as a child with `args`; its last stdout line is the result (JSON)."""
    out = subprocess.run([sys.executable, os.path.abspath(__file__), "--child", *args],
                         check=True, stdout=subprocess.PIPE, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def fit(rows: list[dict]) -> dict:
    """Bytes per particle (the slope between the two largest n) and the constant part."""
    rows = sorted(rows, key=lambda r: r["n"])
    used = [1024 * (r["peak_kib"] - r["base_kib"]) for r in rows]
    if len(rows) < 2:
        return {"slope": used[-1] / rows[-1]["n"], "constant": 0.0}
    (n1, u1), (n2, u2) = (rows[-2]["n"], used[-2]), (rows[-1]["n"], used[-1])
    slope = (u2 - u1) / (n2 - n1)
    return {"slope": slope, "constant": u2 - slope * n2}


def main() -> None:
    if len(sys.argv) > 1 and sys.argv[1] == "--child":
        kind, args = sys.argv[2], sys.argv[3:]
        if kind == "start":
            r = child_start(args[0], int(args[1]), int(args[2]), args[3])
        elif kind == "dem":
            r = child_dem(args[0], int(args[1]))
        else:
            r = child_mc(args[0], int(args[1]), int(args[2]), int(args[3]))
        print(json.dumps(r))
        return
    from polyell.io import atomic_write
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--sizes", type=int, nargs="+", default=[1000, 10_000, 100_000])
    p.add_argument("--shapes", nargs="+", default=["sphere", "carrot"])
    p.add_argument("--engines", nargs="+", default=["dem", "mc"], choices=["dem", "mc"])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--dem-steps", type=int, default=5000)
    p.add_argument("--mc-steps", type=int, default=100_000)
    p.add_argument("--memory-gib", type=float, default=24.0)
    p.add_argument("--out", default=os.path.join("bench_out", "memory"))
    args = p.parse_args()
    os.makedirs(os.path.join(args.out, "starts"), exist_ok=True)
    rows = []
    for shape in args.shapes:
        for n in args.sizes:
            for engine in args.engines:
                if engine == "dem":
                    start = os.path.join(args.out, "starts", f"{shape}_{n}_{args.seed}.npz")
                    if not os.path.exists(start):
                        in_child("start", shape, str(n), str(args.seed), start)
                    r = in_child("dem", start, str(args.dem_steps))
                else:
                    r = in_child("mc", shape, str(n), str(args.seed), str(args.mc_steps))
                r.update(engine=engine, shape=shape, n=n)
                rows.append(r)
                extra = (f"{r['steps']} steps, pairs {r['candidate_pairs']}, contacts {r['contacts']}" if engine == "dem" else
                         f"{'converged' if r['converged'] else 'NOT converged'} in {r['steps']} steps, "
                         f"{r['seconds']:.0f} s")
                print(f"{engine} {shape} n={n}: {1024 * (r['peak_kib'] - r['base_kib']) / n:.0f} B a particle "
                      f"(peak {r['peak_kib'] / 1024:.0f} MiB, base {r['base_kib'] / 1024:.0f} MiB; {extra})",
                      flush=True)
    with atomic_write(os.path.join(args.out, "memory.json")) as f:
        json.dump(rows, f, indent=1)
    memory = args.memory_gib * 2**30
    lines = [f"Peak resident set above the child's before the engine (seed {args.seed}); "
             f"largest n in {args.memory_gib:g} GiB from the slope between the two largest sizes.", "",
             "| engine | shape | " + " | ".join(f"n = {n}: B / particle" for n in args.sizes)
             + " | slope B / particle | largest n |",
             "|---|---|" + "---|" * (len(args.sizes) + 2)]
    for engine in args.engines:
        for shape in args.shapes:
            g = [r for r in rows if (r["engine"], r["shape"]) == (engine, shape)]
            f = fit(g)
            per = [1024 * (r["peak_kib"] - r["base_kib"]) / r["n"] for r in sorted(g, key=lambda r: r["n"])]
            base = max(r["base_kib"] for r in g) * 1024
            largest = (memory - base - max(f["constant"], 0.0)) / f["slope"] if f["slope"] > 0 else float("inf")
            lines.append(f"| {engine} | {shape} | " + " | ".join(f"{v:.0f}" for v in per)
                         + f" | {f['slope']:.0f} | {largest:.2e} |")
    with atomic_write(os.path.join(args.out, "memory.md")) as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
