# SPDX-License-Identifier: MIT
"""Packing files: packing.csv, contacts.csv, summary.json and legacy VTK meshes.

Every writer is atomic: it writes a temporary file in the destination folder, flushes and
fsyncs it, then ``os.replace``s it onto the final name (and fsyncs the folder), so a reader
sees either the previous file or the complete new one, never half a file.

Every reader validates what it reads and raises ``ValueError`` naming the file, the line and
the offending value (missing column, non-number, NaN, negative semi-axis, truncated row, ...).

packing.csv columns (SI units):
    id                    particle index (integer >= 0, unique)
    xp,xn,yp,yn,zp,zn     semi-axes x+, x-, y+, y-, z+, z- (m, > 0)
    x,y,z                 centroid, world (m)
    qw,qx,qy,qz           unit quaternion, shape frame -> world
    vx,vy,vz,wx,wy,wz     optional (DEM): centroid velocity (m/s), angular velocity (rad/s)
"""
from __future__ import annotations

import contextlib
import csv
import io as _io
import json
import math
import os
import tempfile

import numpy as np

__all__ = [
    "CONTACT_COLUMNS",
    "PACKING_COLUMNS",
    "VELOCITY_COLUMNS",
    "Packing",
    "atomic_write",
    "box_faces",
    "mesh_points",
    "read_contacts",
    "read_packing",
    "read_summary",
    "surface_mesh",
    "write_contacts",
    "write_packing",
    "write_summary",
    "write_vtk_box",
    "write_vtk_particles",
]

PACKING_COLUMNS = ("id", "xp", "xn", "yp", "yn", "zp", "zn", "x", "y", "z", "qw", "qx", "qy", "qz")
VELOCITY_COLUMNS = ("vx", "vy", "vz", "wx", "wy", "wz")
#: contacts.csv: pair (j < 0: wall -1-j), contact point (world, m), unit normal i -> j,
#: overlap depth (m, > 0 overlapping), force on i from j (world, N; zero for MC packings).
CONTACT_COLUMNS = ("i", "j", "px", "py", "pz", "nx", "ny", "nz", "depth", "fx", "fy", "fz")

# A quaternion whose norm is off by more than this is an input error, not rounding.
_QUAT_NORM_TOLERANCE = 1e-4


class Packing:
    """A packing read from or written to packing.csv (arrays, SI units).

    ``ids`` (n,), ``semi_axes`` (n, 6), ``positions`` (n, 3) centroids, ``orientations``
    (n, 4) unit quaternions (w, x, y, z) shape -> world; ``velocities`` and
    ``angular_velocities`` (n, 3) or None.
    """

    def __init__(self, semi_axes, positions, orientations, velocities=None,
                 angular_velocities=None, ids=None):
        self.semi_axes = np.asarray(semi_axes, dtype=float).reshape(-1, 6)
        n = len(self.semi_axes)
        self.positions = np.asarray(positions, dtype=float).reshape(n, 3)
        self.orientations = np.asarray(orientations, dtype=float).reshape(n, 4)
        self.velocities = None if velocities is None else np.asarray(velocities, float).reshape(n, 3)
        self.angular_velocities = (None if angular_velocities is None
                                   else np.asarray(angular_velocities, float).reshape(n, 3))
        if (self.velocities is None) != (self.angular_velocities is None):
            raise ValueError("velocities and angular_velocities must be given together")
        self.ids = np.arange(n, dtype=np.int64) if ids is None else np.asarray(ids, np.int64).reshape(n)

    @property
    def n(self) -> int:
        return len(self.semi_axes)

    def __repr__(self) -> str:
        return f"Packing(n={self.n}, velocities={self.velocities is not None})"


# ----------------------------------------------------------------------------- atomic writes

@contextlib.contextmanager
def atomic_write(path, mode: str = "w", encoding: str | None = "utf-8"):
    """Context manager yielding a file object; on success the file replaces ``path`` atomically.

    On an exception the temporary file is removed and ``path`` is left untouched.
    """
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=folder, prefix="." + os.path.basename(path) + ".", suffix=".tmp")
    try:
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the file usual permissions
        kwargs = {} if "b" in mode else {"encoding": encoding, "newline": ""}
        with os.fdopen(fd, mode, **kwargs) as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    _fsync_folder(folder)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _fsync_folder(folder: str) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def _fmt(v: float) -> str:
    return repr(float(v))  # shortest string that round-trips exactly


# ----------------------------------------------------------------------------- packing.csv

