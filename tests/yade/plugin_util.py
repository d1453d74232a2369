# SPDX-License-Identifier: MIT
"""Helpers of the headless YADE tests of polyell's plugin (tests/yade/plugin_*.py).

Each test script runs under `yade -n -x`, records failed checks and exits 1 if there was one
(ctest reads the exit status)."""
import math
import sys

FAILURES = []
E, NU, RHO, MU = 1e8, 0.25, 2650.0, 0.5
G = 9.81


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what, flush=True)
    if not ok:
        FAILURES.append(what)


def close(value, expected, rel, what):
    check(abs(value - expected) <= rel * abs(expected), f"{what}: {value:.10g} vs {expected:.10g} (rel tol {rel:g})")


def finish():
    print(f"{len(FAILURES)} failed" if FAILURES else "all passed", flush=True)
    sys.exit(1 if FAILURES else 0)


def reset(young=E, poisson=NU, density=RHO, friction=MU):
    """An empty scene with one FrictMat (also used by the walls)."""
    from yade import wrapper

    O = wrapper.Omega()
    O.reset()
    O.materials.append(wrapper.FrictMat(young=young, poisson=poisson, density=density,
                                        frictionAngle=math.atan(friction)))
    return O


def effective_young(young=E, poisson=NU):
    """E* of two bodies of one material (polyell's and YADE's rule agree)."""
    return young / (2 * (1 - poisson ** 2))


def hertz_overlap(force, radius, young=E, poisson=NU):
    """Overlap d of Hertz's F = 4/3 E* sqrt(R) d^(3/2)."""
    return (3 * force / (4 * effective_young(young, poisson) * math.sqrt(radius))) ** (2 / 3)


def hertz_force(overlap, radius, young=E, poisson=NU):
    return 4 / 3 * effective_young(young, poisson) * math.sqrt(radius) * overlap ** 1.5
