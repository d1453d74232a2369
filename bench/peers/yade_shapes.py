# SPDX-License-Identifier: MIT
"""YADE's non-spherical peers against polyell (issue 7), run as

    yade -n -x bench/peers/yade_shapes.py OUT.json [--quick] [--config '{"pairs": 3, ...}']

Part A, contact accuracy. Seeded pairs of each non-spherical shape of polyell.SHAPES (A with
r = 1, B with r = 0.8, random orientations and approach direction, overlapping by 1-5 % of R,
R = the smaller equivalent radius). The exact answer is polyell.contact_query. The same pair is
built in YADE as
  * Polyhedra: the convex hull of the support points of the shape on N Fibonacci directions
    (world vertices, so YADE's re-centring on the hull centroid is handled by utils.polyhedron),
    Ig2_Polyhedra_Polyhedra_PolyhedraGeom;
  * Polyhedra (volume-matched): the same hull scaled about its centroid to the exact volume;
  * LevelSet: polyell's exact signed distance sampled on a grid of spacing h = a_min / cells in
    the principal frame (the bridge's native._level_set_body), nSurfNodes ~ 4 pi R_eq^2 / h^2,
    Ig2_LevelSet_LevelSet_ScGeom.
All pairs of one (method, resolution) sit far apart in one scene; one O.step() with
non-dynamic bodies computes every contact geometry. Read back: LevelSet ScGeom.penetrationDepth
and normal; Polyhedra penetrationVolume and normal. PolyhedraGeom's equivalentPenetrationDepth
is documented by YADE as "not used" (its volumetric law acts on the volume), so the Polyhedra
depth reported is the volume-equivalent depth delta * sqrt(V_yade / V_exact), V_exact the exact
lens volume of our shapes (grid quadrature in the slab between the two tangent planes); the
raw equivalentPenetrationDepth error and the volume error are reported as well. Normals are
compared as given (YADE and polyell both point from body 1 = A to body 2 = B).

Part B, cost. n prolates are poured by polyell to rest (the dense start, particles in
contact); then a fixed number of steps from that state, timed: polyell (DemScene), YADE
LevelSet per h (native.deposition), YADE Polyhedra per N (volume-matched hulls,
Law2_PolyhedraGeom_PolyhedraPhys_Volumetric, PolyhedraMat, Wall bodies), and YADE spheres
(Hertz-Mindlin, native.deposition) on n spheres poured the same way, the reference unit.
A run stops early at its wall budget; cost = wall / (steps * n).

OUT.json (written atomically): {"config", "accuracy": [...], "cost": [...], "notes", "seconds"}.
"""
import json
import math
import sys
import time

import numpy as np

SHAPE_NAMES = ("prolate", "oblate", "carrot", "half-dome")
CONFIGS = {
    # Polyhedra above N ~ 150 is out of reach here: one Ig2 evaluation of a pair of N = 200
    # hulls took ~0.4 s and of N = 600 hulls 10-40 s (YADE 2023.02a, this machine).
    "default": dict(pairs=16, poly_n=[20, 60, 150], ls_cells=[2, 4, 8], cost_poly_n=[20, 60, 150],
                    cost_n=50, cost_steps=200, cost_budget_s=10.0, settle_steps=100000, seed=7,
                    cost=True),
    "quick": dict(pairs=3, poly_n=[20, 60], ls_cells=[2, 4], cost_poly_n=[20], cost_n=20,
                  cost_steps=40, cost_budget_s=2.0, settle_steps=40000, seed=7, cost=True),
}


# ----------------------------------------------------------------------------- geometry
def fibonacci_directions(n):
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    r = np.sqrt(np.maximum(0.0, 1.0 - z * z))
    t = math.pi * (1.0 + 5.0 ** 0.5) * i
    return np.stack([r * np.cos(t), r * np.sin(t), z], axis=1)


def random_quat(rng):
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


def quat_matrix(q):
    from polyell.io import quat_to_matrix

    return np.asarray(quat_to_matrix(np.asarray(q, float)), float).reshape(3, 3)


