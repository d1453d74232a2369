# SPDX-License-Identifier: MIT
"""Dynamics of PolyEllipsoid bodies in YADE's own loop (polyell's law unless named).

    yade -n -x tests/yade/plugin_dynamics.py

- a PolyEllipsoid sphere bouncing off a Wall: the rebound speed is the restitution times the
  impact speed (polyell's damping ratio is exact for Hertz), and the kinetic energy lost is
  O.energy's viscDamp + plastDissip;
- a prolate released at 45 degrees onto a floor ends lying flat;
- a mixed pile (YADE Spheres and PolyEllipsoid prolates and carrots) poured into a box of
  Walls comes to rest inside it, with small overlaps and a balanced energy;
- a needle turning in place touches a sphere its box did not reach when the collider last ran;
- the same prolate in polyell's DemScene and in YADE's loop agrees to the discretisation error;
- O.save / O.load mid-run: the loaded scene holds the PolyEllipsoid bodies, geometries (warm
  starts, depths) and contact springs, and goes on as the original run does.
"""
import math
import os
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(sys.argv[0])))
import numpy as np  # noqa: E402
import plugin_util as t  # noqa: E402

import polyell  # noqa: E402
import polyell.yade as pe  # noqa: E402
from yade import utils, wrapper  # noqa: E402
from yade.minieigenHP import Vector3  # noqa: E402


def energy_total(O):
    return sum(O.energy[k] for k in O.energy.keys())


def box_walls(O, half, height=None):
    """Walls x = +-half, y = +-half and the floor z = 0."""
    O.bodies.append([utils.wall(0, axis=2, sense=1),
                     utils.wall(-half, axis=0, sense=1), utils.wall(half, axis=0, sense=-1),
                     utils.wall(-half, axis=1, sense=1), utils.wall(half, axis=1, sense=-1)])


# ---------------------------------------------------------------------- bounce: restitution and energy
# No gravity during the collision (it would change the rebound): a binary collision with a wall.
r, v0 = 0.1, 1.0
for e in (0.5, 0.9):
    O = t.reset()
    O.bodies.append(utils.wall(0, axis=2, sense=1))
    O.bodies.append(pe.body([r] * 6, (0, 0, r + 0.002)))
    ball = O.bodies[-1]
    ball.state.vel = (0, 0, -v0)
    O.engines = pe.engines(gravity=(0, 0, 0), restitution=e)
    O.dt = pe.time_step(0.05)  # ~80 steps per collision (0.3: ~12, restitution off by 2 %)
    O.trackEnergy = True
    touched = False
    while O.iter < 100000:
        O.step()
        if O.interactions.countReal():
            touched = True
        elif touched:
            break
    k0 = 0.5 * ball.state.mass * v0 ** 2
    t.close(ball.state.vel[2] / v0, e, 5e-3, f"bounce: rebound / impact speed = restitution {e}")
    balance = O.energy["kinetic"] + O.energy["viscDamp"] + O.energy["plastDissip"] - k0
    t.check(abs(balance) < 1e-3 * k0, f"bounce (e = {e}): kinetic + dissipated = initial kinetic "
            f"energy to {abs(balance) / k0:.2g}")

# ---------------------------------------------------------------------- tilted prolate lies down
a, b = 0.3, 0.1
O = t.reset()
O.bodies.append(utils.wall(0, axis=2, sense=1))
tilt = math.radians(45)
q = (math.cos(tilt / 2), 0.0, math.sin(tilt / 2), 0.0)  # about y: the long (x) axis tilts up
z0 = math.sqrt((a * math.sin(tilt)) ** 2 + (b * math.cos(tilt)) ** 2) + 0.01
O.bodies.append(pe.body([a, a, b, b, b, b], (0, 0, z0), q))
p = O.bodies[-1]
O.engines = pe.engines(gravity=(0, 0, -t.G), damping=0.2)
O.dt = pe.time_step()
O.run(30000, True)
_, qs = pe.centroid_pose(p)
long_axis = polyell.io.quat_to_matrix(qs)[:, 0]
angle = math.degrees(math.asin(min(1.0, abs(long_axis[2]))))
t.check(angle < 0.5, f"tilted prolate ends lying flat: long axis {angle:.3f} deg from horizontal")
t.close(p.state.pos[2], b - t.hertz_overlap(p.state.mass * t.G, a), 1e-3, "lying prolate: height b - Hertz overlap")

