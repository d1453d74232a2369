# SPDX-License-Identifier: MIT
"""Static contacts of PolyEllipsoid bodies in YADE's own loop against Hertz's closed forms.

    yade -n -x tests/yade/plugin_contacts.py

- a PolyEllipsoid sphere at rest on a Wall and on a Facet floor (placed across the diagonal of
  a two-triangle facet box side: one contact, not two) sits at Hertz's overlap (mg / k)^(2/3),
  with polyell's law and with YADE's unchanged Ip2_FrictMat_FrictMat_MindlinPhys +
  Law2_ScGeom_MindlinPhys_Mindlin;
- a prolate lying on a Wall matches Hertz with its Gaussian radius sqrt(a^2/b * b) = a;
- two prolates pressed together side by side (equators touching, R* = a/2) and a YADE Sphere
  pressed on a PolyEllipsoid give the analytic Hertz force;
- two prolates touching across a periodic cell's boundary: Hertz's force, no torque;
- the class attributes (volume, centroid, principal frame, inertia) and body()/shape_pose()
  round trip; bad semi-axes raise ValueError naming the axis.
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(sys.argv[0])))
import numpy as np  # noqa: E402
import plugin_util as t  # noqa: E402

import polyell  # noqa: E402
import polyell.yade as pe  # noqa: E402
from yade import geom, utils, wrapper  # noqa: E402


def settle(O, steps, damping=0.4, law="polyell"):
    O.engines = pe.engines(gravity=(0, 0, -t.G), damping=damping, law=law)
    O.dt = pe.time_step()
    O.run(steps, True)


def shared_edge_point(O):
    """A point a third of the way along the edge the floor's two facets share."""
    verts = []
    for f in O.bodies:
        verts.append({tuple(np.round(np.array(f.state.pos + f.state.ori * v), 12)) for v in f.shape.vertices})
    shared = sorted(verts[0] & verts[1])
    assert len(shared) == 2, shared
    return np.array(shared[0]) + (np.array(shared[1]) - np.array(shared[0])) / 3


def normal_forces(O):
    return [i.phys.normalForce.norm() for i in O.interactions if i.isReal]


# ---------------------------------------------------------------------- classes and frames
s = wrapper.PolyEllipsoid(semiAxes=(1.0, 0.4, 0.5, 0.5, 0.6, 0.2))
ref = polyell.PolyEllipsoid([1.0, 0.4, 0.5, 0.5, 0.6, 0.2])
t.close(s.volume, ref.volume, 1e-14, "PolyEllipsoid.volume")
t.check(np.allclose(list(s.centroid), ref.centroid, atol=1e-15), "PolyEllipsoid.centroid")
t.check(np.allclose(sorted(s.principalInertia), sorted(ref.principal_moments), rtol=1e-13),
        "PolyEllipsoid.principalInertia")
try:
    wrapper.PolyEllipsoid(semiAxes=(1, 1, 1, -0.5, 1, 1))
    t.check(False, "negative semi-axis refused")
except ValueError as e:
    t.check("y-" in str(e) and "-0.5" in str(e), f"negative semi-axis refused by name: {e}")
try:
    pe.body([1, 1, 1, 1, 1, float("nan")], (0, 0, 0))
    t.check(False, "NaN semi-axis refused")
except ValueError as e:
    t.check("nan" in str(e).lower(), f"NaN semi-axis refused: {e}")

O = t.reset()
q = np.array([0.8, 0.1, -0.5, 0.3])
q /= np.linalg.norm(q)
b = pe.body([1.0, 0.4, 0.5, 0.5, 0.6, 0.2], (1.0, 2.0, 3.0), q)
c, q2 = pe.centroid_pose(b)
t.check(np.allclose(c, [1, 2, 3]) and np.allclose(q2 * np.sign(q2[0]), q, atol=1e-14),
        "centroid_pose gives body()'s centroid and shape orientation back")
origin, q3 = pe.shape_pose(b)
t.check(np.allclose(origin + polyell.io.quat_to_matrix(q3) @ np.asarray(ref.centroid), [1, 2, 3]),
        "shape_pose: the octant origin + R c is the centroid")
