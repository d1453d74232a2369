# SPDX-License-Identifier: MIT
"""PolyEllipsoidMC: polyell's Monte Carlo relaxation as a YADE GlobalEngine on O.bodies.

    yade -n -x tests/yade/plugin_mc.py

- 120 carrots in a periodic cell from MonteCarloPacking's own random start, least-squares finish:
  the engine converges in the steps polyell's MonteCarloPacking takes from that start (to 2 %),
  to its packing fraction (to 1e-4), and the cell has grown with the relaxation's box; O.run()
  stops by itself (the Fire finish's minima and rescalings turn the bodies' rounding into a
  different, equally jammed packing: the same start, not the same run); with the default (Fire)
  finish the engine ends jammed, its mean overlap between tolerance / 10 and tolerance;
- a mixed scene (YADE Spheres and PolyEllipsoid prolates) in a box of hard walls ends inside
  the grown box, below the tolerance;
- O.save mid-run and O.load: the loaded scene ends bitwise as the original; so does a new scene
  of the same bodies given saveState()'s bytes (a checkpoint); a body moved between
  iterations is taken over;
- every attribute the bridge maps defaults to McOptions' value; bad options are refused by name
  (a RuntimeError from O.run); so is one body in a periodic cell, which cannot jam.
"""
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


def poses(O, ids):
    return np.array([np.r_[pe.centroid_pose(O.bodies[i])[0], pe.centroid_pose(O.bodies[i])[1]] for i in ids])


# ---------------------------------------------------------------------- periodic carrots
semi = polyell.assembly("carrot", 120, 3)
start = polyell.MonteCarloPacking(semi, seed=3)
x0, q0 = np.array(start.positions), np.array(start.orientations)
size0 = np.array(start.box_size)
ref = polyell.MonteCarloPacking(semi, positions=x0, orientations=q0, box_lo=start.box_lo, box_size=size0, seed=3,
                                options=polyell.McOptions(finish="least-squares"))
