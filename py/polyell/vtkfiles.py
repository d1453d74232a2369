# SPDX-License-Identifier: MIT
"""ParaView files: VTK XML PolyData (.vtp), binary and compressed, and time-series collections
(.pvd).

The particles' file holds every particle's surface mesh (the support points of a latitude-
longitude grid of directions: polyell.io.surface_mesh) as triangle strips, one a latitude band,
each carrying its particle's values as cell data (PARTICLE_FIELDS: colour by them, or Threshold
on them, in ParaView); the centres' file one vertex a particle with the same values and its
orientation (to glyph, or when the meshes are too many).
Format (VTK's "XML file formats"): <VTKFile type="PolyData" version="1.0" byte_order=
"LittleEndian" header_type="UInt64" compressor=...>, every array in the appended section, raw
(not base64), split in blocks of BLOCK_SIZE bytes compressed one by one, each array preceded by
the header [number of blocks, block size, size of the last partial block (0: none), compressed
size of each block] in UInt64. Compressors: "zlib" (vtkZLibDataCompressor, every VTK and
ParaView), "lzma" (vtkLZMADataCompressor, VTK >= 8.2 / ParaView >= 5.6: ~30 % smaller, ~5x
slower to write) or None. Point coordinates in Float32 by default (7 digits: 0.1 mm on a 1 km
domain, for display); precision="double" keeps Float64.

Every file is written atomically (polyell.io.atomic_write).
"""
from __future__ import annotations

import lzma
import os
import zlib
from xml.sax.saxutils import quoteattr

import numpy as np

from polyell import io

__all__ = ["BLOCK_SIZE", "COMPRESSORS", "PARTICLE_FIELDS", "RANK_FIELD", "mesh_resolution", "particle_fields",
           "read_vtp", "strips", "write_box", "write_centers", "write_collection",
           "write_particles"]

#: Uncompressed bytes per compressed block (VTK's own writers use 32 KiB).
BLOCK_SIZE = 1 << 15

#: compressor name -> (VTK class name, compress(bytes) -> bytes, decompress).
COMPRESSORS = {
    "zlib": ("vtkZLibDataCompressor", lambda b, level: zlib.compress(b, level), zlib.decompress),
    "lzma": ("vtkLZMADataCompressor",
             lambda b, level: lzma.compress(b, format=lzma.FORMAT_XZ, check=lzma.CHECK_CRC64,
                                          preset=level),
             lambda b: lzma.decompress(b, format=lzma.FORMAT_XZ)),
}

#: The per-particle fields of particle_fields() (name: meaning, SI units): cell data on each
#: particle's strips in particles.vtp, point data in centers.vtp.
PARTICLE_FIELDS = {
    "id": "particle index (row of packing.csv)",
    "kind": "shape class: 0 sphere, 1 ellipsoid, 2 poly-ellipsoid (polyell.ShapeKind)",
    "semi_axes": "semi-axes x+, x-, y+, y-, z+, z- (m; 6 components)",
    "aspect_ratio": "longest over shortest extent of the shape frame's axes, S_max / S_min (-)",
    "volume": "volume (m^3)",
    "coordination": "contacts with other particles (contacts.csv pairs with j >= 0)",
    "wall_contacts": "contacts with walls",
    "mean_contact_force": "mean |F| over the particle's contacts, walls included (N; 0 without)",
    "speed": "|v| of the centroid (m/s)",
    "major_axis": "world direction of the principal axis of least inertia (the long axis; unit)",
    "minor_axis": "world direction of the principal axis of most inertia (the short axis: an "
                  "oblate's normal; unit)",
}
#: Written by a distributed deposition too (not by particle_fields): the MPI rank that
#: integrated each particle (scripts/deposit.py under mpiexec).
RANK_FIELD = "rank"

_TYPES = {np.dtype(np.float32): "Float32", np.dtype(np.float64): "Float64",
          np.dtype(np.int32): "Int32", np.dtype(np.int64): "Int64", np.dtype(np.uint8): "UInt8"}


def mesh_resolution(resolution: int) -> tuple[int, int]:
    """(n_lat, n_lon) of a mesh resolution: resolution latitude bands, twice as many
    longitudes; 2 + (resolution - 1) * 2 resolution points and 4 resolution (resolution - 1)
    triangles a particle. ValueError below 2."""
    r = int(resolution)
    if r != resolution or r < 2:
        raise ValueError(f"mesh resolution must be an integer >= 2, got {resolution!r}")
    return r, 2 * r