def write_packing(path, semi_axes, positions, orientations, velocities=None,
                  angular_velocities=None, ids=None) -> None:
    """Write packing.csv atomically (see the module docstring for the columns)."""
    p = Packing(semi_axes, positions, orientations, velocities, angular_velocities, ids)
    _check_arrays(p, what="write_packing")
    cols = PACKING_COLUMNS + (VELOCITY_COLUMNS if p.velocities is not None else ())
    buf = _io.StringIO()
    buf.write(",".join(cols) + "\n")
    for k in range(p.n):
        row = [str(int(p.ids[k]))]
        row += [_fmt(v) for v in p.semi_axes[k]]
        row += [_fmt(v) for v in p.positions[k]]
        row += [_fmt(v) for v in p.orientations[k]]
        if p.velocities is not None:
            row += [_fmt(v) for v in p.velocities[k]] + [_fmt(v) for v in p.angular_velocities[k]]
        buf.write(",".join(row) + "\n")
    with atomic_write(path) as f:
        f.write(buf.getvalue())


def _check_arrays(p: Packing, what: str) -> None:
    for name in ("semi_axes", "positions", "orientations", "velocities", "angular_velocities"):
        a = getattr(p, name)
        if a is not None and not np.all(np.isfinite(a)):
            k = int(np.argwhere(~np.isfinite(a))[0][0])
            raise ValueError(f"{what}: {name} of particle {k} is not finite: {a[k].tolist()}")
    bad = np.argwhere(p.semi_axes <= 0)
    if len(bad):
        k, c = bad[0]
        raise ValueError(f"{what}: semi-axis {PACKING_COLUMNS[1 + c]} of particle {k} must be > 0, "
                         f"got {p.semi_axes[k, c]!r}")
    norms = np.linalg.norm(p.orientations, axis=1)
    bad = np.argwhere(np.abs(norms - 1.0) > _QUAT_NORM_TOLERANCE)
    if len(bad):
        k = int(bad[0][0])
        raise ValueError(f"{what}: quaternion of particle {k} must have unit norm, "
                         f"got norm {norms[k]!r}")
    if len(np.unique(p.ids)) != p.n:
        raise ValueError(f"{what}: ids must be unique")


def read_packing(path) -> Packing:
    """Read and validate packing.csv; velocities are read when all six columns are present."""
    path = os.fspath(path)
    rows, header = _read_table(path, PACKING_COLUMNS, optional=VELOCITY_COLUMNS)
    if not rows:
        raise ValueError(f"{path}: no particles (only a header)")
    has_vel = all(c in header for c in VELOCITY_COLUMNS)
    n = len(rows)
    ids = np.empty(n, dtype=np.int64)
    data = {c: np.empty(n) for c in PACKING_COLUMNS[1:] + (VELOCITY_COLUMNS if has_vel else ())}
    seen: dict[int, int] = {}
    for k, (line, rec) in enumerate(rows):
        raw = rec[header["id"]]
        try:
            ids[k] = int(raw)
        except ValueError:
            raise ValueError(f"{path}:{line}: column 'id': {raw!r} is not an integer") from None
        if ids[k] < 0:
            raise ValueError(f"{path}:{line}: column 'id': {raw!r} must be >= 0")
        if ids[k] in seen:
            raise ValueError(f"{path}:{line}: column 'id': {raw!r} repeats the id of line "
                             f"{seen[int(ids[k])]}")
        seen[int(ids[k])] = line
        for c, arr in data.items():
            arr[k] = _number(path, line, c, rec[header[c]])
            if c in PACKING_COLUMNS[1:7] and not arr[k] > 0:
                raise ValueError(f"{path}:{line}: column {c!r}: semi-axis must be > 0, "
                                 f"got {rec[header[c]]!r}")
        q = np.array([data[c][k] for c in ("qw", "qx", "qy", "qz")])
        qn = float(np.linalg.norm(q))
        if abs(qn - 1.0) > _QUAT_NORM_TOLERANCE:
            raise ValueError(f"{path}:{line}: quaternion (qw,qx,qy,qz) = {q.tolist()} must have "
                             f"unit norm, got norm {qn!r}")
    quat = np.column_stack([data[c] for c in ("qw", "qx", "qy", "qz")])
    quat /= np.linalg.norm(quat, axis=1)[:, None]
    return Packing(
        semi_axes=np.column_stack([data[c] for c in PACKING_COLUMNS[1:7]]),
        positions=np.column_stack([data[c] for c in ("x", "y", "z")]),
        orientations=quat,
        velocities=np.column_stack([data[c] for c in VELOCITY_COLUMNS[:3]]) if has_vel else None,
        angular_velocities=(np.column_stack([data[c] for c in VELOCITY_COLUMNS[3:]])
                            if has_vel else None),
        ids=ids,
    )


