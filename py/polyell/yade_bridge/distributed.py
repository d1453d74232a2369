# SPDX-License-Identifier: MIT
"""A YADE-loop deposition (polyell.yade_bridge.native) distributed over MPI ranks by YADE's own
yade.mpy: `mpiexec -n N yade -n -x scripts/deposit.py --engine yade ...`.

How yade.mpy splits the scene (YADE 2023.02a, py/yade/mpy.py): rank 0, the master, keeps the
walls (subdomain 0) and no particles; each worker k = 1..N-1 integrates the bodies with
``b.subdomain == k`` and holds copies of the others' bodies whose boxes meet its subdomain's
(the union of its bodies' Aabbs), their states exchanged after every step. A pair across two
subdomains is computed on both workers, each applying the force on its own body (our geometry
and law are functions of the two states and the pair's own history, so both see the same
contact); forces on the walls are summed on the master. Bodies travel between ranks through
YADE's serialization (PolyEllipsoid, its Aabb and geometry, the PolyellMindlin physics are
all registered classes; PolyEllipsoidGeom saves the depth ScGeom does not).

What it takes here (each measured: without it the run is wrong or hangs):
- the collider labelled "collider" (mpy calls the global name; polyell.yade.engines() does),
  its verletDist positive and absolute (mpy copies it before the collider could resolve a
  negative one from Sphere radii, which PolyEllipsoid scenes have none of);
- every material in O.materials, the same dt on every rank (native.deposition computes it from
  the semi-axes, not from the bodies a rank holds);
- the rest check collective (NativeScene.check with a communicator: the master holds no
  particle, a check on it alone would stop it alone and leave the workers waiting);
- subdomains that the bodies stay in: vertical slabs along the container's longer horizontal
  side, split at the quantiles of the particles' centroids, so each worker gets 1/(N-1) of them
  and a falling grain stays in its slab (mpy's own bisection cuts the tall column along z, and
  its bodies would fall out of their subdomains' boxes);
- no rank holding the whole scene, so that memory scales: the start is made on rank 0 and its
  arrays broadcast, each rank creates only its own bodies (mpy's DISTRIBUTED_INSERT; the walls on
  the master), and at the end the states and contacts are gathered as arrays, not the bodies
  (mpy's mergeScene would rebuild every body and interaction on rank 0): no scene.yade.gz then.
"""
from __future__ import annotations

import os
import time

import numpy as np

__all__ = ["abort", "assign_subdomains", "comm", "finalize", "launched_ranks", "master_nice",
           "on_master", "peak_memory", "run", "share"]

# What the MPI launchers export (Open MPI, MPICH/Hydra and PMIx, Slurm's srun).
_SIZE_VARIABLES = ("OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE", "SLURM_NTASKS")


def launched_ranks(environ=None) -> int:
    """The number of MPI ranks this process was launched with (1 outside mpiexec)."""
    env = os.environ if environ is None else environ
    for name in _SIZE_VARIABLES[:3]:  # SLURM_NTASKS is set in a whole allocation: only with srun
        if env.get(name):
            return int(env[name])
    if env.get("SLURM_STEP_ID") and env.get("SLURM_NTASKS"):
        return int(env["SLURM_NTASKS"])
    return 1


def assign_subdomains(positions, workers: int, axis: int) -> np.ndarray:
    """Subdomain 1..workers of each particle: slabs along `axis` at the quantiles of the
    centroids (equal counts, ties by index)."""
    x = np.asarray(positions, float)[:, axis]
    order = np.argsort(x, kind="stable")
    out = np.empty(len(x), np.int64)
    out[order] = 1 + (np.arange(len(x)) * workers) // max(len(x), 1)
    return out


def comm():
    """MPI.COMM_WORLD (mpi4py, as yade.mpy uses it)."""
    from mpi4py import MPI  # noqa: PLC0415

    return MPI.COMM_WORLD


def on_master(fn):
    """fn() on rank 0, its result broadcast to every rank; an error there (a bad --from file,
    say) raised as ValueError on every rank, so that none waits for the others."""
    c = comm()
    if c.rank == 0:
        try:
            msg = ("ok", fn())
        except (ValueError, RuntimeError, OSError, KeyError) as e:
            msg = ("error", str(e))
        c.bcast(msg, root=0)
    else:
        msg = c.bcast(None, root=0)
    if msg[0] == "error":
        raise ValueError(msg[1])
    return msg[1]


def share(positions, container, ranks: int) -> tuple[np.ndarray, int]:
    """(subdomain of each particle, axis): assign_subdomains over ranks - 1 workers along the
    container's longer horizontal side. ValueError when there are more workers than particles."""
    workers = int(ranks) - 1
    if workers < 1:
        raise ValueError(f"a distributed run needs at least 2 MPI ranks (a master and a worker), got {ranks}")
    if workers > len(positions):
        raise ValueError(f"{ranks} MPI ranks give {workers} workers for {len(positions)} particles: "
                         "use fewer ranks")
    lo, hi = (np.asarray(v, float) for v in container)
    axis = int(np.argmax((hi - lo)[:2]))
    return assign_subdomains(positions, workers, axis), axis


