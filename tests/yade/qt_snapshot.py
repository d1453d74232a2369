# SPDX-License-Identifier: MIT
"""A PNG of YADE's 3D view from a `yade -x` script (tests/yade/*snapshot.py).

The view draws only from Qt's event loop, which a yade -x script blocks: the loop is pumped here
while QGLViewer writes its snapshot (a JPEG), which is then converted to PNG."""
import os
import sys
import time


def save_png(view, out, seconds=20.0):
    """The QImage of `view` saved as the PNG `out`; exits 3 (no snapshot) or 4 (no PNG)."""
    from PyQt5.QtGui import QImage  # noqa: PLC0415  (PyQt5 comes with YADE's Qt GUI)
    from PyQt5.QtWidgets import QApplication  # noqa: PLC0415

    app = QApplication.instance()
    raw = out + ".jpg"
    asked = False
    t0 = time.time()
    while time.time() - t0 < seconds:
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
    return img
