# SPDX-License-Identifier: MIT
"""What scripts/deposit.py and scripts/mc_relax.py share: option checks, failing cleanly,
checkpoints and the output folder (every file written atomically).

Output folder DIR:
    packing.csv      particles (polyell.io; + velocities for DEM)
    contacts.csv     contacts (DEM: engine contacts with forces; MC: geometric, force 0)
    summary.json     method, shape, n, seed, engine, packing_fraction (+ definition),
                     coordination_number (+ definition), steps, wall_seconds, stop_reason,
                     parameters, ...
    particles.vtp    surface meshes of the final state with the per-particle fields
                     (polyell.vtkfiles: VTK XML PolyData, binary, compressed; ParaView)
    centers.vtp      one vertex a particle: the same fields and its orientation (to glyph)
    container.vtp    the walls (when there are walls)
    history.csv      the monitor's rows: energies (DEM) or overlap (MC) per iteration
    scene.yade.gz    O.save() of the final YADE scene
    checkpoint/      packing.csv + state.json, refreshed every --checkpoint-every steps
    vtk/             particles_<step>.vtp every --vtk-every steps and particles.pvd, the
                     time series ParaView opens
"""
from __future__ import annotations

import contextlib
import hashlib
import math
import os
import signal
import sys

import numpy as np

from polyell import io, vtkfiles

__all__ = ["PeriodicOutputs", "load_checkpoint", "run_main", "save_state",
           "write_checkpoint", "write_history", "write_outputs"]


def run_main(prog: str, main, argv) -> None:
    """Run a script's main(argv): errors print "<prog>: error: <message>" and exit 1 under
    ``yade -x`` (or ``yade -n -x``); in an interactive yade session the shell stays open."""
    try:
        main(argv)
    except SystemExit:
        raise
    except (ValueError, RuntimeError, TypeError, OSError, KeyError) as e:
        print(f"{prog}: error: {e}", file=sys.stderr, flush=True)
        if _exit_after():
            sys.exit(1)
        return
    if _exit_after():
        sys.exit(0)


def _exit_after() -> bool:
    try:
        import yade.runtime  # noqa: PLC0415

        return bool(yade.runtime.opts.exitAfter)
    except (ImportError, AttributeError):
        return True


def install_signal_handlers() -> None:
    """SIGINT/SIGTERM pause the YADE run so the script writes what it has, then exits 130/143."""
    from yade import wrapper  # noqa: PLC0415

    def handler(signum, frame):  # noqa: ARG001
        install_signal_handlers.received = signum
        wrapper.Omega().pause()

    install_signal_handlers.received = None
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, handler)


# --------------------------------------------------------------------------- outputs


def save_state(path) -> None:
    """O.save() atomically (YADE writes in place, so save to a temporary name first).

    Engines labelled "checkpoint" or "monitor" call objects of the running script: they are
    dropped first, so the saved scene runs on in a fresh session (``yade scene.yade.gz``).
    """
    from yade import wrapper  # noqa: PLC0415

    O = wrapper.Omega()
    O.engines = [e for e in O.engines if getattr(e, "label", "") not in ("checkpoint", "monitor")]
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    base = os.path.basename(path)
    tmp = os.path.join(folder, ".tmp-" + base)  # keeps the .yade.gz suffix YADE looks at
    O.save(tmp)
    with open(tmp, "rb") as f:
        os.fsync(f.fileno())
    os.replace(tmp, path)


def _compressor(name):
    return None if name in (None, "none") else name


def vtk_particles(path, semi_axes, positions, orientations, velocities=None, contacts=None, *,
                  resolution: int = 8, compressor: str = "zlib") -> int:
    """particles.vtp: the meshes with vtkfiles.particle_fields (speed when there are
    velocities; coordination and mean contact force when there are contacts); returns its
    bytes."""
    fields = vtkfiles.particle_fields(semi_axes, orientations, velocities, contacts)
    return vtkfiles.write_particles(path, semi_axes, positions, orientations, fields,
                                    resolution=resolution, compressor=_compressor(compressor))


def vtk_options(args) -> dict:
    """vtk_particles' keywords from a script's --vtk-resolution / --vtk-compressor."""
    return {"resolution": int(args.vtk_resolution), "compressor": args.vtk_compressor}


