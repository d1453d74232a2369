# SPDX-License-Identifier: MIT
"""polyell.yade's handles of the GlobalEngines, as a user in the YADE shell meets them.

    yade -n -x tests/yade/plugin_bridge.py

- pe.monte_carlo(...).run() converges; pe.packing_fraction() / pe.coordination_number() of
  O.bodies agree with the engine; after O.save / O.load, pe.current() finds the engine again;
- pe.monte_carlo(..., boundary="walls").run() then pe.settle().run(): the same bodies, relaxed,
  then deposited under gravity in Wall bodies around them;
- pe.deposition(...).run() rests; a body erased mid-run stops pe.run() by name and
  pe.rebuild() goes on without it; the packing has the other bodies.
"""
import os
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(sys.argv[0])))
import numpy as np  # noqa: E402
import plugin_util as t  # noqa: E402

import polyell  # noqa: E402
import polyell.yade as pe  # noqa: E402
from yade import wrapper  # noqa: E402

O = wrapper.Omega()
semi = polyell.assembly("sphere", 200, 4)
r = pe.monte_carlo(semi, seed=4, quiet=True)
t.check(r.run() == "converged" and pe.current() is r, "pe.monte_carlo(...).run() converges")
phi, definition = pe.packing_fraction()
t.close(phi, r.engine.packingFraction, 1e-9, f"pe.packing_fraction() ({definition}) = the engine's")
z, info = pe.coordination_number()
t.check(3 < z < 12, f"pe.coordination_number() of the relaxed packing: {z:.2f}")
path = os.path.join(tempfile.mkdtemp(), "mc.yade.gz")
O.save(path)
O.load(path)
import polyell.yade_bridge.relaxation as rel  # noqa: E402

rel.current = None  # as in a new session
h = pe.current()
t.check(isinstance(h, pe.Relaxation) and len(h.body_ids) == 200 and h.converged,
        "after O.load, pe.current() finds the relaxation in O.engines")

O.reset()
d = pe.deposition(polyell.assembly("sphere", 40, 4), seed=4, quiet=True, young=1e8)
d.run(200)  # still falling
victim = int(d.body_ids[5])
O.bodies.erase(victim)
try:
    pe.run(1000)
    t.check(False, "an erased body stops pe.run()")
except RuntimeError as e:
    t.check(f"body {victim}" in str(e), f"an erased body stops pe.run() by name: {e}")
t.check(pe.rebuild() == [5], "pe.rebuild() drops it")
reason = pe.run()
p = pe.packing()
t.check(reason == "rest" and p.n == 39 and np.all(np.isfinite(p.positions)),
        f"the deposit goes on without it to {reason!r} ({p.n} particles)")
# ---------------------------------------------------------------------- MC, then DEM, one scene
O.reset()
a = polyell.assembly("prolate", 60, 6)
r = pe.monte_carlo(a, seed=6, boundary="walls", quiet=True)
t.check(r.run() == "converged", "walls relaxation converges")
relaxed = r.state()[0]
d = pe.settle(quiet=True, young=1e8)
t.check(list(d.body_ids) == list(r.body_ids) and not O.periodic and np.array_equal(d.state()[0], relaxed),
        "pe.settle(): the same bodies, where the relaxation left them, in Wall bodies around them")
reason = d.run(200000)
final = d.state()[0]
t.check(reason == "rest" and final[:, 2].mean() < relaxed[:, 2].mean(),
        f"... settle under gravity to {reason!r} (mean height {relaxed[:, 2].mean():.3f} -> {final[:, 2].mean():.3f} m)")
t.finish()