def particle_fields(semi_axes, orientations, velocities=None, contacts=None) -> dict:
    """PARTICLE_FIELDS of the particles: name -> (n,) or (n, k) array. contacts: a
    contacts.csv dict (i, j and, optionally, force; polyell.io.read_contacts / an engine's
    contacts()), or None (coordination, wall_contacts and mean_contact_force are then left
    out; mean_contact_force too without forces); velocities (n, 3) or None (speed left out)."""
    from polyell import PolyEllipsoid, ShapeKind  # the compiled core; late so io loads without it

    a = np.asarray(semi_axes, float).reshape(-1, 6)
    n = len(a)
    rot = io.quat_to_matrix(np.asarray(orientations, float).reshape(n, 4))
    kinds = {ShapeKind.Sphere: 0, ShapeKind.Ellipsoid: 1, ShapeKind.PolyEllipsoid: 2}
    kind = np.empty(n, np.int32)
    volume = np.empty(n)
    axes = np.empty((n, 3, 3))
    for k in range(n):
        s = PolyEllipsoid(a[k])
        kind[k] = kinds[s.kind]
        volume[k] = s.volume
        axes[k] = s.principal_axes
    extent = a[:, 0::2] + a[:, 1::2]
    world = np.einsum("kij,kjl->kil", rot, axes)  # columns: principal axes, world
    out = {"id": np.arange(n, dtype=np.int32), "kind": kind, "semi_axes": a,
           "aspect_ratio": extent.max(axis=1) / extent.min(axis=1), "volume": volume}
    if contacts is not None:
        i = np.asarray(contacts["i"], np.int64)
        j = np.asarray(contacts["j"], np.int64)
        forces = contacts.get("force")
        f = (np.linalg.norm(np.asarray(forces, float).reshape(-1, 3), axis=1)
             if forces is not None else None)
        pair = j >= 0
        if len(i) and (i.min() < 0 or i.max() >= n or j.max(initial=-1) >= n):
            raise ValueError(f"contacts: particle index out of range [0, {n})")
        z = np.bincount(i[pair], minlength=n) + np.bincount(j[pair], minlength=n)
        walls = np.bincount(i[~pair], minlength=n)
        out["coordination"] = z.astype(np.int32)
        out["wall_contacts"] = walls.astype(np.int32)
        if f is not None:
            total = (np.bincount(i, weights=f, minlength=n)
                     + np.bincount(j[pair], weights=f[pair], minlength=n))
            count = z + walls
            out["mean_contact_force"] = np.divide(total, count, out=np.zeros(n), where=count > 0)
    if velocities is not None:
        out["speed"] = np.linalg.norm(np.asarray(velocities, float).reshape(n, 3), axis=1)
    out["major_axis"] = world[:, :, 0]
    out["minor_axis"] = world[:, :, 2]
    return out


def strips(n_lat: int, n_lon: int) -> np.ndarray:
    """The mesh of polyell.io.surface_mesh(n_lat, n_lon) as n_lat triangle strips (n_lat,
    2 (n_lon + 1)) of vertex indices: each band between two rings, the polar caps as strips
    through their pole (every other triangle there degenerate: VTK keeps them, of zero area).
    The same vertices and quads as surface_mesh's, each quad split along its other diagonal,
    outward (VTK's strip rule: triangle k is (v_k, v_k+1, v_k+2), odd k reversed)."""
    ring = lambda r, c: 1 + r * n_lon + (np.asarray(c) % n_lon)  # noqa: E731
    c = np.arange(n_lon + 1)
    top, bottom = 0, 1 + (n_lat - 1) * n_lon
    rows = [np.stack([np.full(n_lon + 1, top), ring(0, c)], 1).reshape(-1)]
    rows += [np.stack([ring(r, c), ring(r + 1, c)], 1).reshape(-1) for r in range(n_lat - 2)]
    rows.append(np.stack([ring(n_lat - 2, c), np.full(n_lon + 1, bottom)], 1).reshape(-1))
    return np.asarray(rows, np.int64)


def write_particles(path, semi_axes, positions, orientations, fields=None, *, resolution: int = 8,
                    compressor: str | None = "zlib", level: int = 6,
                    precision: str = "float") -> int:
    """The particles' surface meshes as VTK XML PolyData (module docstring); returns the bytes
    written. Each particle is `resolution` triangle strips (strips()) carrying its fields as
    cell data. positions: centroids; orientations: shape -> world. fields: name -> (n,) or
    (n, k) per-particle values (e.g. particle_fields()); "id" is added if absent.
    resolution: mesh_resolution(). precision: "float" (Float32 points) or "double". Values keep
    their dtype (float64 stays Float64: the fields are exact)."""
    if precision not in ("float", "double"):
        raise ValueError(f"precision must be 'float' or 'double', got {precision!r}")
    n_lat, n_lon = mesh_resolution(resolution)
    pts, _ = io.mesh_points(semi_axes, positions, orientations, n_lat, n_lon)
    n, v = pts.shape[:2]
    cells = _cell_data(fields, n, n_lat)
    template = strips(n_lat, n_lon)
    conn = (template[None] + v * np.arange(n)[:, None, None]).reshape(-1)
    return _write_polydata(path, pts.reshape(-1, 3), "Strips", conn, template.shape[1], cells,
                           compressor, level, np.float32 if precision == "float" else np.float64)