def run(scene, subdomains, axis: int, max_iterations: int, quiet: bool = False):
    """Run the NativeScene `scene` with yade.mpy until its rest check or the iteration cap
    stops it. Each rank built only its own particles (native.deposition(owned=subdomains ==
    rank); the master the walls): yade.mpy's DISTRIBUTED_INSERT, no scene is sent whole. At
    the end the particles' states and the contacts are gathered on rank 0 (each contact from
    the rank that counts it), not the bodies: rank 0 never holds the whole scene.

    Returns (info, result): info = {"rank", "ranks", "axis", "particles_per_worker" and, on
    rank 0, "timed_steps" and per rank: "split_seconds" (yade.mpy's split and the first step),
    "steps_seconds" (the other steps), "gather_seconds", "communication_seconds" (of the steps'
    time, in yade.mpy's MPI calls: its timing_comm), "peak_memory_bytes"}; result on rank 0:
    (centroids, q_shape, velocities, angular velocities, contacts) as NativeScene.state() and
    contacts() give them in one process; None elsewhere."""
    from yade import mpy as mp  # noqa: PLC0415  (configures from MPI.COMM_WORLD on import)
    from yade import wrapper  # noqa: PLC0415

    O = wrapper.Omega()
    ranks, rank = int(mp.numThreads), int(mp.rank)
    sub = np.asarray(subdomains, np.int64)
    mine = np.flatnonzero(sub == rank)
    for k in mine:
        O.bodies[int(scene.body_ids[k])].subdomain = rank
    if rank == 0:
        os.nice(master_nice(ranks))
    mp.VERBOSE_OUTPUT = False
    mp.ACCUMULATE_FORCES = True  # wall forces summed on the master (the floor's load)
    mp.DISTRIBUTED_INSERT = True
    mp.MAX_RANK_OUTPUT = 0
    scene.distribute(mp.comm, rank)
    clock = [time.perf_counter()]
    try:
        mp.mpirun(1)  # the split: subdomain bodies, bounds, the intersections' mirror bodies
        clock.append(time.perf_counter())
        start_iter = int(O.iter)
        mp.timing_comm.clear()  # the communication share of the steps, not of the split
        if scene.stop_reason is None and O.iter < max_iterations:
            mp.mpirun(int(max_iterations) - int(O.iter))
        clock.append(time.perf_counter())
        comm_s = sum(v[1] for v in mp.timing_comm.timings.values())
        steps = int(O.iter) - start_iter
        local = (mine, *scene.state(mine), scene.contacts(rank=rank))
        parts = mp.comm.gather(local, root=0)
        clock.append(time.perf_counter())
    except Exception as e:  # noqa: BLE001  (one rank failing alone would leave the rest waiting)
        print(f"[polyell/mpi] rank {rank}: {type(e).__name__}: {e}", flush=True)
        abort(1)
    if scene.stop_reason is None and O.iter >= max_iterations:
        scene.stop_reason = "step_cap"  # mpirun's count ran out between two rest checks
    split_s, steps_s, gather_s = np.diff(clock)
    stats = mp.comm.gather((split_s, steps_s, gather_s, comm_s, peak_memory()), root=0)
    scene.distribute(None, 0)
    info = {"rank": rank, "ranks": ranks, "axis": "xy"[axis],
            "particles_per_worker": np.bincount(sub, minlength=ranks)[1:].tolist()}
    if rank != 0:
        return info, None
    info["timed_steps"] = steps
    for k, name in enumerate(("split_seconds", "steps_seconds", "gather_seconds",
                              "communication_seconds", "peak_memory_bytes")):
        info[name] = [s[k] for s in stats]
    n = len(sub)
    idx = np.concatenate([p[0] for p in parts])
    if not np.array_equal(np.sort(idx), np.arange(n)):
        raise RuntimeError(f"the ranks returned {len(idx)} particles for {n} (some lost or twice)")
    arrays = [np.empty((n, width)) for width in (3, 4, 3, 3)]  # x, q_shape, v, omega
    for p in parts:
        for c, arr in enumerate(arrays):
            arr[p[0]] = p[c + 1]
    contacts = {key: np.concatenate([p[5][key] for p in parts]) for key in parts[0][5]}
    if not quiet:
        share_ = [s[3] / s[1] if s[1] > 0 else 0.0 for s in stats]
        print(f"[polyell/mpi] {ranks} ranks: split {split_s:.1f} s, {steps} steps in "
              f"{steps_s:.1f} s (communication {', '.join(f'{x:.0%}' for x in share_)} of it "
              f"per rank), gather {gather_s:.1f} s", flush=True)
    return info, (*arrays, contacts)


def master_nice(ranks: int, environ=None) -> int:
    """The niceness rank 0 takes: POLYELL_MPI_MASTER_NICE if set, else 10 when this machine has
    fewer cores than ranks. The master holds no particles, but waits for the workers in MPI
    calls that poll; on an oversubscribed machine (Open MPI then yields when idle) a lower
    priority leaves the cores to the workers (measured, 2 cores, 3 ranks, 2e4 carrots: 400
    steps in 15.4 s at 0, 12.4 s at 10; at 19 with yielding off, 583 s: the workers then spin
    while the master waits for a core)."""
    env = os.environ if environ is None else environ
    if env.get("POLYELL_MPI_MASTER_NICE"):
        return int(env["POLYELL_MPI_MASTER_NICE"])
    local = int(env.get("OMPI_COMM_WORLD_LOCAL_SIZE") or env.get("MPI_LOCALNRANKS") or ranks)
    return 10 if local > (os.cpu_count() or 1) else 0


def peak_memory() -> int | None:
    """This process's peak resident memory (bytes; Linux VmHWM), None where unknown."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return None


def finalize() -> None:
    """MPI_Finalize (every rank, at the end of the script)."""
    from yade import mpy as mp  # noqa: PLC0415

    mp.MPI.Finalize()


def abort(code: int = 1) -> None:
    """Stop every rank (an error on one would leave the others waiting in a collective)."""
    from yade import mpy as mp  # noqa: PLC0415

    mp.comm.Abort(code)