t.check(ref.run(), "MonteCarloPacking converges")
O = t.reset()
O.periodic = True
O.cell.setBox(*size0)
ids = [O.bodies.append(pe.body(semi[k], x0[k], q0[k])) for k in range(len(semi))]
O.engines = [wrapper.PolyEllipsoidMC(stepsPerIteration=25, finish="least-squares")]
O.run()
O.wait()
mc = O.engines[0]
t.check(mc.converged and mc.meanOverlap < mc.tolerance, f"engine converged (eps {mc.meanOverlap:.3g})")
# The bodies hold the start to rounding (State.ori = q (x) principalOri), which the relaxation's
# many steps amplify: the same run, not bitwise the same.
t.check(abs(mc.steps - ref.steps) <= 0.02 * ref.steps, f"engine steps {mc.steps} ~ MonteCarloPacking's {ref.steps}")
t.close(mc.packingFraction, ref.packing_fraction, 1e-4, "engine packing fraction = MonteCarloPacking's")
t.check(O.iter == -(-mc.steps // 25), f"O.run() stopped at convergence (iteration {O.iter})")
t.check(np.allclose(list(O.cell.size), list(mc.domainMax), rtol=1e-12) and O.cell.size[0] > size0[0],
        f"the cell grew with the relaxation's box: {size0[0]:.4g} -> {O.cell.size[0]:.4g} m")
vol = sum(polyell.PolyEllipsoid(a).volume for a in semi)
t.close(vol / np.prod(list(O.cell.size)), mc.packingFraction, 1e-12, "packing fraction = volume / cell volume")
p = poses(O, ids)
t.check(np.all(p[:, :3] >= 0) and np.all(p[:, :3] < np.array(list(O.cell.size))), "centroids wrapped into the cell")
O = t.reset()
O.periodic = True
O.cell.setBox(*size0)
ids = [O.bodies.append(pe.body(semi[k], x0[k], q0[k])) for k in range(len(semi))]
O.engines = [wrapper.PolyEllipsoidMC(stepsPerIteration=25)]
O.run()
O.wait()
mc = O.engines[0]
t.check(mc.converged and 0.1 * mc.tolerance <= mc.meanOverlap <= mc.tolerance and mc.packingFraction > 0.69,
        f"default (Fire) finish: jammed, eps {mc.meanOverlap:.3g}, phi {mc.packingFraction:.4f}")

# ---------------------------------------------------------------------- walls, mixed
O = t.reset()
rng = np.random.default_rng(5)
ids = []
for k in range(60):
    c = rng.uniform(0.15, 0.75, 3)
    if k % 2:
        ids.append(O.bodies.append(utils.sphere(c, 0.12)))
    else:
        q = rng.normal(size=4)
        ids.append(O.bodies.append(pe.body([0.2, 0.2, 0.1, 0.1, 0.1, 0.1], c, q / np.linalg.norm(q))))
O.bodies.append(utils.wall(0, axis=2, sense=1))  # not relaxed (not a PolyEllipsoid or Sphere)
O.engines = [wrapper.PolyEllipsoidMC(boxMin=(0, 0, 0), boxMax=(0.9, 0.9, 0.9))]  # phi = 0.64 at the start
O.run()
O.wait()
mc = O.engines[0]
t.check(mc.converged and len(mc.bodyIds) == 60, f"walls: converged with the 60 particles ({len(mc.bodyIds)})")
lo, hi = np.array(list(mc.domainMin)), np.array(list(mc.domainMax))
centroids = np.array([list(O.bodies[i].state.pos) for i in ids])
inside = bool(np.all(centroids > lo) and np.all(centroids < hi))
t.check(inside and np.all(hi - lo > 0.9), f"walls: centroids inside the grown box {lo} - {hi} ({centroids.min(axis=0)} - {centroids.max(axis=0)})")
t.check(mc.meanOverlap < mc.tolerance, f"walls: eps {mc.meanOverlap:.3g} below the tolerance")

# ---------------------------------------------------------------------- O.save / O.load
O = t.reset()
O.periodic = True
O.cell.setBox(*size0)
ids = [O.bodies.append(pe.body(semi[k], x0[k], q0[k])) for k in range(len(semi))]
O.engines = [wrapper.PolyEllipsoidMC(stepsPerIteration=20, threads=1)]
O.run(3, True)
path = os.path.join(tempfile.mkdtemp(), "mc.yade.gz")
O.save(path)
O.run()
O.wait()
end, steps = poses(O, ids), O.engines[0].steps
O.load(path)
t.check(O.engines[0].steps == 60 and len(O.engines[0].bodyIds) == len(semi),
        f"O.load: the engine (at step {O.engines[0].steps}) and its bodies")
O.run()
O.wait()
t.check(O.engines[0].steps == steps and np.array_equal(poses(O, ids), end),
        f"O.load: the loaded relaxation ends bitwise as the original ({steps} steps)")

# ---------------------------------------------------------------------- saveState / loadState
# A checkpoint: the bodies' States and the relaxation's bytes; a new scene of those bodies
# continues bitwise.
O = t.reset()
O.periodic = True
O.cell.setBox(*size0)
ids = [O.bodies.append(pe.body(semi[k], x0[k], q0[k])) for k in range(len(semi))]
O.engines = [wrapper.PolyEllipsoidMC(stepsPerIteration=20, threads=1)]
O.run(3, True)
blob, cell = O.engines[0].saveState(), list(O.cell.size)
states = [(O.bodies[i].state.pos, O.bodies[i].state.ori) for i in ids]
O.run()
O.wait()
end, steps = poses(O, ids), O.engines[0].steps
O = t.reset()
O.periodic = True
O.cell.setBox(*cell)
for k, (pos, ori) in enumerate(states):
    b = pe.body(semi[k], x0[k], q0[k])
    b.state.pos, b.state.ori = pos, ori
    O.bodies.append(b)
O.engines = [wrapper.PolyEllipsoidMC(stepsPerIteration=20, threads=1)]
O.engines[0].loadState(blob)
O.run()
O.wait()
t.check(O.engines[0].steps == steps and np.array_equal(poses(O, ids), end),
        f"loadState(saveState()): a new scene of the same bodies ends bitwise as the original ({steps} steps)")
try:
    O.engines[0].loadState(b"not a snapshot")
    t.check(False, "a damaged snapshot refused")
except ValueError as e:
    t.check("snapshot" in str(e).lower() or "truncated" in str(e).lower(), f"a damaged snapshot refused: {e}")

# ---------------------------------------------------------------------- an edit
def moved_after(edit):
    O = t.reset()
    O.periodic = True
    O.cell.setBox(*size0)
    ids = [O.bodies.append(pe.body(semi[k], x0[k], q0[k])) for k in range(len(semi))]
    O.engines = [wrapper.PolyEllipsoidMC(stepsPerIteration=5)]
    O.run(2, True)
    b = O.bodies[ids[7]]
    if edit:
        b.state.pos = b.state.pos + Vector3(0.3, 0.0, 0.0)
    O.step()
    return np.array(list(b.state.pos)), O.engines[0]


plain, _ = moved_after(False)
edited, mc = moved_after(True)
t.check(mc.restarts == 1 and mc.steps == 15 and np.linalg.norm(edited - plain) > 0.05,
        f"a body moved between iterations is taken over (restarts {mc.restarts}, steps {mc.steps}, "
        f"{np.linalg.norm(edited - plain):.3g} m from the unedited run)")

# ---------------------------------------------------------------------- defaults, bad options
from polyell.yade_bridge.relaxation import OPTIONS  # noqa: E402

engine, defaults = wrapper.PolyEllipsoidMC(), polyell.McOptions().as_dict()
differ = {k: (getattr(engine, attr), defaults[k]) for k, attr in OPTIONS.items()
          if not (getattr(engine, attr) == defaults[k] or str(getattr(engine, attr)) == str(defaults[k]))}
t.check(not differ, f"every mapped attribute defaults to McOptions' value (differ: {differ})")
for attr, value, named in (("growth", "bogus", "bogus"), ("tolerance", -1.0, "tolerance"),
                           ("finishOverlap", -1.0, "finish_overlap"), ("finish", "cg", "'cg'"),
                           ("forceTolerance", 0.0, "force_tolerance"),
                           ("stepsPerIteration", 0, "stepsPerIteration")):
    O = t.reset()
    O.bodies.append(pe.body([0.1] * 6, (0, 0, 0)))
    O.engines = [wrapper.PolyEllipsoidMC(**{attr: value})]
    try:  # O.step(): the error surfaces here (O.run's wait() can miss it on a loaded machine)
        O.step()
        t.check(False, f"{attr} = {value!r} refused")
    except (RuntimeError, ValueError) as e:
        t.check(named in str(e), f"{attr} = {value!r} refused by name: {e}")

# One body in a periodic cell cannot jam (it never meets its own image): the Fire finish
# compresses the cell down to the body's diameter, then refuses by name.
O = t.reset()
O.periodic = True
O.cell.setBox(3, 3, 3)
O.bodies.append(pe.body([0.5] * 6, (1.5, 1.5, 1.5)))
O.engines = [wrapper.PolyEllipsoidMC(stepsPerIteration=50)]
try:
    for _ in range(100):
        O.step()
    t.check(False, "one body in a periodic cell refused")
except (RuntimeError, ValueError) as e:
    t.check("cannot jam 1 particles" in str(e), f"one body in a periodic cell refused by name: {e}")
t.finish()