def write_outputs(out, *, semi_axes, positions, orientations, velocities=None,
                  angular_velocities=None, contacts=None, summary: dict, container=None,
                  vtk: bool = True, yade_state: bool = True, history=None,
                  vtk_options: dict | None = None, vtk_fields: dict | None = None) -> list[str]:
    """Write the output folder; returns the file names written. The summary goes last, so its
    presence means the rest is complete. history: the run's monitor rows (history.csv).
    vtk_options: vtk_particles' resolution and compressor (the scripts' --vtk-* options); the
    particles file's size goes into the summary ("vtk_bytes"). vtk_fields: more per-particle
    fields for the VTK files (name -> (n,) array; e.g. the MPI rank that integrated each)."""
    os.makedirs(out, exist_ok=True)
    written = []
    io.write_packing(os.path.join(out, "packing.csv"), semi_axes, positions, orientations,
                     velocities, angular_velocities)
    written.append("packing.csv")
    if contacts is not None:
        io.write_contacts(os.path.join(out, "contacts.csv"), contacts)
        written.append("contacts.csv")
    summary = dict(summary)
    if vtk:
        opts = dict(vtk_options or {})
        fields = vtkfiles.particle_fields(semi_axes, orientations, velocities, contacts)
        fields.update(vtk_fields or {})
        comp = _compressor(opts.get("compressor", "zlib"))
        summary["vtk_bytes"] = vtkfiles.write_particles(
            os.path.join(out, "particles.vtp"), semi_axes, positions, orientations, fields,
            resolution=opts.get("resolution", 8), compressor=comp)
        vtkfiles.write_centers(os.path.join(out, "centers.vtp"), positions, orientations, fields,
                               compressor=comp)
        written += ["particles.vtp", "centers.vtp"]
        if container is not None:
            vtkfiles.write_box(os.path.join(out, "container.vtp"), container[0], container[1],
                               compressor=comp)
            written.append("container.vtp")
    if history:
        write_history(os.path.join(out, "history.csv"), history)
        written.append("history.csv")
    if yade_state:
        save_state(os.path.join(out, "scene.yade.gz"))
        written.append("scene.yade.gz")
    summary["files"] = written + ["summary.json"]
    io.write_summary(os.path.join(out, "summary.json"), summary)
    return summary["files"]


def write_history(path, rows) -> None:
    """A run's monitor rows (dicts: energies or overlap per iteration) as CSV, the columns the
    union of their keys (nan where a row lacks one)."""
    names = sorted({k for r in rows for k in r})
    with io.atomic_write(path) as f:
        f.write(",".join(names) + "\n")
        for r in rows:
            f.write(",".join(repr(float(r.get(k, math.nan))) for k in names) + "\n")


def write_checkpoint(out, *, semi_axes, positions, orientations, velocities=None,
                     angular_velocities=None, state: dict, engine_state: bytes | None = None) -> None:
    """DIR/checkpoint/{packing.csv,state-<steps>.bin,state.json}, each atomic; state.json last.

    engine_state: the engine's binary snapshot (DemScene/MonteCarloPacking.save_state()). It
    goes to a file named by its step count and state.json records that name and its SHA-256,
    so whenever the process dies, state.json names a complete snapshot; older snapshots are
    removed once the new state.json is in place. A resume from it continues bitwise
    (load_engine_state).
    """
    folder = os.path.join(out, "checkpoint")
    io.write_packing(os.path.join(folder, "packing.csv"), semi_axes, positions, orientations,
                     velocities, angular_velocities)
    state = dict(state)
    name = None
    if engine_state is not None:
        blob = bytes(engine_state)
        name = f"state-{int(state.get('steps', 0)):012d}.bin"
        with io.atomic_write(os.path.join(folder, name), "wb") as f:
            f.write(blob)
        state["engine_state"] = {"file": name, "bytes": len(blob),
                                 "sha256": hashlib.sha256(blob).hexdigest()}
    io.write_summary(os.path.join(folder, "state.json"), state)
    for f in os.listdir(folder):
        if f.startswith("state-") and f.endswith(".bin") and f != name:
            with contextlib.suppress(OSError):
                os.unlink(os.path.join(folder, f))


def load_engine_state(folder, state: dict) -> bytes | None:
    """The engine snapshot a checkpoint's state.json names (None for a checkpoint without one:
    the run then restarts from packing.csv, without contact history or random stream).
    ValueError naming the file when it is missing, truncated or does not match its SHA-256."""
    entry = state.get("engine_state")
    if entry is None:
        return None
    path = os.path.join(folder, "checkpoint", os.path.basename(str(entry.get("file", ""))))
    try:
        with open(path, "rb") as f:
            blob = f.read()
    except OSError as e:
        raise ValueError(f"{path}: engine state named by state.json cannot be read ({e.strerror})") from None
    if len(blob) != entry.get("bytes") or hashlib.sha256(blob).hexdigest() != entry.get("sha256"):
        raise ValueError(f"{path}: engine state is damaged ({len(blob)} bytes, SHA-256 does not "
                         f"match the {entry.get('bytes')} bytes state.json records)")
    return blob