def make_pairs(k, seed):
    """k pairs per shape: dicts with the shapes, shape-frame origins, quaternions and the exact
    contact (polyell.contact_query)."""
    import polyell

    rng = np.random.default_rng(seed)
    pairs = []
    for shape in SHAPE_NAMES:
        ratios = np.asarray(polyell.SHAPES[shape], float)
        a, b = polyell.PolyEllipsoid(1.0 * ratios), polyell.PolyEllipsoid(0.8 * ratios)
        radius = min(a.equivalent_radius, b.equivalent_radius)
        made = 0
        while made < k:
            qa, qb = random_quat(rng), random_quat(rng)
            u = rng.normal(size=3)
            u /= np.linalg.norm(u)
            target = rng.uniform(0.01, 0.05) * radius
            pb = 4.0 * u
            c = polyell.contact_query(a, [0, 0, 0], qa, b, pb, qb)
            pb = pb - np.asarray(c.normal) * (-c.depth + target)
            c = polyell.contact_query(a, [0, 0, 0], qa, b, pb, qb)
            if not (c.depth > 0) or str(c.status).endswith("NotConverged"):
                continue
            tight = polyell.contact_query(a, [0, 0, 0], qa, b, pb, qb, tolerance=1e-14, max_iterations=200)
            pairs.append(dict(shape=shape, a=a, b=b, pa=np.zeros(3), qa=qa, pb=np.asarray(pb, float), qb=qb,
                              depth=float(c.depth), normal=np.asarray(c.normal, float),
                              point_a=np.asarray(c.point_a, float), point_b=np.asarray(c.point_b, float),
                              radius=float(radius), status=str(c.status),
                              self_error=abs(float(c.depth) - float(tight.depth))))
            made += 1
    return pairs


def world_points(shape, pos, q, local):
    return np.asarray(pos, float) + np.asarray(local, float) @ quat_matrix(q).T


def lens_volume(p, m=32, lat=128):
    """Exact volume of A n B: midpoint quadrature on a grid in the slab between the tangent
    planes at point_a and point_b (A n B lies inside it), laterally grown until the rim is empty."""
    n = p["normal"]
    t1 = np.cross(n, [1.0, 0, 0] if abs(n[0]) < 0.9 else [0, 1.0, 0])
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(n, t1)
    lo_n = float(np.dot(p["point_b"], n))
    hi_n = float(np.dot(p["point_a"], n))
    mid = 0.5 * (p["point_a"] + p["point_b"])
    ra, rb = quat_matrix(p["qa"]), quat_matrix(p["qb"])
    big = max(max(p["a"].semi_axes), max(p["b"].semi_axes))
    w = 3.0 * math.sqrt(2.0 * big * max(hi_n - lo_n, 1e-12)) + 1e-9
    for _ in range(6):
        s = (np.arange(m) + 0.5) / m * (hi_n - lo_n) + lo_n - float(np.dot(mid, n))
        y = (np.arange(lat) + 0.5) / lat * 2 * w - w
        S, Y, Z = np.meshgrid(s, y, y, indexing="ij")
        pts = mid + S.reshape(-1, 1) * n + Y.reshape(-1, 1) * t1 + Z.reshape(-1, 1) * t2
        ina = np.asarray(p["a"].contains((pts - p["pa"]) @ ra), bool)
        inb = np.asarray(p["b"].contains((pts - p["pb"]) @ rb), bool)
        both = (ina & inb).reshape(m, lat, lat)
        rim = both[:, [0, -1], :].any() or both[:, :, [0, -1]].any()
        if not rim:
            return float(both.sum()) * (hi_n - lo_n) / m * (2 * w / lat) ** 2
        w *= 1.8
    return float("nan")


# ----------------------------------------------------------------------------- YADE scenes
def _reset():
    from yade import wrapper

    O = wrapper.Omega()
    O.reset()
    return O


def _v3(v):
    from yade.minieigenHP import Vector3

    return Vector3(float(v[0]), float(v[1]), float(v[2]))


def hull_vertices(shape, n_dirs):
    return np.asarray(shape.support(fibonacci_directions(n_dirs)), float)


def volume_matched(world, exact_volume):
    from scipy.spatial import ConvexHull

    h = ConvexHull(world)
    c = world[h.vertices].mean(axis=0)
    # centroid of the hull solid (tetra fan from the vertex mean)
    tri = world[h.simplices]
    vol6 = np.abs(np.einsum("ij,ij->i", tri[:, 0] - c, np.cross(tri[:, 1] - c, tri[:, 2] - c)))
    cen = c + (vol6[:, None] * (tri.sum(axis=1) + c - 4 * c)).sum(axis=0) / (4 * vol6.sum())
    return cen + (world - cen) * (exact_volume / h.volume) ** (1.0 / 3.0)


