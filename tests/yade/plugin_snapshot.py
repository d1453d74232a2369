# SPDX-License-Identifier: MIT
"""Gl1_PolyEllipsoid in YADE's 3D view: the five shapes drawn with their true octant surfaces.

    xvfb-run -a -s "-screen 0 1024x768x24" yade -x tests/yade/plugin_snapshot.py OUT.png

A sphere, prolate, oblate, carrot and half-dome in a row, each with its own colour, seen from
the side in the 3D view and saved as PNG (qt_snapshot.py). Exit 0 when there are five
silhouettes, each of its shape's colour and with its true width / height on screen (seen from
the side: (x+ + x-) / (z+ + z-), 1 for the sphere to 2.5 for the prolate).
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(sys.argv[0])))
import qt_snapshot  # noqa: E402  (tests/yade/qt_snapshot.py)

import polyell.yade as pe
from yade import qt, wrapper
from yade.minieigenHP import Vector3

out = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else "shapes.png")
O = wrapper.Omega()
O.materials.append(wrapper.FrictMat(young=1e8, poisson=0.25, density=2650))
shapes = [("sphere", [0.5] * 6, (1.0, 0.1, 0.1)),
          ("prolate", [1.0, 1.0, 0.4, 0.4, 0.4, 0.4], (0.1, 1.0, 0.1)),
          ("oblate", [0.7, 0.7, 0.7, 0.7, 0.3, 0.3], (0.1, 0.1, 1.0)),
          ("carrot", [1.1, 0.4, 0.4, 0.4, 0.4, 0.4], (1.0, 1.0, 0.1)),
          ("half-dome", [0.6, 0.6, 0.6, 0.6, 0.6, 0.2], (1.0, 0.1, 1.0))]
x = 0.0
for name, a, color in shapes:
    b = pe.body(a, (x, 0.0, 0.0), color=color)
    O.bodies.append(b)
    x += 2.4

wrapper.Gl1_PolyEllipsoid.quality = 16
view = qt.View()
view.viewDir = Vector3(0, 1, 0)  # looking along +y: x to the right, z up
view.upVector = Vector3(0, 0, 1)
view.showEntireScene()
img = qt_snapshot.save_png(view, out)


def channels(p):
    return (p >> 16) & 255, (p >> 8) & 255, p & 255


# Silhouettes: pixels off the grey background in the band the row of particles occupies (the
# axes sit in the top-left corner, the clock bottom-left), grouped into runs of columns.
background = channels(img.pixel(img.width() // 2, 5))
top, bottom = img.height() // 5, img.height() * 4 // 5
cols = {}
for y in range(top, bottom):
    for x in range(img.width()):
        c = channels(img.pixel(x, y))
        if max(abs(u - v) for u, v in zip(c, background)) > 40:
            cols.setdefault(x, []).append((y, c))
clusters, run = [], []
for x in range(img.width() + 1):
    if x in cols:
        run.append(x)
    elif run:
        clusters.append(run)
        run = []
failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what, flush=True)
    if not ok:
        failures.append(what)


check(len(clusters) == len(shapes), f"{len(clusters)} silhouettes for {len(shapes)} particles")
if len(clusters) == len(shapes):
    for (name, a, color), run in zip(shapes, clusters):
        ys = [y for x in run for y, _ in cols[x]]
        rgb = [sum(c[k] for x in run for _, c in cols[x]) / len(ys) for k in range(3)]
        width, height = len(run), max(ys) - min(ys) + 1
        expected = (a[0] + a[1]) / (a[4] + a[5])  # x extent / z extent
        hot = [k for k in range(3) if color[k] > 0.5]
        cold = [k for k in range(3) if color[k] < 0.5]
        check(min(rgb[k] for k in hot) > 1.5 * max(rgb[k] for k in cold),
              f"{name}: its colour ({[round(v) for v in rgb]})")
        check(abs(width / height / expected - 1) < 0.15,
              f"{name}: width / height {width}/{height} = {width / height:.2f}, true {expected:.2f}")
print(f"snapshot {out}: {img.width()}x{img.height()}", flush=True)
sys.exit(1 if failures else 0)
