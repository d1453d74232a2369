# SPDX-License-Identifier: MIT
"""polyell.vtkfiles: the VTK XML PolyData writer, decoded by our reader and read back through
VTK itself (Debian's python3-vtk9), the per-particle fields, the time-series collection."""
import locale
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import polyell
from polyell import io, vtkfiles


def _packing(n=4, seed=1):
    rng = np.random.default_rng(seed)
    a = rng.uniform(0.2, 2.0, size=(n, 6))
    x = rng.normal(size=(n, 3)) * 5
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1)[:, None]
    return a, x, q


def _expected_points(a, x, q, resolution):
    n_lat, n_lon = vtkfiles.mesh_resolution(resolution)
    rot = io.quat_to_matrix(q)
    out = []
    for k in range(len(a)):
        s = polyell.PolyEllipsoid(a[k])
        local, tris = io.surface_mesh(s, n_lat, n_lon)
        out.append((local - np.asarray(s.centroid)) @ rot[k].T + x[k])
    return np.vstack(out), tris


@pytest.mark.parametrize("compressor", ["zlib", "lzma", None])
@pytest.mark.parametrize("precision", ["float", "double"])
def test_particles_round_trip(tmp_path, compressor, precision):
    a, x, q = _packing()
    speed = np.array([0.5, 1.5, 2.5, 3.5])
    f = tmp_path / "p.vtp"
    size = vtkfiles.write_particles(f, a, x, q, {"speed": speed, "axes": a}, resolution=5,
                                    compressor=compressor, precision=precision)
    assert size == f.stat().st_size
    d = vtkfiles.read_vtp(f)
    assert d["compressor"] == compressor
    expect, tris = _expected_points(a, x, q, 5)
    v = len(expect) // len(a)
    assert d["points"].dtype == (np.float32 if precision == "float" else np.float64)
    tol = 2e-6 * np.abs(expect).max() if precision == "float" else 1e-12
    assert np.allclose(d["points"], expect, rtol=0, atol=tol)
    n_lat, n_lon = vtkfiles.mesh_resolution(5)
    width = 2 * (n_lon + 1)
    assert d["cells"] == "Strips"
    assert np.array_equal(d["offsets"], width * np.arange(1, len(a) * n_lat + 1))
    # Each particle's strips: as many triangles as the mesh's, closing its surface (every edge
    # met once each way), outward (a positive signed volume, the inscribed polyhedron's: under
    # the particle's), on its own points.
    strips = d["connectivity"].reshape(len(a), n_lat, width)
    pts = d["points"].astype(float)
    for k in range(len(a)):
        t = np.array(_triangles(strips[k]))
        assert len(t) == len(tris) and t.min() == k * v and t.max() == (k + 1) * v - 1
        edges = {}
        for tri in t:
            for e in ((tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])):
                edges[e] = edges.get(e, 0) + 1
        assert all((b, c) in edges for (c, b) in edges) and set(edges.values()) == {1}
        p = pts[t] - x[k]
        vol = np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() / 6
        assert 0.6 * polyell.PolyEllipsoid(a[k]).volume < vol < polyell.PolyEllipsoid(a[k]).volume
    cd = d["data"]
    assert np.array_equal(cd["id"], np.repeat(np.arange(len(a)), n_lat))
    assert np.array_equal(cd["speed"], np.repeat(speed, n_lat))  # float64 values stay exact
    assert np.array_equal(cd["axes"], np.repeat(a, n_lat, axis=0))


def _triangles(strips):
    """VTK's decomposition of triangle strips (odd triangles reversed), degenerate ones dropped."""
    out = []
    for s in strips:
        for k in range(len(s) - 2):
            t = (s[k], s[k + 1], s[k + 2]) if k % 2 == 0 else (s[k + 1], s[k], s[k + 2])
            if len(set(t)) == 3:
                out.append(tuple(int(i) for i in t))
    return out


def test_centers(tmp_path):
    a, x, q = _packing(6)
    fields = vtkfiles.particle_fields(a, q)
    vtkfiles.write_centers(tmp_path / "c.vtp", x, q, fields)
    d = vtkfiles.read_vtp(tmp_path / "c.vtp")
    assert d["cells"] == "Verts" and np.array_equal(d["points"], x)
    assert np.array_equal(d["connectivity"], np.arange(6)) and np.array_equal(d["data"]["orientation"], q)
    assert np.array_equal(d["data"]["volume"], fields["volume"])