t.close(b.state.mass, t.RHO * ref.volume, 1e-14, "mass = density x volume")
t.check(b.aspherical and np.allclose(list(b.state.inertia), t.RHO * np.asarray(s.principalInertia)),
        "aspherical body with principal inertia")

# ---------------------------------------------------------------------- sphere at rest on a Wall / a Facet floor
r = 0.1
for law in ("polyell", "yade"):
    for floor in ("wall", "facet"):
        O = t.reset()
        if floor == "wall":
            O.bodies.append(utils.wall(0, axis=2, sense=1))
            x0 = (0.0, 0.0)
        else:
            O.bodies.append(geom.facetBox((0, 0, 0.5), (1, 1, 0.5), wallMask=16))  # the floor (-z): 2 triangles
            x0 = tuple(shared_edge_point(O)[:2])  # on the floor's diagonal
        O.bodies.append(pe.body([r] * 6, (*x0, r * 0.9995)))
        ball = O.bodies[-1]
        settle(O, 6000, law=law)
        d = r - ball.state.pos[2]
        expected = t.hertz_overlap(ball.state.mass * t.G, r)
        t.close(d, expected, 2e-3, f"sphere on a {floor}, {law} law: Hertz overlap (m g / k)^(2/3)")
        t.check(len(normal_forces(O)) == 1, f"sphere on a {floor}: one contact (got {len(normal_forces(O))})")

# ---------------------------------------------------------------------- prolate lying on a Wall
a, bb = 0.3, 0.1
O = t.reset()
O.bodies.append(utils.wall(0, axis=2, sense=1))
O.bodies.append(pe.body([a, a, bb, bb, bb, bb], (0, 0, bb * 0.999)))
p = O.bodies[-1]
settle(O, 8000)
i = [i for i in O.interactions if i.isReal][0]
t.close(i.geom.refR2, a, 1e-6, "prolate lying: Gaussian radius at the contact = a")
t.close(bb - p.state.pos[2], t.hertz_overlap(p.state.mass * t.G, a), 2e-3,
        "prolate lying on a wall: Hertz overlap with R = a")

# ---------------------------------------------------------------------- two prolates pressed together
for law in ("polyell", "yade"):
    O = t.reset()
    depth = 2e-3
    O.bodies.append(pe.body([a, a, bb, bb, bb, bb], (0, 0, 0), fixed=True))
    O.bodies.append(pe.body([a, a, bb, bb, bb, bb], (0, 2 * bb - depth, 0), fixed=True))
    O.engines = pe.engines(gravity=(0, 0, 0), law=law)
    O.dt = pe.time_step()
    O.step()
    i = O.interactions[0, 1]
    t.close(i.geom.penetrationDepth, depth, 1e-12, "pressed prolates: depth")
    t.close(i.phys.normalForce.norm(), t.hertz_force(depth, a / 2), 1e-9,
            f"pressed prolates, {law} law: Hertz force with R* = a/2")

# ---------------------------------------------------------------------- mixed: a YADE Sphere on a PolyEllipsoid
O = t.reset()
O.bodies.append(pe.body([a, a, a, a, bb, bb], (0, 0, 0), fixed=True))  # an oblate, Gaussian radius a^2/b on top
rs, depth = 0.05, 1e-3
O.bodies.append(utils.sphere((0.0, 0.0, bb + rs - depth), rs, fixed=True))
O.engines = pe.engines(gravity=(0, 0, 0))
O.dt = pe.time_step()
O.step()
i = O.interactions[0, 1]
big = a * a / bb
t.close(i.geom.refR2 if i.id1 == 1 else i.geom.refR1, big, 1e-9, "oblate top: Gaussian radius a^2/b")
t.close(i.phys.normalForce.norm(), t.hertz_force(depth, big * rs / (big + rs)), 1e-9,
        "YADE Sphere on a PolyEllipsoid: Hertz force")
# ---------------------------------------------------------------------- bad constants
try:
    wrapper.Ip2_FrictMat_FrictMat_PolyellMindlinPhys(rollingFriction=-0.1)
    t.check(False, "negative rollingFriction refused")