# ---------------------------------------------------------------------- the same as polyell's engine
# A tilted prolate bouncing on the floor, in polyell's DemScene and in YADE's loop from the same
# state and step: free flight is bitwise the same, and after the bounces the two differ only by
# the integrators' discretisation, which shrinks with dt.
from polyell.yade_bridge import native  # noqa: E402

a1 = np.array([[0.9, 0.5, 0.4, 0.4, 0.3, 0.3]])
q1 = np.array([[0.9, 0.2, 0.35, 0.1]]) / np.linalg.norm([0.9, 0.2, 0.35, 0.1])
x1 = np.array([[0.0, 0.0, 1.2]])
lo1, hi1 = np.array([-3.0, -3.0, 0.0]), np.array([3.0, 3.0, 5.0])
gaps = []
for safety in (0.3, 0.075):
    O = t.reset()
    s = polyell.DemScene(a1, x1, q1, polyell.Material(young=1e9), polyell.Container(lo1, hi1),
                         threads=1, dt_safety=safety)
    sc = native.deposition(a1, x1, q1, container=(lo1, hi1), young=1e9, max_iterations=10 ** 9,
                           check_period=10 ** 8, quiet=True)
    O.dt = s.dt
    # polyell's leap-frog starts with v(-dt/2) = -g dt/2 (v(0) = 0), YADE's with v(-dt/2) = 0.
    O.bodies[int(sc.body_ids[0])].state.vel = (0, 0, t.G * s.dt / 2)
    steps = int(0.9 / s.dt)
    s.step(steps)
    O.run(steps, True)
    pos, ori, _, _ = sc.state()
    gaps.append(float(np.abs(pos - np.asarray(s.positions)).max()))
t.check(gaps[1] < 1e-4 and gaps[0] / gaps[1] > 3,
        f"tilted prolate: YADE loop vs polyell's engine after two bounces {gaps[0]:.2g} m (dt), "
        f"{gaps[1]:.2g} m (dt / 4)")

# ---------------------------------------------------------------------- mixed pile
O = t.reset()
half = 0.35
box_walls(O, half)
rng = np.random.default_rng(3)
shapes = [("sphere", 0.05), ("prolate", [0.08, 0.08, 0.04, 0.04, 0.04, 0.04]),
          ("carrot", [0.09, 0.04, 0.04, 0.04, 0.04, 0.04])]
k = 0
for layer in range(3):
    for i in range(4):
        for j in range(4):
            kind, size = shapes[k % 3]
            k += 1
            c = (-half + (i + 0.5) * half / 2, -half + (j + 0.5) * half / 2, 0.1 + 0.2 * layer)
            if kind == "sphere":
                O.bodies.append(utils.sphere(c, size))
            else:
                qq = rng.normal(size=4)
                O.bodies.append(pe.body(size, c, qq / np.linalg.norm(qq)))
particles = [bb for bb in O.bodies if not isinstance(bb.shape, wrapper.Wall)]
O.engines = pe.engines(gravity=(0, 0, -t.G), damping=0.0, restitution=0.3)
O.dt = pe.time_step(0.1)
O.trackEnergy = True
O.step()
e0 = energy_total(O)
pot0 = sum(bb.state.mass * t.G * bb.state.pos[2] for bb in particles)
O.run(100000, True)
vmax = max(bb.state.vel.norm() for bb in particles)
t.check(vmax < 1e-2, f"mixed pile at rest: max speed {vmax:.3g} m/s")
inside = all(abs(bb.state.pos[0]) < half and abs(bb.state.pos[1]) < half and bb.state.pos[2] > 0
             for bb in particles)
t.check(inside, "mixed pile: every particle inside the box")
depth = max(i.geom.penetrationDepth for i in O.interactions if i.isReal)
t.check(depth < 0.02 * 0.04, f"mixed pile: largest overlap {depth:.3g} m < 2 % of the smallest semi-axis")
t.check(abs(energy_total(O) - e0) < 2e-3 * pot0,
        f"mixed pile: energy balance {energy_total(O) - e0:.3g} J of {pot0:.4g} J")
kinds = {type(i.geom).__name__ for i in O.interactions if i.isReal}
t.check(kinds == {"PolyEllipsoidGeom", "ScGeom"}, f"mixed pile: sphere and poly-ellipsoid contacts {kinds}")

