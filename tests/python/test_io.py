# SPDX-License-Identifier: MIT
"""polyell.io: exact round trips, atomic writes, and a clear error for each kind of bad file."""
import json
import os

import numpy as np
import pytest

import polyell
from polyell import io


def _packing(n=4, seed=1, velocities=False):
    rng = np.random.default_rng(seed)
    a = rng.uniform(0.2, 2.0, size=(n, 6))
    x = rng.normal(size=(n, 3))
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1)[:, None]
    v = rng.normal(size=(n, 3)) if velocities else None
    w = rng.normal(size=(n, 3)) if velocities else None
    return a, x, q, v, w


@pytest.mark.parametrize("velocities", [False, True])
def test_packing_round_trip_is_exact(tmp_path, velocities):
    a, x, q, v, w = _packing(velocities=velocities)
    path = tmp_path / "packing.csv"
    io.write_packing(path, a, x, q, v, w)
    p = io.read_packing(path)
    assert np.array_equal(p.semi_axes, a) and np.array_equal(p.positions, x)
    assert np.allclose(p.orientations, q, atol=1e-15, rtol=0)
    header = path.read_text().splitlines()[0].split(",")
    assert tuple(header) == io.PACKING_COLUMNS + (io.VELOCITY_COLUMNS if velocities else ())
    if velocities:
        assert np.array_equal(p.velocities, v) and np.array_equal(p.angular_velocities, w)
    else:
        assert p.velocities is None


def test_atomic_write_leaves_old_file_on_error(tmp_path):
    path = tmp_path / "summary.json"
    io.write_summary(path, {"n": 1})
    with pytest.raises(RuntimeError):
        with io.atomic_write(path) as f:
            f.write("half")
            raise RuntimeError("interrupted")
    assert json.loads(path.read_text()) == {"n": 1}
    assert os.listdir(tmp_path) == ["summary.json"]  # no temporary left behind


GOOD = "id,xp,xn,yp,yn,zp,zn,x,y,z,qw,qx,qy,qz\n0,1,1,1,1,1,1,0,0,0,1,0,0,0\n"

BAD_FILES = [
    ("missing column", "id,xp,xn,yp,yn,zp,zn,x,y,qw,qx,qy,qz\n0,1,1,1,1,1,1,0,0,1,0,0,0\n", ":1:", "'z'"),
    ("NaN", GOOD.replace("0,0,0,1", "nan,0,0,1"), ":2:", "'nan'"),
    ("negative semi-axis", GOOD.replace("0,1,1", "0,-1,1", 1), ":2:", "'-1'"),
    ("zero semi-axis", GOOD.replace("0,1,1", "0,0,1", 1), ":2:", "'xp'"),
    ("truncated row", GOOD + "1,1,1,1,1,1,1,3,0", ":3:", "expected 14 fields"),
    ("not a number", GOOD.replace("0,0,0,1", "abc,0,0,1"), ":2:", "'abc'"),
    ("not unit quaternion", GOOD.replace(",1,0,0,0", ",2,0,0,0"), ":2:", "unit norm"),
    ("repeated id", GOOD + "0,1,1,1,1,1,1,3,0,0,1,0,0,0\n", ":3:", "repeats"),
    ("empty", "", "", "empty file"),
    ("header only", GOOD.splitlines()[0] + "\n", "", "no particles"),
    ("half the velocity columns", GOOD.replace("qz\n", "qz,vx\n").replace(",0\n", ",0,0\n"),
     ":1:", "vy"),
]


@pytest.mark.parametrize("name,text,where,what", BAD_FILES, ids=[b[0] for b in BAD_FILES])
def test_bad_packing_file_is_refused_with_file_line_and_value(tmp_path, name, text, what, where):
    path = tmp_path / "packing.csv"
    path.write_text(text)
    with pytest.raises(ValueError) as e:
        io.read_packing(path)
    msg = str(e.value)
    assert str(path) in msg and what in msg and where in msg, msg


def test_missing_file_names_the_file(tmp_path):
    with pytest.raises(ValueError, match="nothere.csv"):
        io.read_packing(tmp_path / "nothere.csv")


def test_writer_refuses_bad_arrays(tmp_path):
    a, x, q, _, _ = _packing()
    a[2, 3] = -0.5
    with pytest.raises(ValueError, match="yn of particle 2"):
        io.write_packing(tmp_path / "p.csv", a, x, q)
    assert not (tmp_path / "p.csv").exists()


def test_contacts_round_trip(tmp_path):
    k = 5
    rng = np.random.default_rng(0)
    c = {"i": np.arange(k), "j": np.array([1, 2, -1, -3, 4]), "point": rng.normal(size=(k, 3)),
         "normal": rng.normal(size=(k, 3)), "depth": rng.random(k), "force": rng.normal(size=(k, 3))}
    io.write_contacts(tmp_path / "contacts.csv", c)
    r = io.read_contacts(tmp_path / "contacts.csv")
    for key in c:
        assert np.array_equal(r[key], c[key]), key


