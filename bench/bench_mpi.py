#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Strong scaling of the distributed deposition (issue 16): one yade process against yade.mpy on
1 master + W workers, the same dense start, the same steps.

For each n: n carrots (polyell.assembly, seed 0) relaxed by the Monte Carlo method in a walled
box (McOptions.preset("fast")), written as OUT/start-<n>/packing.csv; then
`yade -n -x scripts/deposit.py --engine yade --from START --max-steps K` (the bed settling
under gravity, contacts from the first step: the costly phase of a deposit) in one process and
under `mpiexec -n R` for each R. Per run: wall seconds of the run (split and gather included),
per step, speed-up, the communication share per rank (time in yade.mpy's MPI calls over the
run's), peak resident memory per rank, phi and Z at the end.

    PYTHONPATH=build/python YADE_PREFIX=build/yade-prefix /usr/bin/python3 bench/bench_mpi.py
        [--sizes 2000 20000] [--steps 2000 400] [--ranks 3] [--out bench_out/mpi]

Writes OUT/mpi.json and OUT/mpi.md.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import time

import polyell
from polyell import io, runs
from polyell.io import atomic_write

HERE = os.path.dirname(os.path.abspath(__file__))
DEPOSIT = os.path.join(os.path.dirname(HERE), "scripts", "deposit.py")


def start(n: int, out: str) -> dict:
    folder = os.path.join(out, f"start-{n}")
    if os.path.exists(os.path.join(folder, "summary.json")):
        return io.read_summary(os.path.join(folder, "summary.json"))
    a = polyell.assembly("carrot", n, 0)
    t = time.perf_counter()
    r = runs.relax(a, 0, options=polyell.McOptions.preset("fast"), boundary=polyell.McBoundary.walls,
                   shape="carrot")
    io.write_packing(os.path.join(folder, "packing.csv"), a, r.positions, r.orientations)
    summary = {"shape": "carrot", "n": n, "mc_seconds": time.perf_counter() - t,
               "mc_steps": r.info["steps"]}
    io.write_summary(os.path.join(folder, "summary.json"), summary)
    return summary


def deposit(start_dir: str, out: str, steps: int, ranks: int) -> dict:
    env = dict(os.environ, OMP_NUM_THREADS="1")
    cmd = [shutil.which("yade"), "-n", "-x", DEPOSIT, "--engine", "yade", "--from", start_dir,
           "--max-steps", str(steps), "--out", out, "--no-vtk", "--quiet"]
    if ranks > 1:
        launcher = [shutil.which("mpiexec"), "--allow-run-as-root", "--oversubscribe", "-n", str(ranks)]
        for k in ("PYTHONPATH", "YADE_PREFIX", "OMP_NUM_THREADS"):
            if k in env:
                launcher += ["-x", k]
        cmd = launcher + cmd
    t = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, stdin=subprocess.DEVNULL)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)}: rc {proc.returncode}\n{proc.stdout[-2000:]}\n{proc.stderr[-2000:]}")
    s = io.read_summary(os.path.join(out, "summary.json"))
    e = s["engine_details"]
    row = {"ranks": ranks, "steps": s["steps"], "run_s": s["seconds"]["run"],
           "process_s": time.perf_counter() - t, "phi": s["packing_fraction"],
           "z": s["coordination_number"], "stop_reason": s["stop_reason"]}
    if ranks > 1:
        m = e["mpi"]
        row["communication_share"] = [c / w for c, w in zip(m["communication_seconds"], m["steps_seconds"])]
        row["peak_memory_bytes"] = m["peak_memory_bytes"]
        row["particles_per_worker"] = m["particles_per_worker"]
        row.update(split_s=m["split_seconds"][0], gather_s=m["gather_seconds"][0],
                   steady_per_step_ms=1e3 * m["steps_seconds"][0] / m["timed_steps"])
    else:
        row["peak_memory_bytes"] = [e.get("peak_memory_bytes")]
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[2000, 20000])
    ap.add_argument("--steps", type=int, nargs="+", default=[2000, 400],
                    help="DEM steps per size (multiples of the rest check's 200)")
    ap.add_argument("--ranks", type=int, nargs="+", default=[3])
    ap.add_argument("--out", default="bench_out/mpi")
    args = ap.parse_args()
    if len(args.steps) != len(args.sizes):
        ap.error("--steps needs one value per size")
    os.makedirs(args.out, exist_ok=True)
    rows = []
    for n, steps in zip(args.sizes, args.steps):
        st = start(n, args.out)
        folder = os.path.join(args.out, f"start-{n}")
        for ranks in [1] + args.ranks:
            row = deposit(folder, os.path.join(args.out, f"run-{n}-r{ranks}"), steps, ranks)
            row.update(n=n, per_step_ms=1e3 * row["run_s"] / row["steps"], mc_s=st["mc_seconds"])
            rows.append(row)
            print(json.dumps(row), flush=True)
    for r in rows:
        base = next(b for b in rows if b["n"] == r["n"] and b["ranks"] == 1)
        r.setdefault("steady_per_step_ms", r["per_step_ms"])
        r["speedup"] = base["run_s"] / r["run_s"]
        r["steady_speedup"] = base["steady_per_step_ms"] / r["steady_per_step_ms"]
    with atomic_write(os.path.join(args.out, "mpi.json")) as f:
        json.dump({"rows": rows, "cpus": os.cpu_count()}, f, indent=1)
    lines = ["| n | ranks (workers) | steps | run s | split s | gather s | ms / step (steps) | "
             "speed-up: steps / run | communication share of the steps per rank | peak MB per "
             "rank | phi | Z |", "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        share = ", ".join(f"{x:.0%}" for x in r.get("communication_share", [])) or "-"
        mem = ", ".join(f"{(m or 0) / 2**20:.0f}" for m in r["peak_memory_bytes"])
        split = f"{r['split_s']:.1f}" if "split_s" in r else "-"
        gather = f"{r['gather_s']:.1f}" if "gather_s" in r else "-"
        lines.append(f"| {r['n']} | {r['ranks']} ({max(r['ranks'] - 1, 1)}) | {r['steps']} | "
                     f"{r['run_s']:.1f} | {split} | {gather} | {r['steady_per_step_ms']:.2f} | "
                     f"{r['steady_speedup']:.2f} / {r['speedup']:.2f} | {share} | {mem} | "
                     f"{r['phi']:.4f} | {r['z']:.2f} |")
    with atomic_write(os.path.join(args.out, "mpi.md")) as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