class PeriodicOutputs:
    """PyRunner body writing checkpoints and VTK snapshots every so many engine steps.

    steps(): engine steps done so far (including those before a resume); state(): (semi_axes,
    positions, orientations, velocities, angular velocities); extra(): dict added to the
    checkpoint's state.json (method, box, parameters, ...); engine_state(): the engine's binary
    snapshot (bytes) written next to them, or None for none.
    """

    def __init__(self, out, steps, state, extra, checkpoint_every: int, vtk_every: int,
                 engine_state=None, vtk_options: dict | None = None):
        self.out, self.steps, self.state, self.extra = out, steps, state, extra
        self.engine_state = engine_state
        self.vtk_options = dict(vtk_options or {})
        self.series: list[tuple[int, str]] = []
        self.checkpoint_every, self.vtk_every = int(checkpoint_every), int(vtk_every)
        self._last_ck = self._last_vtk = steps()
        self.snapshots = 0

    def install(self) -> None:
        """Append the PyRunner (label "checkpoint": dropped before O.save)."""
        import __main__  # noqa: PLC0415

        from yade import wrapper  # noqa: PLC0415

        __main__._polyell_periodic_outputs = self
        O = wrapper.Omega()
        O.engines = O.engines + [wrapper.PyRunner(command="_polyell_periodic_outputs()",
                                                  iterPeriod=1, label="checkpoint")]

    def __call__(self) -> None:
        steps = self.steps()
        if self.checkpoint_every and steps - self._last_ck >= self.checkpoint_every:
            self._last_ck = steps
            a, x, q, v, w = self.state()
            write_checkpoint(self.out, semi_axes=a, positions=x, orientations=q, velocities=v,
                             angular_velocities=w, state=dict(self.extra(), steps=steps),
                             engine_state=self.engine_state() if self.engine_state else None)
        if self.vtk_every and steps - self._last_vtk >= self.vtk_every:
            self._last_vtk = steps
            a, x, q, v, _ = self.state()
            name = f"particles_{steps:09d}.vtp"
            vtk_particles(os.path.join(self.out, "vtk", name), a, x, q, v, **self.vtk_options)
            self.series.append((steps, name))
            vtkfiles.write_collection(os.path.join(self.out, "vtk", "particles.pvd"), self._entries())
            self.snapshots += 1

    def _entries(self):
        """The .pvd's entries: the snapshots of this run and, after --resume, those already in
        DIR/vtk from before (files named particles_<step>.vtp)."""
        folder = os.path.join(self.out, "vtk")
        found = {}
        for f in os.listdir(folder):
            if f.startswith("particles_") and f.endswith(".vtp") and f[10:-4].isdigit():
                found[int(f[10:-4])] = f
        found.update(dict(self.series))
        return sorted(found.items())


def load_checkpoint(folder, method: str):
    """(Packing, state dict) of DIR/checkpoint; ValueError naming the file when unusable."""
    ck = os.path.join(folder, "checkpoint")
    state = io.read_summary(os.path.join(ck, "state.json"), required=("method", "steps", "parameters"))
    if state["method"] != method:
        raise ValueError(f"{os.path.join(ck, 'state.json')}: checkpoint of method "
                         f"{state['method']!r}, cannot resume it as {method!r}")
    return io.read_packing(os.path.join(ck, "packing.csv")), state


def check_container(semi_axes, positions, orientations, lo, hi, what: str) -> None:
    """ValueError naming the first particle whose exact AABB leaves the box [lo, hi] (the top
    is open)."""
    from polyell.runs import aabbs  # noqa: PLC0415

    blo, bhi = aabbs(semi_axes, positions, orientations)
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    out = np.any(blo < lo - 1e-9, axis=1) | np.any(bhi[:, :2] > hi[:2] + 1e-9, axis=1)
    if np.any(out):
        k = int(np.argmax(out))
        raise ValueError(f"{what}: particle {k} (centroid {np.asarray(positions)[k].tolist()}) "
                         f"extends outside the container [{lo.tolist()}, {hi.tolist()}]")


def check_overlaps(semi_axes, positions, orientations, max_relative_depth: float, what: str) -> float:
    """Largest pair overlap / (R_i + R_j); ValueError naming the pair beyond the limit."""
    from scipy.spatial import cKDTree  # noqa: PLC0415

    from polyell import PolyEllipsoid, contact  # noqa: PLC0415

    a = np.asarray(semi_axes, float)
    shapes = [PolyEllipsoid(r) for r in a]
    rot = io.quat_to_matrix(orientations)
    origin = np.array([positions[k] - rot[k] @ np.asarray(s.centroid) for k, s in enumerate(shapes)])
    rb = np.array([s.bounding_radius for s in shapes])
    req = np.array([s.equivalent_radius for s in shapes])
    worst = 0.0
    # Candidate pairs from a k-d tree, a block of particles at a time (memory bounded: not the
    # n^2 distances, 3 GB at 2e4, nor every pair within 2 max R_b, 400 MB for 2e4 carrots).
    tree = cKDTree(origin)
    r_max = float(rb.max(initial=0.0))
    for start in range(0, len(a), 2048):
        block = np.arange(start, min(start + 2048, len(a)))
        for i, near in zip(block, tree.query_ball_point(origin[block], rb[block] + r_max)):
            near = np.sort(np.asarray(near, np.int64))
            near = near[near > i]  # each pair once, in index order: the first offender named
            for j in near[np.linalg.norm(origin[near] - origin[i], axis=1) < rb[near] + rb[i]]:
                c = contact(shapes[i], origin[i], orientations[i], shapes[j], origin[j],
                            orientations[j])
                if c is None:
                    continue
                rel = float(c.depth) / (req[i] + req[j])
                worst = max(worst, rel)
                if rel > max_relative_depth:
                    raise ValueError(f"{what}: particles {i} and {j} overlap by "
                                     f"{float(c.depth):.4g} m ({rel:.3g} of R_i + R_j; limit "
                                     f"{max_relative_depth})")
    return worst
