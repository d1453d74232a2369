# SPDX-License-Identifier: MIT
"""A rocking prolate in YADE's loop: YADE's Hertz-Mindlin (stiffness fixed at first contact)
against polyell's (stiffness following the local curvature), run as

    yade -n -x bench/peers/yade_rolling.py OUT.json

A prolate (semi-axes a = 0.3 m, b = 0.1 m) at rest on its side on a Wall is set rocking about a
short horizontal axis: the contact point travels from the equator (Gaussian radius a) towards a
tip (radius b^2/a). Every step the contact's normal stiffness is compared with Hertz's for the
current overlap and the current Gaussian radius, k_n = dF/dd = 2 E* sqrt(R d) (the normal force
also holds the dashpot). OUT.json (atomic): per law the largest and mean |k_n / k_Hertz - 1|
while rocking, the largest tilt, the contact's radius range, and the time for the rocking to
decay below 1 degree.
"""
import json
import math
import sys

import numpy as np

import polyell
import polyell.yade as pe
from polyell.io import atomic_write
from yade import utils, wrapper
from yade.minieigenHP import Vector3

E, NU, RHO = 1e8, 0.25, 2650.0
A, B = 0.3, 0.1


def run(law):
    O = wrapper.Omega()
    O.reset()
    O.materials.append(wrapper.FrictMat(young=E, poisson=NU, density=RHO, frictionAngle=math.atan(0.5)))
    O.bodies.append(utils.wall(0, axis=2, sense=1))
    O.bodies.append(pe.body([A, A, B, B, B, B], (0, 0, B * 0.999)))
    p = O.bodies[-1]
    O.engines = pe.engines(gravity=(0, 0, -9.81), law=law, damping=0.0, restitution=0.5)
    O.dt = pe.time_step(0.1)
    O.run(20000, True)  # settle on its side
    # About y: the long (x) axis tips. YADE integrates an aspherical body's angular momentum.
    omega = Vector3(0, 8.0, 0)
    local = p.state.ori.conjugate() * omega
    p.state.angVel = omega
    p.state.angMom = p.state.ori * Vector3(*(p.state.inertia[k] * local[k] for k in range(3)))
    estar = E / (2 * (1 - NU * NU))
    errors, radii, tilts = [], [], []
    decay = None
    for k in range(int(8.0 / O.dt)):
        O.step()
        _, q = pe.centroid_pose(p)
        tilt = math.degrees(math.asin(min(1.0, abs(polyell.io.quat_to_matrix(q)[2, 0]))))
        tilts.append(tilt)
        real = [i for i in O.interactions if i.isReal]
        if not real:
            continue
        i = real[0]
        d, r = i.geom.penetrationDepth, i.geom.refR2
        errors.append(abs(i.phys.kn / (2.0 * estar * math.sqrt(r * d)) - 1))
        radii.append(r)
        if decay is None and k * O.dt > 0.2 and max(tilts[-int(0.2 / O.dt):]) < 1.0:
            decay = k * O.dt
    return {"law": law, "max_stiffness_error": float(np.max(errors)), "mean_stiffness_error": float(np.mean(errors)),
            "max_tilt_deg": float(np.max(tilts)), "radius_min": float(np.min(radii)), "radius_max": float(np.max(radii)),
            "decay_below_1deg_s": decay, "dt": O.dt}


rows = [run("polyell"), run("yade")]
for r in rows:
    print(json.dumps(r), flush=True)
with atomic_write(sys.argv[1]) as f:
    json.dump({"rows": rows}, f, indent=1)