def hulls_overlap(va, vb):
    """Whether the convex hulls of two vertex sets intersect with a positive inscribed ball
    (a linear programme on the hulls' facet planes): the geometric truth for a YADE miss."""
    from scipy.optimize import linprog
    from scipy.spatial import ConvexHull

    eq = np.vstack([ConvexHull(va).equations, ConvexHull(vb).equations])  # unit normals
    res = linprog([0, 0, 0, -1], A_ub=np.hstack([eq[:, :3], np.ones((len(eq), 1))]), b_ub=-eq[:, 3],
                  bounds=[(None, None)] * 3 + [(None, 1.0)], method="highs")
    return bool(res.status == 0 and res.x[3] > 0)


def polyhedra_body(world_vertices, material, dynamic=False):
    from yade import utils

    b = utils.polyhedron([_v3(v) for v in world_vertices], material=material)
    b.dynamic = dynamic
    return b


def accuracy_polyhedra(pairs, n_dirs, scaled, exact_volumes):
    from yade import wrapper

    O = _reset()
    mat = wrapper.PolyhedraMat(young=5e9, poisson=0.25, density=2650, frictionAngle=0.46)
    O.materials.append(mat)
    ids, overlaps = [], []
    for k, p in enumerate(pairs):
        off = np.array([12.0 * k, 0.0, 0.0])
        va = world_points(p["a"], p["pa"] + off, p["qa"], hull_vertices(p["a"], n_dirs))
        vb = world_points(p["b"], p["pb"] + off, p["qb"], hull_vertices(p["b"], n_dirs))
        if scaled:
            va = volume_matched(va, p["a"].volume)
            vb = volume_matched(vb, p["b"].volume)
        overlaps.append(hulls_overlap(va, vb))
        ia = O.bodies.append(polyhedra_body(va, mat))
        ib = O.bodies.append(polyhedra_body(vb, mat))
        ids.append((ia, ib))
    O.engines = [
        wrapper.ForceResetter(),
        wrapper.InsertionSortCollider([wrapper.Bo1_Polyhedra_Aabb()], verletDist=0.0),
        wrapper.InteractionLoop([wrapper.Ig2_Polyhedra_Polyhedra_PolyhedraGeom()],
                                [wrapper.Ip2_PolyhedraMat_PolyhedraMat_PolyhedraPhys()],
                                [wrapper.Law2_PolyhedraGeom_PolyhedraPhys_Volumetric()]),
    ]
    per_pair = _one_step(O, len(pairs))
    out = []
    for (ia, ib), p, v_exact, ov in zip(ids, pairs, exact_volumes, overlaps):
        p["hulls_overlap"] = ov
        it = O.interactions[ia, ib] if O.interactions.has(ia, ib) else None
        g = it.geom if (it is not None and it.isReal) else None
        vol = float(g.penetrationVolume) if g is not None else 0.0
        if g is None or not (vol > 0) or not math.isfinite(vol):
            out.append(None)
            continue
        n = np.array([g.normal[0], g.normal[1], g.normal[2]])
        depth = p["depth"] * math.sqrt(vol / v_exact) if v_exact > 0 else float("nan")
        out.append(dict(depth=depth, normal=n, volume=vol, raw_depth=float(g.equivalentPenetrationDepth)))
    return out, per_pair


def _one_step(O, n_pairs):
    """One O.step() with engine timing on; seconds of InteractionLoop per pair."""
    O.dt = 1e-12
    O.timingEnabled = True
    O.step()
    loop = [e for e in O.engines if type(e).__name__ == "InteractionLoop"][0]
    return float(loop.execTime) * 1e-9 / max(n_pairs, 1)


def surface_nodes(shape, h):
    return int(np.clip(round(4.0 * math.pi * shape.equivalent_radius ** 2 / h ** 2), 50, 2500))