except ValueError as e:
    t.check("rollingFriction" in str(e), f"negative rollingFriction refused by name: {e}")
try:
    wrapper.Ip2_FrictMat_FrictMat_PolyellMindlinPhys(restitution=1.5)
    t.check(False, "restitution 1.5 refused")
except ValueError as e:
    t.check("restitution" in str(e) and "1.5" in str(e), f"restitution 1.5 refused by name: {e}")
O = t.reset(young=0.0)  # no Hertz contact: the run stops (an exception would abort yade)
O.bodies.append(pe.body([0.1] * 6, (0, 0, 0), fixed=True))
O.bodies.append(pe.body([0.1] * 6, (0.19, 0, 0), fixed=True))
O.engines = pe.engines(gravity=(0, 0, 0))
O.dt = 1e-4
O.run(100, True)
t.check(O.iter < 5 and O.interactions.countReal() == 0 and O.forces.f(1).norm() == 0,
        f"a material with E = 0 stops the run at iteration {O.iter} without a force")

# ---------------------------------------------------------------------- periodic cell
# Two prolates side by side across the cell's x boundary (equators touching, R* = a/2): the
# force is Hertz's, equal and opposite, along x, without torque. Offset along their axes, the
# contact leaves the line of centres: polyell's law gives the torques of the same pair placed
# without the cell (YADE's Mindlin puts its periodic torque on the line of centres).
for law in ("polyell", "yade"):
    O = t.reset()
    O.periodic = True
    O.cell.setBox(2.0, 2.0, 2.0)
    depth = 1e-3
    O.bodies.append(pe.body([bb, bb, a, a, bb, bb], (bb - depth / 2, 1.0, 1.0), fixed=True))
    O.bodies.append(pe.body([bb, bb, a, a, bb, bb], (2.0 - bb + depth / 2, 1.0, 1.0), fixed=True))
    O.engines = pe.engines(gravity=(0, 0, 0), law=law)
    O.dt = pe.time_step()
    O.step()
    real = [i for i in O.interactions if i.isReal]
    t.check(len(real) == 1, f"periodic, {law} law: one contact across the boundary ({len(real)})")
    if real:
        f0, f1 = np.array(O.forces.f(0)), np.array(O.forces.f(1))
        t.close(np.linalg.norm(f0), t.hertz_force(depth, a / 2), 1e-9, f"periodic, {law} law: Hertz force")
        t.check(np.allclose(f0, -f1) and abs(f0[0]) > 0.999 * np.linalg.norm(f0),
                f"periodic, {law} law: equal, opposite, along x")
        tq = max(np.linalg.norm(O.forces.t(0)), np.linalg.norm(O.forces.t(1)))
        t.check(tq < 1e-9 * np.linalg.norm(f0) * a, f"periodic, {law} law: no torque ({tq:.3g} N m)")


def offset_pair(periodic):
    O = t.reset()
    O.periodic = periodic
    if periodic:
        O.cell.setBox(2.0, 2.0, 2.0)
    x1 = 2.0 - bb + 3e-3 / 2 if periodic else -bb + 3e-3 / 2
    O.bodies.append(pe.body([bb, bb, a, a, bb, bb], (bb - 3e-3 / 2, 1.0, 1.0), fixed=True))
    O.bodies.append(pe.body([bb, bb, a, a, bb, bb], (x1, 1.05, 1.0), fixed=True))
    O.engines = pe.engines(gravity=(0, 0, 0))
    O.dt = pe.time_step()
    O.step()
    return [np.array(v) for v in (O.forces.f(0), O.forces.t(0), O.forces.f(1), O.forces.t(1))]


per, flat = offset_pair(True), offset_pair(False)
scale = np.linalg.norm(flat[0]) * a
t.check(np.linalg.norm(flat[0]) > 0 and np.linalg.norm(flat[1]) > 1e-3 * scale,
        f"offset pair: in contact, with a torque ({np.linalg.norm(flat[1]):.3g} N m)")
t.check(all(np.allclose(p, q, rtol=1e-9, atol=1e-9 * scale) for p, q in zip(per, flat)),
        "periodic offset pair, polyell law: forces and torques of the same pair without the cell")
t.finish()