def test_mesh_resolution_counts():
    for r in (2, 3, 8, 20):
        n_lat, n_lon = vtkfiles.mesh_resolution(r)
        dirs, tris = io._mesh_directions(n_lat, n_lon)
        assert len(dirs) == 2 * r * r - 2 * r + 2 and len(tris) == 4 * r * (r - 1)
    for bad in (1, 0, -3, 2.5):
        with pytest.raises(ValueError, match="resolution"):
            vtkfiles.mesh_resolution(bad)


def test_bad_input(tmp_path):
    a, x, q = _packing(2)
    with pytest.raises(ValueError, match="compressor"):
        vtkfiles.write_particles(tmp_path / "p.vtp", a, x, q, compressor="gzip")
    with pytest.raises(ValueError, match="'speed': 3 values for 2"):
        vtkfiles.write_particles(tmp_path / "p.vtp", a, x, q, {"speed": [1.0, 2.0, 3.0]})
    with pytest.raises(ValueError, match="precision"):
        vtkfiles.write_particles(tmp_path / "p.vtp", a, x, q, precision="half")
    with pytest.raises(ValueError, match="level"):
        vtkfiles.write_particles(tmp_path / "p.vtp", a, x, q, level=12)
    assert not (tmp_path / "p.vtp").exists()  # nothing half-written
    with pytest.raises(ValueError, match="out of range"):
        vtkfiles.particle_fields(a, q, contacts={"i": [0], "j": [5], "force": [[0, 0, 1.0]]})


def test_particle_fields():
    # A prolate along the shape frame's x, turned 90 deg about z: its long axis is world y.
    a = np.array([[2.0, 2.0, 1.0, 1.0, 1.0, 1.0], [1.0, 1.0, 1.0, 1.0, 1.0, 1.0],
                  [1.0, 1.0, 1.0, 1.0, 0.5, 0.5], [2.0, 1.0, 1.0, 1.0, 1.0, 1.0]])
    s = np.sqrt(0.5)
    q = np.array([[s, 0, 0, s], [1, 0, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0]], float)
    v = np.array([[3.0, 4.0, 0.0], [0, 0, 0], [0, 0, 1], [0, 0, 0]])
    contacts = {"i": np.array([0, 0, 1, 2]), "j": np.array([1, 2, -1, -3]),
                "force": np.array([[0, 0, 2.0], [0, 6.0, 0], [4.0, 0, 0], [0, 0, 1.0]])}
    f = vtkfiles.particle_fields(a, q, v, contacts)
    assert f["kind"].tolist() == [1, 0, 1, 2]
    assert np.allclose(f["aspect_ratio"], [2.0, 1.0, 2.0, 1.5])
    assert np.allclose(f["volume"], [polyell.PolyEllipsoid(r).volume for r in a])
    assert np.allclose(np.abs(f["major_axis"][0]), [0, 1, 0], atol=1e-12)
    assert np.allclose(np.abs(f["minor_axis"][2]), [0, 0, 1], atol=1e-12)  # the oblate's normal
    assert np.allclose(np.linalg.norm(f["major_axis"], axis=1), 1.0)
    assert f["coordination"].tolist() == [2, 1, 1, 0]
    assert f["wall_contacts"].tolist() == [0, 1, 1, 0]
    assert np.allclose(f["mean_contact_force"], [4.0, 3.0, 3.5, 0.0])
    assert np.allclose(f["speed"], [5.0, 0.0, 1.0, 0.0])
    bare = vtkfiles.particle_fields(a, q)
    assert "speed" not in bare and "coordination" not in bare
    geometric = vtkfiles.particle_fields(a, q, contacts={"i": contacts["i"], "j": contacts["j"]})
    assert geometric["coordination"].tolist() == [2, 1, 1, 0] and "mean_contact_force" not in geometric
    assert set(f) == set(vtkfiles.PARTICLE_FIELDS)


def test_compression_shrinks_the_file(tmp_path):
    a = polyell.assembly("carrot", 60, seed=2)
    rng = np.random.default_rng(0)
    x = rng.uniform(0, 10, size=(60, 3))
    q = rng.normal(size=(60, 4))
    q /= np.linalg.norm(q, axis=1)[:, None]
    fields = vtkfiles.particle_fields(a, q, rng.normal(size=(60, 3)))
    sizes = {c: vtkfiles.write_particles(tmp_path / f"{c}.vtp", a, x, q, fields, compressor=c)
             for c in ("zlib", "lzma", None)}
    # The per-particle values repeat on each point: compressed they cost little.
    assert sizes["zlib"] < 0.5 * sizes[None] and sizes["lzma"] < sizes["zlib"]