def accuracy_level_set(pairs, cells):
    from yade import utils, wrapper

    from polyell.yade_bridge import frames, native

    O = _reset()
    mat = wrapper.FrictMat(young=5e9, poisson=0.25, density=2650, frictionAngle=0.46)
    O.materials.append(mat)
    templates = {}

    def body(shape, pos, q):
        key = tuple(shape.semi_axes)
        if key not in templates:
            h = float(min(shape.semi_axes)) / cells
            templates[key] = native._level_set_body(shape, wrapper, utils, mat, h, surface_nodes(shape, h))
        tb, q_p = templates[key]
        b = wrapper.Body()
        b.shape = tb.shape  # one distance field per shape, shared
        b.material = mat
        b.state.mass = tb.state.mass
        b.state.inertia = tb.state.inertia
        b.aspherical = True
        rq = quat_matrix(q)
        b.state.pos = b.state.refPos = _v3(np.asarray(pos) + rq @ np.asarray(shape.centroid))
        ori = frames.quat_mul(np.asarray(q, float), q_p)
        b.state.ori = b.state.refOri = frames.to_quaternion(ori / np.linalg.norm(ori))
        b.dynamic = False
        return b

    ids = []
    for k, p in enumerate(pairs):
        off = np.array([12.0 * k, 0.0, 0.0])
        ia = O.bodies.append(body(p["a"], p["pa"] + off, p["qa"]))
        ib = O.bodies.append(body(p["b"], p["pb"] + off, p["qb"]))
        ids.append((ia, ib))
    O.engines = [
        wrapper.ForceResetter(),
        wrapper.InsertionSortCollider([wrapper.Bo1_LevelSet_Aabb()], verletDist=0.0),
        wrapper.InteractionLoop([wrapper.Ig2_LevelSet_LevelSet_ScGeom()],
                                [wrapper.Ip2_FrictMat_FrictMat_FrictPhys()],
                                [wrapper.Law2_ScGeom_FrictPhys_CundallStrack()]),
    ]
    per_pair = _one_step(O, len(pairs))
    out = []
    for (ia, ib), p in zip(ids, pairs):
        it = O.interactions[ia, ib] if O.interactions.has(ia, ib) else None
        g = it.geom if (it is not None and it.isReal) else None
        if g is None or not (float(g.penetrationDepth) > 0):
            out.append(None)
            continue
        sign = 1.0 if it.id1 == ia else -1.0
        n = sign * np.array([g.normal[0], g.normal[1], g.normal[2]])
        out.append(dict(depth=float(g.penetrationDepth), normal=n))
    nodes = sorted({len(tb.shape.surfNodes) for tb, _ in templates.values()})
    return out, per_pair, nodes


def summarize(method, resolution, param, pairs, got, per_pair, extra=None):
    rows_by = {}
    for shape in ("all",) + SHAPE_NAMES:
        sel = [(p, g) for p, g in zip(pairs, got) if shape == "all" or p["shape"] == shape]
        hits = [(p, g) for p, g in sel if g is not None]
        de = np.array([abs(g["depth"] - p["depth"]) / p["radius"] for p, g in hits], float)
        # A miss is a contact of depth 0 (YADE applies no force).
        dm = np.array([abs((g["depth"] if g is not None else 0.0) - p["depth"]) / p["radius"]
                       for p, g in sel], float)
        ne = np.array([math.degrees(math.acos(float(np.clip(np.dot(g["normal"] / np.linalg.norm(g["normal"]),
                                                                    p["normal"]), -1, 1))))
                       for p, g in hits], float)
        r = dict(pairs=len(sel), miss_fraction=1.0 - len(hits) / max(len(sel), 1),
                 mean_depth_error=float(de.mean()) if len(de) else float("nan"),
                 max_depth_error=float(de.max()) if len(de) else float("nan"),
                 mean_depth_error_with_misses=float(dm.mean()) if len(dm) else float("nan"),
                 mean_normal_error_deg=float(ne.mean()) if len(ne) else float("nan"),
                 max_normal_error_deg=float(ne.max()) if len(ne) else float("nan"))
        if sel and "hulls_overlap" in sel[0][0]:
            # Misses split: the hulls are really apart (the representation) or YADE's
            # Polyhedra intersection found nothing although they overlap (the Ig2).
            r["hulls_apart_fraction"] = float(np.mean([not p["hulls_overlap"] for p, _ in sel]))
            r["ig2_missed_overlapping_fraction"] = float(np.mean([p["hulls_overlap"] and g is None for p, g in sel]))
        if hits and "volume" in hits[0][1]:
            r["mean_volume_error"] = float(np.mean([abs(g["volume"] / p["v_exact"] - 1) for p, g in hits]))
            r["mean_raw_equivalent_depth_error"] = float(np.mean(
                [abs(g["raw_depth"] - p["depth"]) / p["radius"] for p, g in hits]))
        rows_by[shape] = r
    row = dict(method=method, resolution=resolution, param=param, us_per_pair_geometry=1e6 * per_pair)
    row.update(rows_by.pop("all"))
    row["by_shape"] = rows_by
    if extra:
        row.update(extra)
    return row