def write_centers(path, positions, orientations, fields=None, *, compressor: str | None = "zlib",
                  level: int = 6) -> int:
    """One vertex per particle at its centroid (Float64), with its fields and "orientation"
    (the quaternion w, x, y, z shape -> world) as point data: the file to glyph, threshold or
    plot over in ParaView when the meshes are too many. Returns the bytes written."""
    x = np.asarray(positions, float).reshape(-1, 3)
    n = len(x)
    data = _cell_data(fields, n, 1)
    data["orientation"] = np.asarray(orientations, float).reshape(n, 4)
    return _write_polydata(path, x, "Verts", np.arange(n), 1, data, compressor, level, np.float64)


def write_box(path, lo, hi, open_top: bool = True, compressor: str | None = "zlib") -> int:
    """The container's faces (quads; the top omitted if open) as VTK XML PolyData."""
    corners, faces = io.box_faces(lo, hi, open_top)
    return _write_polydata(path, corners, "Polys", faces.reshape(-1), 4, {}, compressor, 6,
                           np.float64)


def _cell_data(fields, n: int, repeat: int) -> dict:
    """Per-particle fields (+ "id") repeated on each of a particle's `repeat` cells."""
    fields = dict(fields or {})
    fields.setdefault("id", np.arange(n, dtype=np.int32))
    out = {}
    for name, val in fields.items():
        val = np.asarray(val)
        if len(val) != n:
            raise ValueError(f"field {name!r}: {len(val)} values for {n} particles")
        out[name] = np.repeat(val, repeat, axis=0) if repeat > 1 else val
    return out


def _index_type(count: int):
    return np.int32 if count < 2**31 else np.int64


_SECTIONS = ("Verts", "Lines", "Strips", "Polys")


def _write_polydata(path, points, kind: str, connectivity, width: int, cell_data: dict,
                    compressor: str | None, level: int, point_type) -> int:
    """One piece of `kind` cells (_SECTIONS), each `width` point indices, data on the cells."""
    if compressor is not None and compressor not in COMPRESSORS:
        raise ValueError(f"compressor must be one of {sorted(COMPRESSORS)} or None, got {compressor!r}")
    if not 0 <= int(level) <= 9:
        raise ValueError(f"compression level must be in [0, 9], got {level!r}")
    if not np.little_endian:
        raise RuntimeError("the VTK writer assumes a little-endian machine")
    n_points, n_cells = len(points), len(connectivity) // width
    itype = _index_type(max(len(connectivity), n_points))
    blocks, arrays = [], []
    offset = 0

    def add(name, values) -> str:
        nonlocal offset
        values = np.ascontiguousarray(values)
        if values.dtype.byteorder == ">" or values.dtype not in _TYPES:
            raise ValueError(f"array {name!r}: dtype {values.dtype} not writable")
        data = _encode(values.tobytes(), compressor, level)
        blocks.append(data)
        comps = 1 if values.ndim == 1 else values.shape[1]
        tag = (f'<DataArray type="{_TYPES[values.dtype]}" Name={quoteattr(name)} '
               f'NumberOfComponents="{comps}" format="appended" offset="{offset}"/>')
        offset += len(data)
        return tag

    for name, val in cell_data.items():
        val = np.asarray(val)
        if val.dtype == np.bool_:
            val = val.astype(np.uint8)
        elif np.issubdtype(val.dtype, np.integer):
            val = val.astype(np.int32 if np.abs(val).max(initial=0) < 2**31 else np.int64)
        elif val.dtype not in _TYPES:
            val = val.astype(np.float64)
        arrays.append(add(name, val.reshape(n_cells, -1) if val.ndim > 1 else val))
    data_tags = "".join(arrays)
    pts_tag = add("Points", np.asarray(points, point_type).reshape(-1, 3))
    conn_tag = add("connectivity", np.asarray(connectivity, itype))
    off_tag = add("offsets", np.arange(1, n_cells + 1, dtype=itype) * width)
    counts = " ".join(f'NumberOf{s}="{n_cells if s == kind else 0}"' for s in _SECTIONS)
    comp = (f' compressor="{COMPRESSORS[compressor][0]}"' if compressor else "")
    # Verts: the data is the points' too (one vertex each), so ParaView's point filters see it.
    where = "PointData" if kind == "Verts" else "CellData"
    head = (f'<?xml version="1.0"?>\n<VTKFile type="PolyData" version="1.0" '
            f'byte_order="LittleEndian" header_type="UInt64"{comp}>\n<PolyData>\n'
            f'<Piece NumberOfPoints="{n_points}" {counts}>\n'
            f'<{where}>{data_tags}</{where}>\n<Points>{pts_tag}</Points>\n'
            f'<{kind}>{conn_tag}{off_tag}</{kind}>\n</Piece>\n</PolyData>\n'
            f'<AppendedData encoding="raw">\n_').encode()
    tail = b"\n</AppendedData>\n</VTKFile>\n"
    with io.atomic_write(path, "wb") as f:
        f.write(head)
        for b in blocks:
            f.write(b)
        f.write(tail)
    return len(head) + sum(len(b) for b in blocks) + len(tail)


