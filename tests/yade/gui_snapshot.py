# SPDX-License-Identifier: MIT
"""GUI smoke test: a small polyell scene in YADE's 3D view, saved as a PNG.

    xvfb-run -a -s "-screen 0 1024x768x24" yade -x tests/yade/gui_snapshot.py OUT.png [shape] [n]

Builds a Monte Carlo packing in a walled box (PolyEllipsoid bodies drawn by Gl1_PolyEllipsoid, Box walls),
runs it to convergence, opens the 3D view, asks it for a snapshot while pumping the Qt event
loop (the view draws only from the event loop; a yade -x script otherwise blocks it), and
converts QGLViewer's JPEG to PNG. Exit 0 when the PNG exists and particles cover > 5% of it.
"""
import os
import sys
import time

from yade import qt, wrapper

import polyell
import polyell.yade as pe

out = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else "snapshot.png")
shape = sys.argv[2] if len(sys.argv) > 2 else "carrot"
n = int(sys.argv[3]) if len(sys.argv) > 3 else 12

O = wrapper.Omega()
pe.monte_carlo(polyell.assembly(shape, n, 3), seed=3, boundary="walls", quiet=True)
print("stop:", pe.run(), flush=True)

from PyQt5.QtGui import QImage  # noqa: E402  (PyQt5 comes with YADE's Qt GUI)
from PyQt5.QtWidgets import QApplication  # noqa: E402

view = qt.View()
view.showEntireScene()
app = QApplication.instance()
raw = out + ".jpg"
asked = False
t0 = time.time()
while time.time() - t0 < 20:
    app.processEvents()
    time.sleep(0.05)
    if not asked and time.time() - t0 > 1.0:
        view.saveSnapshot(raw)
        asked = True
    if asked and os.path.exists(raw) and os.path.getsize(raw) > 0:
        time.sleep(0.2)
        app.processEvents()
        break
if not os.path.exists(raw):
    print("no snapshot was written", file=sys.stderr)
    sys.exit(3)
img = QImage(raw)
if img.isNull() or not img.save(out, "PNG"):
    print(f"cannot convert {raw} to PNG", file=sys.stderr)
    sys.exit(4)
os.unlink(raw)
# Particles visible: count pixels of the particles' orange (red well above blue); the
# background and the wire walls are grey.
step = 4
samples = [img.pixel(x, y) for x in range(0, img.width(), step) for y in range(0, img.height(), step)]
orange = sum(1 for p in samples if ((p >> 16) & 255) - (p & 255) > 60)
share = orange / len(samples)
print(f"snapshot {out}: {img.width()}x{img.height()}, particles cover {100.0 * share:.1f}%",
      flush=True)
sys.exit(0 if share > 0.05 else 5)