def run_accuracy(cfg, log):
    pairs = make_pairs(cfg["pairs"], cfg["seed"])
    for p in pairs:
        p["v_exact"] = lens_volume(p)
    rows = []
    # polyell against itself at a tight tolerance: its own contact error.
    se = np.array([p["self_error"] / p["radius"] for p in pairs])
    rows.append(dict(method="polyell", resolution="exact kernel", param=0, pairs=len(pairs),
                     miss_fraction=0.0, mean_depth_error=float(se.mean()), max_depth_error=float(se.max()),
                     mean_depth_error_with_misses=float(se.mean()),
                     mean_normal_error_deg=0.0, max_normal_error_deg=0.0,
                     depth_over_radius_range=[float(min(p["depth"] / p["radius"] for p in pairs)),
                                              float(max(p["depth"] / p["radius"] for p in pairs))]))
    for scaled in (False, True):
        name = "yade Polyhedra (volume-matched)" if scaled else "yade Polyhedra"
        for nd in cfg["poly_n"]:
            t0 = time.perf_counter()
            got, per_pair = accuracy_polyhedra(pairs, nd, scaled, [p["v_exact"] for p in pairs])
            rows.append(summarize(name, f"N={nd}", nd, pairs, got, per_pair))
            for p in pairs:
                p.pop("hulls_overlap", None)
            log(f"{name} N={nd}: depth err {rows[-1]['mean_depth_error']:.3g}  normal "
                f"{rows[-1]['mean_normal_error_deg']:.3g} deg  misses {rows[-1]['miss_fraction']:.2f} "
                f"({time.perf_counter() - t0:.1f} s)")
    for cells in cfg["ls_cells"]:
        t0 = time.perf_counter()
        got, per_pair, nodes = accuracy_level_set(pairs, cells)
        rows.append(summarize("yade LevelSet", f"h=a_min/{cells}", cells, pairs, got, per_pair,
                              extra=dict(surface_nodes=nodes)))
        log(f"LevelSet h=a_min/{cells}: depth err {rows[-1]['mean_depth_error']:.3g}  normal "
            f"{rows[-1]['mean_normal_error_deg']:.3g} deg  misses {rows[-1]['miss_fraction']:.2f} "
            f"({time.perf_counter() - t0:.1f} s)")
    return rows


# ----------------------------------------------------------------------------- cost
def dense_start(shape, n, seed, settle_steps, young=2e6):
    import polyell
    from polyell import _core

    semi = polyell.assembly(shape, n, seed=seed)
    # A soft material so that resting overlaps are ~1 % of the radius, like the accuracy pairs:
    # with polyell's default (E = 5 GPa, overlaps ~1e-4 R) the LevelSet nodes and the hulls
    # resolve almost none of the resting contacts and the peers would be timed without contacts.
    mat = _core.Material(young=young)
    v = sum(polyell.PolyEllipsoid(a).volume for a in semi)
    width = float((v / 0.6 * 0.5) ** (1.0 / 3.0))
    width = max(width, 2.5 * max(polyell.PolyEllipsoid(a).bounding_radius for a in semi))
    scene = _core.deposition_scene(semi, mat, width, seed, threads=1)
    reason = scene.run_to_rest(max_steps=settle_steps)
    c = scene.container
    return dict(semi=semi, mat=mat, pos=scene.positions.copy(), ori=scene.orientations.copy(),
                lo=np.asarray(c.lo, float), hi=np.asarray(c.hi, float), container=c, dt=float(scene.dt),
                settle_reason=str(reason), settle_steps=int(scene.iteration))


def time_polyell(start, steps):
    from polyell import _core

    s = _core.DemScene(start["semi"], start["pos"], start["ori"], start["mat"], start["container"], threads=1)
    s.step(5)
    t0 = time.perf_counter()
    s.step(steps)
    wall = time.perf_counter() - t0
    n = len(start["semi"])
    return dict(steps=steps, wall_seconds=wall, us_per_particle_step=1e6 * wall / (steps * n),
                contacts_per_particle=len(s.contacts()["i"]) / n, dt=float(s.dt))