def _encode(raw: bytes, compressor: str | None, level: int) -> bytes:
    """One appended array: UInt64 header and data (compressed in BLOCK_SIZE blocks)."""
    if compressor is None:
        return np.uint64(len(raw)).tobytes() + raw
    compress = COMPRESSORS[compressor][1]
    chunks = [compress(raw[k:k + BLOCK_SIZE], level) for k in range(0, len(raw), BLOCK_SIZE)]
    last = len(raw) % BLOCK_SIZE
    header = np.array([len(chunks), BLOCK_SIZE, last] + [len(c) for c in chunks], "<u8")
    return header.tobytes() + b"".join(chunks)


def read_vtp(path) -> dict:
    """What write_particles/write_centers/write_box wrote, decoded without VTK (tests, scripts):
    {"points": (P, 3), "cells": "Strips" | "Verts" | "Polys", "connectivity", "offsets",
    "data": name -> array (on the cells; on the points for Verts), "compressor"}. ValueError
    naming the file for anything else (this reads our files, not every .vtp)."""
    import re  # noqa: PLC0415

    path = os.fspath(path)
    with open(path, "rb") as f:
        blob = f.read()
    mark = blob.find(b'<AppendedData encoding="raw">\n_')
    if not blob.startswith(b'<?xml') or mark < 0:
        raise ValueError(f"{path}: not a polyell VTK XML PolyData file")
    head = blob[:mark].decode()
    data = memoryview(blob)[mark + len(b'<AppendedData encoding="raw">\n_'):]
    m = re.search(r'compressor="(\w+)"', head)
    names = {v[0]: k for k, v in COMPRESSORS.items()}
    compressor = names.get(m.group(1)) if m else None
    if m and compressor is None:
        raise ValueError(f"{path}: unknown compressor {m.group(1)}")
    types = {v: k for k, v in _TYPES.items()}
    out = {"data": {}, "compressor": compressor}
    section = None
    for tag in re.finditer(r"<(/?)(PointData|CellData|Points|Verts|Strips|Polys)>|"
                           r"<DataArray ([^>]*)/>", head):
        if tag.group(2):
            section = None if tag.group(1) else tag.group(2)
            continue
        attrs = dict(re.findall(r'(\w+)="([^"]*)"', tag.group(3)))
        values = np.frombuffer(_decode(data, int(attrs["offset"]), compressor),
                               types[attrs["type"]].newbyteorder("<"))
        comps = int(attrs.get("NumberOfComponents", 1))
        if comps > 1:
            values = values.reshape(-1, comps)
        name = attrs["Name"]
        if section in ("PointData", "CellData"):
            out["data"][name] = values
        elif section == "Points":
            out["points"] = values
        else:
            out["cells"] = section
            out[name] = values
    return out


def _decode(data: memoryview, offset: int, compressor: str | None) -> bytes:
    if compressor is None:
        size = int(np.frombuffer(data[offset:offset + 8], "<u8")[0])
        return bytes(data[offset + 8:offset + 8 + size])
    count = int(np.frombuffer(data[offset:offset + 8], "<u8")[0])
    header = np.frombuffer(data[offset:offset + 8 * (3 + count)], "<u8")
    sizes = header[3:]
    pos = offset + 8 * (3 + count)
    decompress = COMPRESSORS[compressor][2]
    parts = []
    for s in sizes:
        parts.append(decompress(bytes(data[pos:pos + int(s)])))
        pos += int(s)
    return b"".join(parts)


def write_collection(path, entries) -> None:
    """A ParaView time series (.pvd): entries = [(time or step, file name relative to the .pvd's
    folder), ...]; ParaView opens the .pvd and steps through the files."""
    rows = "".join(f'<DataSet timestep="{t}" part="0" file={quoteattr(str(f))}/>\n'
                   for t, f in entries)
    with io.atomic_write(path, "w") as f:
        f.write('<?xml version="1.0"?>\n<VTKFile type="Collection" version="1.0" '
                f'byte_order="LittleEndian">\n<Collection>\n{rows}</Collection>\n</VTKFile>\n')
