# SPDX-License-Identifier: MIT
"""A deposition distributed over 3 MPI ranks by yade.mpy (scripts/deposit.py --engine yade under
mpiexec) against the one-process run of the same assembly: a complete packing, the same physics.

Skipped without yade, without polyell's plugin or without mpiexec (Debian's yade brings
openmpi-bin and python3-mpi4py).
"""
import json
import os
import shutil
import subprocess

import numpy as np
import pytest

from polyell import io, vtkfiles
from polyell.yade_bridge import distributed

YADE = shutil.which("yade")
MPIEXEC = shutil.which("mpiexec")
pytestmark = [pytest.mark.skipif(YADE is None or MPIEXEC is None, reason="yade or mpiexec missing"),
              pytest.mark.skipif(os.environ.get("POLYELL_YADE_PLUGIN") == "OFF",
                                 reason="polyell's YADE plugin is not built (see cmake's output)")]

SOURCE = os.environ.get("POLYELL_SOURCE_DIR") or os.path.dirname(os.path.dirname(
    os.path.dirname(os.path.abspath(__file__))))
DEPOSIT = os.path.join(SOURCE, "scripts", "deposit.py")
SCENE = ("--engine", "yade", "--shape", "prolate", "--n", "200", "--seed", "2", "--quiet")


def _env():
    env = dict(os.environ, OMP_NUM_THREADS="1")
    here = os.path.dirname(os.path.dirname(os.path.abspath(io.__file__)))
    env["PYTHONPATH"] = os.pathsep.join(p for p in (here, env.get("PYTHONPATH")) if p)
    return env


def _run(cmd, out):
    proc = subprocess.run(cmd + ["--out", str(out)], capture_output=True, text=True, timeout=400,
                          env=_env(), stdin=subprocess.DEVNULL)
    assert proc.returncode == 0, f"rc={proc.returncode}\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    return json.loads((out / "summary.json").read_text())


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("mpi")
    one = _run([YADE, "-n", "-x", DEPOSIT, *SCENE], base / "one")
    env_names = [k for k in ("PYTHONPATH", "YADE_PREFIX", "OMP_NUM_THREADS") if k in _env()]
    launcher = [MPIEXEC, "--allow-run-as-root", "--oversubscribe", "-n", "3"]
    for k in env_names:
        launcher += ["-x", k]
    three = _run(launcher + [YADE, "-n", "-x", DEPOSIT, *SCENE], base / "three")
    return base, one, three


def test_distributed_packing_is_complete(runs):
    base, one, three = runs
    assert one["mpi_ranks"] == 1 and three["mpi_ranks"] == 3
    mpi = three["engine_details"]["mpi"]
    assert sum(mpi["particles_per_worker"]) == 200 and min(mpi["particles_per_worker"]) == 100
    assert len(mpi["steps_seconds"]) == 3 and all(
        0 <= c <= s for c, s in zip(mpi["communication_seconds"], mpi["steps_seconds"]))
    assert 0 < mpi["timed_steps"] < three["steps"] and all(m > 0 for m in mpi["peak_memory_bytes"])
    assert three["stop_reason"] == "rest" and one["stop_reason"] == "rest"
    p = io.read_packing(base / "three" / "packing.csv")
    assert p.n == 200 and np.array_equal(p.ids, np.arange(200))
    lo, hi = np.array(three["container_lo"]), np.array(three["container_hi"])
    assert np.all(p.positions > lo) and np.all(p.positions[:, :2] < hi[:2])
    speed = np.linalg.norm(p.velocities, axis=1)  # at rest (a few surface grains may rock)
    assert np.mean(speed < 0.05) > 0.95 and np.median(speed) < 0.01
    c = io.read_contacts(base / "three" / "contacts.csv")  # depths finite: kept through the merge
    assert len(c["i"]) > 200 and np.all(c["depth"] > 0) and np.all(c["depth"] < 0.05)
    # Every contact once: no pair twice (pairs across two subdomains live on both workers).
    pairs = set(zip(c["i"].tolist(), c["j"].tolist()))
    assert len(pairs) == len(c["i"])
    # The VTK files say which rank integrated each particle; no scene.yade.gz (no rank holds all).
    d = vtkfiles.read_vtp(base / "three" / "particles.vtp")
    ranks = d["data"][vtkfiles.RANK_FIELD].reshape(200, -1)[:, 0]
    assert sorted(set(ranks.tolist())) == [1, 2] and np.bincount(ranks).tolist() == [0, 100, 100]
    assert not (base / "three" / "scene.yade.gz").exists() and (base / "one" / "scene.yade.gz").exists()


def test_distributed_physics_matches_one_process(runs):
    _, one, three = runs
    # The same deposit along another path (the ranks' contacts see each other's bodies one
    # exchange later): phi and Z within the spread of 200-grain deposits (seed to seed, the
    # bench: +-0.015 in phi, +-0.15 in Z).
    assert abs(three["packing_fraction"] - one["packing_fraction"]) < 0.03
    assert abs(three["coordination_number"] - one["coordination_number"]) < 0.4
    assert abs(three["max_overlap"] - one["max_overlap"]) < 0.5 * one["max_overlap"] + 1e-3
    ld = three["engine_details"]["dt"]
    assert ld == one["engine_details"]["dt"]  # every rank the same dt


def test_slabs_and_launch_detection():
    x = np.array([[3.0, 0, 0], [1.0, 0, 0], [2.0, 0, 0], [0.0, 0, 0], [5.0, 0, 0], [4.0, 0, 0]])
    assert distributed.assign_subdomains(x, 2, 0).tolist() == [2, 1, 1, 1, 2, 2]
    assert distributed.assign_subdomains(x, 3, 0).tolist() == [2, 1, 2, 1, 3, 3]
    assert distributed.launched_ranks({}) == 1
    assert distributed.launched_ranks({"OMPI_COMM_WORLD_SIZE": "4"}) == 4
    assert distributed.launched_ranks({"PMI_SIZE": "2"}) == 2
    assert distributed.launched_ranks({"SLURM_NTASKS": "8"}) == 1  # an allocation, not srun
    assert distributed.launched_ranks({"SLURM_NTASKS": "8", "SLURM_STEP_ID": "0"}) == 8
    cores = os.cpu_count()
    assert distributed.master_nice(3, {"OMPI_COMM_WORLD_LOCAL_SIZE": str(cores + 1)}) == 10
    assert distributed.master_nice(3, {"OMPI_COMM_WORLD_LOCAL_SIZE": str(cores)}) == 0
    assert distributed.master_nice(3, {"POLYELL_MPI_MASTER_NICE": "5"}) == 5


def test_bad_start_stops_every_rank(tmp_path):
    # The start is read on rank 0 only: its error must reach the others, not leave them waiting.
    launcher = [MPIEXEC, "--allow-run-as-root", "--oversubscribe", "-n", "3"]
    for k in ("PYTHONPATH", "YADE_PREFIX"):
        if k in _env():
            launcher += ["-x", k]
    proc = subprocess.run(launcher + [YADE, "-n", "-x", DEPOSIT, "--engine", "yade", "--from",
                                      str(tmp_path / "missing"), "--out", str(tmp_path / "o")],
                          capture_output=True, text=True, timeout=120, env=_env(),
                          stdin=subprocess.DEVNULL)
    assert proc.returncode != 0
    assert (proc.stdout + proc.stderr).count("deposit.py: error:") == 3  # every rank says why
    assert "missing" in proc.stderr and not (tmp_path / "o" / "summary.json").exists()
