#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Bytes per particle and write time of the particles' VTK files (issue 16).

A deposit-sized packing of each shape (polyell.assembly, centroids on a loose grid, random
orientations, speeds and contacts of a settled bed's count) written as the legacy VTK of
polyell.io.write_vtk_particles (BINARY and ASCII) and as polyell.vtkfiles' XML PolyData with
every per-particle field, for each compressor and mesh resolution; each file read back through
VTK (python3-vtk9) when it is installed, and its reading time.

    PYTHONPATH=build/python /usr/bin/python3 bench/bench_vtk.py [--n 2000]
        [--resolutions 4 6 8 12] [--out bench_out/vtk]

Writes OUT/vtk.json and OUT/vtk.md.
"""
from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

import polyell
from polyell import io, vtkfiles
from polyell.io import atomic_write


def packing(shape: str, n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    a = polyell.assembly(shape, n, seed)
    side = int(np.ceil(n ** (1 / 3)))
    g = np.stack(np.meshgrid(*[np.arange(side)] * 3, indexing="ij"), -1).reshape(-1, 3)[:n]
    x = g * 2.2 * a.max() + rng.normal(scale=0.01, size=(n, 3))
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1)[:, None]
    i = rng.integers(0, n, size=3 * n)
    j = (i + rng.integers(1, 40, size=3 * n)) % n
    contacts = {"i": i, "j": j, "force": rng.exponential(size=(3 * n, 3))}
    return a, x, q, rng.normal(size=(n, 3)), contacts


def read_time(path) -> float | None:
    try:
        import vtk  # noqa: PLC0415
    except ImportError:
        return None
    t = time.perf_counter()
    r = vtk.vtkXMLPolyDataReader() if str(path).endswith(".vtp") else vtk.vtkPolyDataReader()
    r.SetFileName(str(path))
    r.Update()
    if r.GetOutput().GetNumberOfPoints() == 0:
        raise RuntimeError(f"VTK read no points from {path}")
    return time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=2000)
    ap.add_argument("--shapes", nargs="+", default=["prolate", "carrot"])
    ap.add_argument("--resolutions", type=int, nargs="+", default=[4, 6, 8, 12])
    ap.add_argument("--out", default="bench_out/vtk")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    rows = []
    for shape in args.shapes:
        a, x, q, v, c = packing(shape, args.n)
        fields = vtkfiles.particle_fields(a, q, v, c)
        for res in args.resolutions:
            n_lat, n_lon = vtkfiles.mesh_resolution(res)
            cases = [("legacy binary", "p.vtk", lambda f: io.write_vtk_particles(
                         f, a, x, q, cell_data={"speed": fields["speed"]}, n_lat=n_lat, n_lon=n_lon)),
                     ("legacy ASCII", "p.vtk", lambda f: io.write_vtk_particles(
                         f, a, x, q, cell_data={"speed": fields["speed"]}, n_lat=n_lat, n_lon=n_lon,
                         binary=False))]
            for comp in ("zlib", "lzma", None):
                cases.append((f"XML {comp or 'raw'}", "p.vtp",
                              lambda f, comp=comp: vtkfiles.write_particles(
                                  f, a, x, q, fields, resolution=res, compressor=comp)))
            for name, file, write in cases:
                path = os.path.join(args.out, file)
                t = time.perf_counter()
                write(path)
                dt = time.perf_counter() - t
                size = os.path.getsize(path)
                rows.append({"shape": shape, "resolution": res, "format": name, "bytes": size,
                             "bytes_per_particle": size / args.n, "write_s": dt,
                             "read_s": read_time(path)})
                print(f"{shape:8s} r={res:2d} {name:14s} {size / args.n:9.0f} B/particle "
                      f"write {dt:6.2f} s", flush=True)
    with atomic_write(os.path.join(args.out, "vtk.json")) as f:
        json.dump({"n": args.n, "rows": rows}, f, indent=1)
    lines = [f"# VTK files, n = {args.n}", "",
             "| shape | resolution (points, triangles / particle) | format | B / particle | "
             "write s | VTK read s |", "|---|---|---|---|---|---|"]
    for r in rows:
        pts, tris = 2 * r["resolution"] ** 2 - 2 * r["resolution"] + 2, 4 * r["resolution"] * (r["resolution"] - 1)
        rd = "-" if r["read_s"] is None else f"{r['read_s']:.3f}"
        lines.append(f"| {r['shape']} | {r['resolution']} ({pts}, {tris}) | {r['format']} | "
                     f"{r['bytes_per_particle']:.0f} | {r['write_s']:.3f} | {rd} |")
    with atomic_write(os.path.join(args.out, "vtk.md")) as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