def test_box_and_collection(tmp_path):
    vtkfiles.write_box(tmp_path / "box.vtp", [0, 0, 0], [1, 2, 3])
    d = vtkfiles.read_vtp(tmp_path / "box.vtp")
    assert d["cells"] == "Polys" and len(d["offsets"]) == 5 and d["points"].max(axis=0).tolist() == [1, 2, 3]
    vtkfiles.write_collection(tmp_path / "s.pvd", [(10, "a_10.vtp"), (20, 'b"&.vtp')])
    rows = ET.parse(tmp_path / "s.pvd").getroot().findall("./Collection/DataSet")
    assert [(r.get("timestep"), r.get("file")) for r in rows] == [("10", "a_10.vtp"), ("20", 'b"&.vtp')]


# ----------------------------------------------------------------------------- through VTK itself

@pytest.fixture
def vtk():
    """Debian's python3-vtk9. Its readers set the C library's locale to "C" (seen: the later
    tests' subprocess output then decodes as ASCII): put it back afterwards."""
    module = pytest.importorskip("vtk", reason="python3-vtk9 (Debian) reads the files back")
    saved = locale.setlocale(locale.LC_ALL)
    yield module
    locale.setlocale(locale.LC_ALL, saved)


@pytest.mark.parametrize("compressor", ["zlib", "lzma", None])
def test_vtk_reads_particles(tmp_path, compressor, vtk):
    from vtk.util.numpy_support import vtk_to_numpy

    a, x, q = _packing(5, seed=3)
    fields = vtkfiles.particle_fields(a, q, np.ones((5, 3)))
    f = tmp_path / "p.vtp"
    vtkfiles.write_particles(f, a, x, q, fields, resolution=6, compressor=compressor)
    r = vtk.vtkXMLPolyDataReader()
    r.SetFileName(str(f))
    r.Update()
    assert r.GetErrorCode() == 0
    poly = r.GetOutput()
    expect, tris = _expected_points(a, x, q, 6)
    assert poly.GetNumberOfPoints() == len(expect)
    assert np.allclose(vtk_to_numpy(poly.GetPoints().GetData()), expect, atol=1e-5)
    assert poly.GetNumberOfStrips() == 5 * 6 and poly.GetNumberOfPolys() == 0
    cd = poly.GetCellData()
    for name, val in fields.items():
        got = vtk_to_numpy(cd.GetArray(name))
        assert np.array_equal(got, np.repeat(val, 6, axis=0)), name
    # The strips close each particle's surface: VTK's own volume of its triangles (degenerate
    # ones dropped), near the particles' (inscribed mesh: a little less).
    tri = vtk.vtkTriangleFilter()
    tri.SetInputData(poly)
    tri.Update()
    n_lon = vtkfiles.mesh_resolution(6)[1]
    assert tri.GetOutput().GetNumberOfPolys() == 5 * (len(tris) + 2 * n_lon)  # + the caps' degenerate
    mass = vtk.vtkMassProperties()
    mass.SetInputConnection(tri.GetOutputPort())
    mass.Update()
    assert 0.85 * sum(polyell.PolyEllipsoid(r).volume for r in a) < mass.GetVolume() \
        < sum(polyell.PolyEllipsoid(r).volume for r in a)


def test_vtk_reads_legacy_and_box(tmp_path, vtk):
    a, x, q = _packing(3)
    io.write_vtk_particles(tmp_path / "p.vtk", a, x, q)
    r = vtk.vtkPolyDataReader()
    r.SetFileName(str(tmp_path / "p.vtk"))
    r.Update()
    assert r.GetOutput().GetNumberOfPoints() == 3 * 114
    vtkfiles.write_box(tmp_path / "box.vtp", [0, 0, 0], [1, 2, 3], compressor=None)
    rb = vtk.vtkXMLPolyDataReader()
    rb.SetFileName(str(tmp_path / "box.vtp"))
    rb.Update()
    assert rb.GetOutput().GetNumberOfPolys() == 5 and rb.GetOutput().GetBounds() == (0, 1, 0, 2, 0, 3)
    a, x, q = _packing(4)
    vtkfiles.write_centers(tmp_path / "c.vtp", x, q, vtkfiles.particle_fields(a, q))
    rc = vtk.vtkXMLPolyDataReader()
    rc.SetFileName(str(tmp_path / "c.vtp"))
    rc.Update()
    c = rc.GetOutput()
    assert c.GetNumberOfVerts() == 4 and c.GetPointData().GetArray("orientation").GetNumberOfComponents() == 4