# ---------------------------------------------------------------------- a needle turning in place
# The collider re-sorts on displacement only; a 10:1 needle spinning about its centroid towards
# a sphere that its box did not reach must still touch it (a turn beyond
# Bo1_PolyEllipsoid_Aabb.rotationAllowance asks for a new sort).
O = t.reset()
O.bodies.append(pe.body([1.0, 1.0, 0.1, 0.1, 0.1, 0.1], (0, 0, 0)))
needle = O.bodies[-1]
omega = Vector3(0, 0, 2.0)
needle.state.angVel = omega
needle.state.angMom = Vector3(0, 0, needle.state.inertia[2] * 2.0)  # principal axis z
O.bodies.append(utils.sphere((0.0, 0.75, 0.0), 0.2))
ball = O.bodies[-1]
O.engines = pe.engines(gravity=(0, 0, 0), verlet_dist=0.05)
O.dt = pe.time_step()
touched_at = None
for k in range(int(1.2 / O.dt)):  # 2.4 rad: the tip sweeps past the sphere
    O.step()
    if touched_at is None and O.interactions.countReal():
        touched_at = O.time
t.check(touched_at is not None and ball.state.vel.norm() > 0,
        f"needle turning in place touches the sphere (at t = {touched_at} s, sphere speed "
        f"{ball.state.vel.norm():.3g} m/s)")

# ---------------------------------------------------------------------- O.save / O.load round trip
O = t.reset()
box_walls(O, 0.25)
for i in range(8):
    O.bodies.append(pe.body([0.09, 0.04, 0.04, 0.04, 0.04, 0.04],
                            (-0.12 + 0.08 * (i % 4), -0.05 + 0.1 * (i // 4), 0.08 + 0.02 * i),
                            (math.cos(0.3 * i), math.sin(0.3 * i), 0.2, 0.0)))
O.engines = pe.engines(gravity=(0, 0, -t.G))
O.dt = pe.time_step()
O.run(3000, True)
path = os.path.join(tempfile.mkdtemp(), "scene.yade.gz")
O.save(path)
springs = {(i.id1, i.id2): np.array(i.phys.shearSpring) for i in O.interactions if i.isReal}
depths = {(i.id1, i.id2): i.geom.penetrationDepth for i in O.interactions if i.isReal}
O.run(500, True)
after = np.array([list(bb.state.pos) for bb in O.bodies])
O.load(path)
t.check(all(isinstance(bb.shape, (wrapper.PolyEllipsoid, wrapper.Wall)) for bb in O.bodies),
        "O.load: the scene holds PolyEllipsoid bodies")
c = O.bodies[5].shape.centroid
t.check(abs(c[0] - 0.375 * 0.05) < 1e-15, "O.load: derived attributes rebuilt (centroid)")
loaded = {(i.id1, i.id2): np.array(i.phys.shearSpring) for i in O.interactions if i.isReal}
t.check(len(springs) > 3 and springs.keys() == loaded.keys()
        and all(np.array_equal(springs[kk], loaded[kk]) for kk in springs),
        f"O.load: {len(springs)} contacts with their springs")
loaded = {(i.id1, i.id2): i.geom.penetrationDepth for i in O.interactions if i.isReal}
t.check(loaded == depths and all(d > 0 for d in depths.values()),
        "O.load: the contacts' depths kept (ScGeom does not save them; PolyEllipsoidGeom does)")
pairs = [i for i in O.interactions if i.isReal and isinstance(O.bodies[i.id1].shape, wrapper.PolyEllipsoid)]
t.check(len(pairs) > 0 and all(i.geom.kernelNormalValid for i in pairs),
        f"O.load: warm starts kept ({len(pairs)} particle pairs)")
O.run(500, True)
again = np.array([list(bb.state.pos) for bb in O.bodies])
# The distributed rest check's unbalanced force (sums over a rank's bodies and contacts, added
# over the ranks) is YADE's own in one process.
from polyell.yade_bridge import native  # noqa: E402

sums = native.unbalanced_sums(O, [bb for bb in O.bodies if bb.dynamic], 0)
unb = utils.unbalancedForce()
t.check(sums[3] > 0 and abs(sums[0] / sums[1] / (sums[2] / sums[3]) - unb) <= 1e-12 * unb,
        f"unbalanced_sums gives utils.unbalancedForce() ({unb:.6g})")
t.check(np.max(np.abs(again - after)) < 1e-9, f"O.load: the run goes on as before "
        f"(largest difference {np.max(np.abs(again - after)):.3g} m)")
t.finish()