def _run_budget(steps, budget):
    from yade import wrapper

    O = wrapper.Omega()
    O.run(1, True)  # the first step creates the interactions
    O.timingEnabled = True
    for e in O.engines:
        e.execTime = 0
    done, wall, chunk = 0, 0.0, 1
    while done < steps and wall < budget:
        k = min(chunk, steps - done)
        t0 = time.perf_counter()
        O.run(k, True)
        dt = time.perf_counter() - t0
        wall += dt
        done += k
        if dt < budget / 20:
            chunk = min(2 * chunk, 50)
    n_real = sum(1 for i in O.interactions if i.isReal)
    engines = 1e-9 * sum(float(e.execTime) for e in O.engines)
    return done, wall, n_real, engines


def _yade_row(done, wall, n_real, engines, n):
    """Cost from the engines' own timers (O.timingEnabled): O.run's start/stop latency is left
    out; the wall-clock figure is kept too."""
    return dict(steps=done, engine_seconds=engines, wall_seconds=wall,
                us_per_particle_step=1e6 * engines / max(done * n, 1),
                us_per_particle_step_wall=1e6 * wall / max(done * n, 1), contacts_per_particle=n_real / n)


def time_yade_native(start, steps, budget, cells=None):
    from polyell.yade_bridge import native

    O = _reset()
    m = start["mat"]
    n = len(start["semi"])
    kw = dict(representation="yade-sphere")
    if cells is not None:
        h_nodes = surface_nodes(__import__("polyell").PolyEllipsoid(start["semi"][0]),
                                float(min(start["semi"][0])) / cells)
        kw = dict(representation="level-set", grid_cells=cells, surface_nodes=h_nodes)
    sc = native.deposition(start["semi"], start["pos"], start["ori"], container=(start["lo"], start["hi"]),
                           density=m.density, young=m.young, poisson=m.poisson, friction=m.friction,
                           restitution=m.restitution, max_iterations=10 ** 9, check_period=10 ** 8,
                           quiet=True, **kw)
    sc.max_speed = -1.0
    r = _yade_row(*_run_budget(steps, budget), n)
    r.update(dt=float(O.dt), walls=len(sc.wall_ids), **({"surface_nodes": kw["surface_nodes"]} if cells else {}))
    return r


def time_yade_polyhedra(start, n_dirs, steps, budget):
    import polyell
    from yade import utils, wrapper

    O = _reset()
    m = start["mat"]
    mat = wrapper.PolyhedraMat(young=m.young, poisson=m.poisson, density=m.density,
                               frictionAngle=math.atan(m.friction))
    O.materials.append(mat)
    n = len(start["semi"])
    for k in range(n):
        s = polyell.PolyEllipsoid(start["semi"][k])
        q = start["ori"][k]
        origin = start["pos"][k] - quat_matrix(q) @ np.asarray(s.centroid)
        w = volume_matched(world_points(s, origin, q, hull_vertices(s, n_dirs)), s.volume)
        b = polyhedra_body(w, mat, dynamic=True)
        O.bodies.append(b)
    lo, hi = start["lo"], start["hi"]
    for axis, val in ((2, lo[2]), (0, lo[0]), (0, hi[0]), (1, lo[1]), (1, hi[1])):
        O.bodies.append(utils.wall(val, axis=axis, material=mat))
    O.engines = [
        wrapper.ForceResetter(),
        wrapper.InsertionSortCollider([wrapper.Bo1_Polyhedra_Aabb(), wrapper.Bo1_Wall_Aabb()],
                                      verletDist=0.05 * float(np.min(start["semi"]))),
        wrapper.InteractionLoop([wrapper.Ig2_Polyhedra_Polyhedra_PolyhedraGeom(),
                                 wrapper.Ig2_Wall_Polyhedra_PolyhedraGeom()],
                                [wrapper.Ip2_PolyhedraMat_PolyhedraMat_PolyhedraPhys()],
                                [wrapper.Law2_PolyhedraGeom_PolyhedraPhys_Volumetric()]),
        wrapper.NewtonIntegrator(gravity=(0, 0, -9.81), damping=0.3),
    ]
    O.dt = start["dt"]
    r = _yade_row(*_run_budget(steps, budget), n)
    r.update(dt=float(O.dt), final_max_speed=float(max(O.bodies[k].state.vel.norm() for k in range(n))))
    return r


