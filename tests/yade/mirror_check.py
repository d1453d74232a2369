# SPDX-License-Identifier: MIT
"""In-YADE checks of the O.bodies mirror of polyell's DEM engine driven by a PyRunner:
yade -n -x tests/yade/mirror_check.py dem (the Monte Carlo relaxation is the PolyEllipsoidMC
GlobalEngine: tests/yade/plugin_mc.py)

- after a run, every body's pos/ori equals the engine's centroid/orientation (x shape->body);
- mass and inertia are density x the exact volume / principal moments;
- O.time equals the engine's time, O.iter the number of calls;
- a body the user moves between runs is pushed to the engine;
- a deleted body stops the next run with a message naming it; rebuild() drops it;
- the scene survives O.save / O.load with its polyell tags.
Prints "MIRROR OK" and exits 0 on success; an AssertionError exits 1.
"""
import json
import os
import sys
import tempfile

import numpy as np
from yade import wrapper

import polyell
import polyell.yade as pe
from polyell.yade_bridge import frames
from polyell.yade_bridge.bodies import Mirror

O = wrapper.Omega()
kind = "dem"
a = polyell.assembly("half-dome", 8, 5)
drv = pe.deposition(a, seed=5, substeps=50, sync_period=3, quiet=True, max_steps=3000)
m = drv.mirror

# 1. An O.run(N) that stops mid-way syncs at its last iteration.
O.run(4, True)
pos, ori, vel, ang = drv.adapter.state()
got_pos, got_ori, got_vel, got_ang, body_ori = m.read()
assert np.array_equal(got_pos, pos), np.abs(got_pos - pos).max()
assert np.allclose(np.abs(np.einsum("ij,ij->i", got_ori, ori)), 1.0, atol=1e-12, rtol=0)
if vel is not None:
    assert np.array_equal(got_vel, vel) and np.array_equal(got_ang, ang)
t_engine = float(drv.adapter.scene.time)
assert abs(O.time - t_engine) <= 1e-9 * max(1.0, abs(t_engine)), (O.time, t_engine)
assert O.iter == 4, O.iter

# 2. Mass and inertia.
for k, i in enumerate(m.body_ids):
    b = O.bodies[int(i)]
    s = polyell.PolyEllipsoid(a[k])
    assert abs(b.state.mass - 2650.0 * s.volume) < 1e-9 * b.state.mass
    inertia = np.array(b.state.inertia) / 2650.0
    assert np.allclose(np.sort(inertia), np.sort(s.principal_moments), rtol=1e-6), (inertia, s.principal_moments)
    assert not b.dynamic

# 3. A moved body is pushed to the engine.
k = 2
b = O.bodies[int(m.body_ids[k])]
target = np.array(b.state.pos) + np.array([0.0, 0.0, 0.05])
b.state.pos = frames.to_vector3(target)
before = drv.edits_pushed
O.step()
assert drv.edits_pushed == before + 1, drv.edits_pushed

# 4. A deleted body is refused with its id, then rebuild() drops it.
victim = int(m.body_ids[5])
O.bodies.erase(victim)
try:
    pe.run(1)
    raise AssertionError("a deleted body was silently ignored")
except Exception as e:  # noqa: BLE001
    assert f"body {victim}" in str(e) and "deleted" in str(e), str(e)
assert pe.rebuild() == [5] and m.n == 7
pe.run(2)
assert drv.adapter.state()[0].shape == (7, 3)

# 5. Run to the end.
reason = pe.run()
assert reason in ("rest", "step_cap"), reason

# 6. O.save / O.load keep the mapping.
path = os.path.join(tempfile.mkdtemp(), "scene.yade.gz")
O.save(path)
O.reset()
O.load(path)
tags = json.loads(O.tags["polyell"])
assert len(tags["body_ids"]) == 7 and tags["kind"] == kind
m2, _ = Mirror.from_tags()
assert np.allclose(m2.read()[0], drv.adapter.state()[0])
# A loaded scene runs on: the PyRunner reattaches the engine from the bodies and O.tags.
from polyell.yade_bridge import driver  # noqa: E402

driver.set_current(None)
O.run(2, True)
assert driver.current().mirror.n == 7 and driver.current() is not drv
print("MIRROR OK", kind, flush=True)
sys.exit(0)