def _number(path: str, line: int, column: str, raw: str) -> float:
    try:
        v = float(raw)
    except ValueError:
        raise ValueError(f"{path}:{line}: column {column!r}: {raw!r} is not a number") from None
    if not math.isfinite(v):
        raise ValueError(f"{path}:{line}: column {column!r}: {raw!r} is not finite")
    return v


def _read_table(path: str, required, optional=()):
    """(rows, header index) of a CSV file; rows are (line number, fields) with full width."""
    try:
        with open(path, newline="", encoding="utf-8") as f:
            text = f.read()
    except OSError as e:
        raise ValueError(f"{path}: cannot read: {e.strerror}") from None
    except UnicodeDecodeError as e:
        raise ValueError(f"{path}: not a UTF-8 text file ({e.reason} at byte {e.start})") from None
    lines = [(k + 1, ln) for k, ln in enumerate(text.splitlines())
             if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise ValueError(f"{path}: empty file (expected a header line {','.join(required)})")
    head_line, head = lines[0]
    names = [c.strip() for c in next(csv.reader([head]))]
    header = {c: k for k, c in enumerate(names)}
    if len(header) != len(names):
        dup = sorted({c for c in names if names.count(c) > 1})
        raise ValueError(f"{path}:{head_line}: repeated column(s) {dup}")
    missing = [c for c in required if c not in header]
    if missing:
        raise ValueError(f"{path}:{head_line}: missing column(s) {missing}; header is {names}")
    partial = [c for c in optional if c in header]
    if partial and len(partial) != len(optional):
        absent = [c for c in optional if c not in header]
        raise ValueError(f"{path}:{head_line}: optional columns {list(optional)} must be given "
                         f"together; missing {absent}")
    rows = []
    for line, ln in lines[1:]:
        rec = [c.strip() for c in next(csv.reader([ln]))]
        if len(rec) != len(names):
            raise ValueError(f"{path}:{line}: expected {len(names)} fields, got {len(rec)} "
                             f"(truncated or malformed row: {ln[:80]!r})")
        rows.append((line, rec))
    return rows, header


# ----------------------------------------------------------------------------- contacts.csv

def write_contacts(path, contacts: dict) -> None:
    """Write contacts.csv atomically from a dict of arrays i, j, point, normal, depth, force.

    ``force`` (on i from j) may be (k, 3) vectors or (k,) magnitudes of repulsion (written
    as -magnitude x normal, since the normal points from i to j);
    it may be absent (written as 0, e.g. for Monte Carlo packings).
    """
    i = np.asarray(contacts["i"], dtype=np.int64).reshape(-1)
    k = len(i)
    j = np.asarray(contacts["j"], dtype=np.int64).reshape(k)
    point = np.asarray(contacts["point"], dtype=float).reshape(k, 3)
    normal = np.asarray(contacts["normal"], dtype=float).reshape(k, 3)
    depth = np.asarray(contacts["depth"], dtype=float).reshape(k)
    force = contacts.get("force")
    if force is None:
        force = np.zeros((k, 3))
    else:
        force = np.asarray(force, dtype=float)
        force = -force.reshape(k, 1) * normal if force.ndim == 1 else force.reshape(k, 3)
    buf = _io.StringIO()
    buf.write(",".join(CONTACT_COLUMNS) + "\n")
    for e in range(k):
        row = [str(int(i[e])), str(int(j[e]))]
        row += [_fmt(v) for v in point[e]] + [_fmt(v) for v in normal[e]] + [_fmt(depth[e])]
        row += [_fmt(v) for v in force[e]]
        buf.write(",".join(row) + "\n")
    with atomic_write(path) as f:
        f.write(buf.getvalue())


def read_contacts(path) -> dict:
    """Read and validate contacts.csv into a dict of arrays (as write_contacts takes)."""
    path = os.fspath(path)
    rows, header = _read_table(path, CONTACT_COLUMNS)
    k = len(rows)
    out = {"i": np.empty(k, np.int64), "j": np.empty(k, np.int64), "point": np.empty((k, 3)),
           "normal": np.empty((k, 3)), "depth": np.empty(k), "force": np.empty((k, 3))}
    for e, (line, rec) in enumerate(rows):
        for c in ("i", "j"):
            try:
                out[c][e] = int(rec[header[c]])
            except ValueError:
                raise ValueError(f"{path}:{line}: column {c!r}: {rec[header[c]]!r} is not an "
                                 "integer") from None
        for a, cols in (("point", "px py pz"), ("normal", "nx ny nz"), ("force", "fx fy fz")):
            for d, c in enumerate(cols.split()):
                out[a][e, d] = _number(path, line, c, rec[header[c]])
        out["depth"][e] = _number(path, line, "depth", rec[header["depth"]])
    return out


# ----------------------------------------------------------------------------- summary.json

def _json_safe(obj):
    if isinstance(obj, dict):
        return {str(k): _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_json_safe(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _json_safe(obj.tolist())
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None  # strict JSON has no NaN
    return obj


def write_summary(path, summary: dict) -> None:
    """Write summary.json atomically (NaN / inf become null: strict JSON)."""
    text = json.dumps(_json_safe(summary), indent=2, sort_keys=False, allow_nan=False)
    with atomic_write(path) as f:
        f.write(text + "\n")


def read_summary(path, required=()) -> dict:
    """Read summary.json; ValueError names the file and the line of a syntax error or the
    missing key among ``required``."""
    path = os.fspath(path)
    try:
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
    except OSError as e:
        raise ValueError(f"{path}: cannot read: {e.strerror}") from None
    except json.JSONDecodeError as e:
        raise ValueError(f"{path}:{e.lineno}: invalid JSON ({e.msg}, column {e.colno})") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: expected a JSON object, got {type(data).__name__}")
    missing = [k for k in required if k not in data]
    if missing:
        raise ValueError(f"{path}: missing key(s) {missing}")
    return data


# ----------------------------------------------------------------------------- VTK meshes

def surface_mesh(shape, n_lat: int = 8, n_lon: int = 16):
    """Surface triangulation of a convex shape from its support points.

    ``shape`` has ``support(directions (N, 3)) -> (N, 3)`` (e.g. polyell.PolyEllipsoid).
    Directions form a latitude-longitude grid (two poles, n_lat - 1 rings of n_lon points);
    for a smooth strictly convex body the support map is a bijection from directions to the
    surface, so the grid's triangles mesh the surface. Returns (vertices (V, 3) in the shape
    frame, triangles (T, 3) int indices, counter-clockwise seen from outside).
    """
    dirs, tris = _mesh_directions(n_lat, n_lon)
    return np.asarray(shape.support(dirs), dtype=float), tris


def _mesh_directions(n_lat: int, n_lon: int):
    """surface_mesh's directions (V, 3) and triangles (T, 3), the same for every shape."""
    if n_lat < 2 or n_lon < 3:
        raise ValueError(f"n_lat must be >= 2 and n_lon >= 3, got {n_lat}, {n_lon}")
    theta = np.pi * np.arange(1, n_lat) / n_lat
    phi = 2 * np.pi * np.arange(n_lon) / n_lon
    st, ct = np.sin(theta)[:, None], np.cos(theta)[:, None]
    ring = np.stack([st * np.cos(phi)[None], st * np.sin(phi)[None], np.broadcast_to(ct, (n_lat - 1, n_lon))],
                    axis=-1).reshape(-1, 3)
    dirs = np.vstack([[0.0, 0.0, 1.0], ring, [0.0, 0.0, -1.0]])
    top, bottom = 0, len(dirs) - 1
    ring_index = lambda r, c: 1 + r * n_lon + (c % n_lon)  # noqa: E731
    tris = []
    for c in range(n_lon):
        tris.append((top, ring_index(0, c), ring_index(0, c + 1)))
        tris.append((bottom, ring_index(n_lat - 2, c + 1), ring_index(n_lat - 2, c)))
    for r in range(n_lat - 2):
        for c in range(n_lon):
            a, b = ring_index(r, c), ring_index(r, c + 1)
            a2, b2 = ring_index(r + 1, c), ring_index(r + 1, c + 1)
            tris.append((a, a2, b2))
            tris.append((a, b2, b))
    return dirs, np.asarray(tris, dtype=np.int64)


def quat_to_matrix(q) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of unit quaternions (..., 4) (w, x, y, z)."""
    q = np.asarray(q, dtype=float)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def mesh_points(semi_axes, positions, orientations, n_lat: int = 8, n_lon: int = 16):
    """Every particle's surface_mesh vertices placed in the world: (points (n, V, 3), the
    triangles (T, 3) of one particle, the same for all). positions: centroids; orientations:
    shape -> world."""
    from polyell import PolyEllipsoid  # the compiled core; imported late so io loads without it

    semi_axes = np.asarray(semi_axes, float).reshape(-1, 6)
    n = len(semi_axes)
    positions = np.asarray(positions, float).reshape(n, 3)
    rot = quat_to_matrix(np.asarray(orientations, float).reshape(n, 4))
    dirs, tris = _mesh_directions(n_lat, n_lon)
    pts = np.empty((n, len(dirs), 3))
    for k in range(n):  # one support call per particle; the triangles are the same for all
        shape = PolyEllipsoid(semi_axes[k])
        pts[k] = np.asarray(shape.support(dirs), float) - np.asarray(shape.centroid)
    return np.einsum("kij,kvj->kvi", rot, pts) + positions[:, None, :], tris


def box_faces(lo, hi, open_top: bool = True):
    """(corners (8, 3), faces (5 or 6, 4) outward quads) of the box [lo, hi]; the top omitted
    if open."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    corners = np.array([[lo[0] if i & 1 == 0 else hi[0], lo[1] if i & 2 == 0 else hi[1],
                         lo[2] if i & 4 == 0 else hi[2]] for i in range(8)])
    faces = [(0, 2, 3, 1), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    if not open_top:
        faces.append((4, 5, 7, 6))
    return corners, np.asarray(faces)


def write_vtk_particles(path, semi_axes, positions, orientations, cell_data=None,
                        n_lat: int = 8, n_lon: int = 16, binary: bool = True) -> None:
    """Legacy VTK PolyData of every particle's surface mesh (loads in ParaView and VisIt).

    ``positions`` are centroids, ``orientations`` shape -> world. ``cell_data``: name ->
    (n,) or (n, 3) per-particle values, repeated on each of its triangles; "id" is added.
    binary: the legacy format's BINARY encoding (big-endian float64 points and values, int32
    connectivity; about 3x smaller than ASCII and 20x faster to write), else ASCII.
    """
    pts, tris = mesh_points(semi_axes, positions, orientations, n_lat, n_lon)
    n, v = pts.shape[:2]
    polys = (tris[None] + v * np.arange(n)[:, None, None]).reshape(-1, 3)
    owner = np.repeat(np.arange(n), len(tris))
    data = {"id": np.arange(n)}
    data.update(cell_data or {})
    _write_polydata(path, pts.reshape(-1, 3), polys,
                    {name: np.asarray(val)[owner] for name, val in data.items()},
                    title=f"polyell particles n={n}", binary=binary)


def write_vtk_box(path, lo, hi, open_top: bool = True, binary: bool = True) -> None:
    """Legacy VTK PolyData of a box's faces (the container; the top face omitted if open)."""
    corners, faces = box_faces(lo, hi, open_top)
    _write_polydata(path, corners, faces, {}, title="polyell container", binary=binary)


def _write_polydata(path, points, polys, cell_data: dict, title: str, binary: bool) -> None:
    """Legacy VTK 3.0 POLYDATA; binary: big-endian blocks (the legacy format's BINARY)."""
    out = _io.BytesIO()

    def block(values, kind: str, fmt: str) -> None:
        values = np.asarray(values)
        if binary:
            out.write(np.ascontiguousarray(values, dtype=">f8" if kind == "double" else ">i4").tobytes())
            out.write(b"\n")
        else:
            text = _io.StringIO()
            np.savetxt(text, values.reshape(len(values), -1), fmt=fmt)
            out.write(text.getvalue().encode())

    out.write(f"# vtk DataFile Version 3.0\n{title}\n{'BINARY' if binary else 'ASCII'}\n"
              f"DATASET POLYDATA\nPOINTS {len(points)} double\n".encode())
    block(points, "double", "%.17g")
    width = polys.shape[1] if len(polys) else 3
    out.write(f"POLYGONS {len(polys)} {len(polys) * (width + 1)}\n".encode())
    if len(polys):
        block(np.column_stack([np.full(len(polys), width), polys]), "int", "%d")
    if cell_data:
        out.write(f"CELL_DATA {len(polys)}\n".encode())
        for name, v in cell_data.items():
            v = np.asarray(v)
            if v.ndim == 2 and v.shape[1] == 3:
                out.write(f"VECTORS {name} double\n".encode())
                block(v, "double", "%.17g")
            else:
                kind = "int" if np.issubdtype(v.dtype, np.integer) else "double"
                out.write(f"SCALARS {name} {kind} 1\nLOOKUP_TABLE default\n".encode())
                block(v.reshape(-1), kind, "%d" if kind == "int" else "%.17g")
    with atomic_write(path, "wb") as f:
        f.write(out.getvalue())