def test_summary_nan_becomes_null_and_bad_json_names_line(tmp_path):
    io.write_summary(tmp_path / "s.json", {"packing_fraction": float("nan"), "n": np.int64(3)})
    assert io.read_summary(tmp_path / "s.json") == {"packing_fraction": None, "n": 3}
    (tmp_path / "bad.json").write_text('{\n "n": 3,\n}\n')
    with pytest.raises(ValueError, match=r"bad.json:3: invalid JSON"):
        io.read_summary(tmp_path / "bad.json")
    with pytest.raises(ValueError, match="missing key"):
        io.read_summary(tmp_path / "s.json", required=["box_size"])


def test_surface_mesh_is_closed_and_outward():
    from polyell import PolyEllipsoid

    shape = PolyEllipsoid([1.0, 0.4, 0.4, 0.4, 0.4, 0.4])
    v, t = io.surface_mesh(shape, 6, 12)
    # Closed: every edge is shared by exactly two triangles, in opposite directions.
    edges = {}
    for tri in t:
        for e in ((tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])):
            edges[e] = edges.get(e, 0) + 1
    assert all((b, a) in edges for (a, b) in edges) and set(edges.values()) == {1}
    # Outward: the signed volume equals the (inscribed) hull volume, close to the true one.
    vol = np.einsum("ij,ij->i", v[t[:, 0]], np.cross(v[t[:, 1]], v[t[:, 2]])).sum() / 6
    assert 0.8 * shape.volume < vol < shape.volume


def _read_legacy_vtk(path):
    """A minimal reader of the legacy POLYDATA files we write (ASCII or BINARY): header
    keywords -> arrays, so the test checks the bytes, not only the header."""
    raw = open(path, "rb").read()
    lines = raw.split(b"\n", 3)
    binary = lines[2].strip() == b"BINARY"
    pos = len(lines[0]) + len(lines[1]) + len(lines[2]) + 3
    out, n_cells = {}, None

    def line():
        nonlocal pos
        end = raw.index(b"\n", pos)
        text = raw[pos:end].decode()
        pos = end + 1
        return text.split()

    def values(count, kind):
        nonlocal pos
        if binary:
            dt = np.dtype(">f8" if kind == "double" else ">i4")
            v = np.frombuffer(raw, dt, count, pos)
            pos += count * dt.itemsize
            assert raw[pos:pos + 1] == b"\n"
            pos += 1
            return v.astype(float if kind == "double" else np.int64)
        got = []
        while len(got) < count:
            got += line()
        return np.array(got, dtype=float if kind == "double" else np.int64)

    while pos < len(raw):
        words = line()
        if not words:
            continue
        key = words[0]
        if key == "DATASET":
            continue
        if key == "POINTS":
            out["POINTS"] = values(3 * int(words[1]), "double").reshape(-1, 3)
        elif key == "POLYGONS":
            n_cells = int(words[1])
            out["POLYGONS"] = values(int(words[2]), "int")
        elif key == "CELL_DATA":
            n_cells = int(words[1])
        elif key == "SCALARS":
            line()  # LOOKUP_TABLE
            out[words[1]] = values(n_cells, words[2])
        elif key == "VECTORS":
            out[words[1]] = values(3 * n_cells, words[2]).reshape(-1, 3)
        else:
            raise AssertionError(f"unexpected line {words}")
    return out


def test_vtk_writer(tmp_path):
    a, x, q, _, _ = _packing(n=3)
    speed = np.array([0.5, 1.5, 2.5])
    for binary in (True, False):
        f = tmp_path / f"p{binary}.vtk"
        io.write_vtk_particles(f, a, x, q, cell_data={"speed": speed}, binary=binary)
        head = f.read_bytes()[:200]
        assert head.startswith(b"# vtk DataFile Version 3.0\n")
        assert (b"\nBINARY\n" in head) == binary
    b, t = _read_legacy_vtk(tmp_path / "pTrue.vtk"), _read_legacy_vtk(tmp_path / "pFalse.vtk")
    assert np.array_equal(b["POLYGONS"], t["POLYGONS"]) and np.array_equal(b["id"], t["id"])
    assert np.array_equal(b["POINTS"], t["POINTS"])  # %.17g round-trips float64
    # Each particle's vertices: its support points, placed at its centroid and orientation.
    rot = io.quat_to_matrix(q)
    v = len(b["POINTS"]) // 3
    for k in range(3):
        shape = polyell.PolyEllipsoid(a[k])
        local, tris = io.surface_mesh(shape)
        expect = (local - np.asarray(shape.centroid)) @ rot[k].T + x[k]
        assert np.allclose(b["POINTS"][k * v:(k + 1) * v], expect, rtol=0, atol=1e-12)
    cells = b["POLYGONS"].reshape(-1, 4)
    assert np.all(cells[:, 0] == 3) and len(cells) == 3 * len(tris)
    assert np.array_equal(b["id"], np.repeat(np.arange(3), len(tris)))
    assert np.array_equal(b["speed"], np.repeat(speed, len(tris)))
    io.write_vtk_box(tmp_path / "box.vtk", [0, 0, 0], [1, 2, 3])
    box = _read_legacy_vtk(tmp_path / "box.vtk")
    assert len(box["POLYGONS"]) == 25 and box["POINTS"].max(axis=0).tolist() == [1, 2, 3]