def run_cost(cfg, log):
    rows = []
    n, steps, budget = cfg["cost_n"], cfg["cost_steps"], cfg["cost_budget_s"]
    sph = dense_start("sphere", n, cfg["seed"], cfg["settle_steps"])
    pro = dense_start("prolate", n, cfg["seed"], cfg["settle_steps"])

    def add(engine, shape, resolution, param, r, start):
        r.update(engine=engine, shape=shape, resolution=resolution, param=param, n=n,
                 start_settle_steps=start["settle_steps"], start_settle_reason=start["settle_reason"])
        rows.append(r)
        log(f"cost {engine} {shape} {resolution}: {r['us_per_particle_step']:.3g} us/particle-step "
            f"({r['steps']} steps, {r['contacts_per_particle']:.2f} contacts/particle)")

    add("yade spheres", "sphere", "Hertz-Mindlin", 0, time_yade_native(sph, steps, budget), sph)
    add("polyell", "sphere", "exact kernel", 0, time_polyell(sph, steps), sph)
    add("polyell", "prolate", "exact kernel", 0, time_polyell(pro, steps), pro)
    for cells in cfg["ls_cells"]:
        try:
            add("yade LevelSet", "prolate", f"h=a_min/{cells}", cells,
                time_yade_native(pro, steps, budget, cells=cells), pro)
        except Exception as e:  # noqa: BLE001
            rows.append(dict(engine="yade LevelSet", shape="prolate", resolution=f"h=a_min/{cells}",
                             param=cells, error=str(e)[-500:]))
    for nd in cfg.get("cost_poly_n", cfg["poly_n"]):
        try:
            add("yade Polyhedra (volume-matched)", "prolate", f"N={nd}", nd,
                time_yade_polyhedra(pro, nd, steps, budget), pro)
        except Exception as e:  # noqa: BLE001
            rows.append(dict(engine="yade Polyhedra (volume-matched)", shape="prolate", resolution=f"N={nd}",
                             param=nd, error=str(e)[-500:]))
    unit = rows[0]["us_per_particle_step"]
    for r in rows:
        if "us_per_particle_step" in r:
            r["relative_to_yade_spheres"] = r["us_per_particle_step"] / unit
    return rows


# ----------------------------------------------------------------------------- main
def write_json(path, obj):
    from polyell.io import atomic_write

    with atomic_write(path) as f:
        json.dump(obj, f, indent=1, default=float)


def main(argv):
    args = argv[1:]
    if not args or args[0].startswith("-"):
        print("usage: yade -n -x bench/peers/yade_shapes.py OUT.json [--quick] [--config JSON]")
        sys.exit(2)
    out = args[0]
    cfg = dict(CONFIGS["quick" if "--quick" in args else "default"])
    if "--config" in args:
        cfg.update(json.loads(args[args.index("--config") + 1]))
    t_start = time.perf_counter()

    def log(msg):
        print(f"[yade_shapes {time.perf_counter() - t_start:6.1f} s] {msg}", flush=True)

    result = {"config": cfg, "accuracy": [], "cost": [], "notes": {
        "depth_error": "|depth - exact| / R, R = smaller equivalent radius of the pair",
        "polyhedra_depth": "volume-equivalent depth: exact depth * sqrt(V_yade / V_exact)",
        "cost_start": "polyell deposition to rest (run_to_rest), then fixed steps from that state",
        "polyhedra_cost_hulls": "volume-matched hulls (raw inscribed hulls lose the resting contacts)",
    }}
    result["accuracy"] = run_accuracy(cfg, log)
    write_json(out, dict(result, seconds=time.perf_counter() - t_start))
    if cfg.get("cost", True):
        try:
            result["cost"] = run_cost(cfg, log)
        except Exception as e:  # noqa: BLE001
            import traceback

            result["cost_error"] = "".join(traceback.format_exception(e))[-2000:]
            log(f"cost failed: {e}")
    result["seconds"] = time.perf_counter() - t_start
    write_json(out, result)
    log(f"wrote {out}")


main(sys.argv)
