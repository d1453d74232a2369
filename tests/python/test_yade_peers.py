# SPDX-License-Identifier: MIT
"""bench/peers/yade_shapes.py (issue 7: YADE's Polyhedra and LevelSet against polyell) on a tiny
config: every method reports finite errors, and the Polyhedra peer gets more accurate with more
hull vertices (a check that fails if the hulls, the frames or the read-back are wrong).
Skipped when yade is not installed; about 20-30 s."""
import json
import math
import os
import shutil
import subprocess

import pytest

from polyell import io

YADE = shutil.which("yade")
# ctest says whether the build has polyell's YADE plugin (the scripts' bodies are its
# PolyEllipsoid); cmake printed why when it skipped it.
pytestmark = [pytest.mark.skipif(YADE is None, reason="yade is not installed"),
              pytest.mark.skipif(os.environ.get("POLYELL_YADE_PLUGIN") == "OFF",
                                 reason="polyell's YADE plugin is not built (see cmake's output)")]

SOURCE = os.environ.get("POLYELL_SOURCE_DIR") or os.path.dirname(os.path.dirname(
    os.path.dirname(os.path.abspath(__file__))))
SCRIPT = os.path.join(SOURCE, "bench", "peers", "yade_shapes.py")
TINY = {"pairs": 2, "poly_n": [20, 150], "ls_cells": [2, 4], "cost_poly_n": [20], "cost_n": 12,
        "cost_steps": 20, "cost_budget_s": 1.0, "settle_steps": 30000}


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    out = tmp_path_factory.mktemp("yade_shapes") / "out.json"
    env = dict(os.environ, OMP_NUM_THREADS="1")
    here = os.path.dirname(os.path.dirname(os.path.abspath(io.__file__)))  # polyell's parent folder
    env["PYTHONPATH"] = os.pathsep.join(p for p in (here, env.get("PYTHONPATH")) if p)
    proc = subprocess.run([YADE, "-n", "-j", "1", "-x", SCRIPT, str(out), "--quick", "--config", json.dumps(TINY)],
                          capture_output=True, text=True, timeout=120, env=env, stdin=subprocess.DEVNULL)
    assert proc.returncode == 0 and out.exists(), f"rc={proc.returncode}\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    with open(out) as f:
        return json.load(f)


def _acc(result, method):
    rows = [r for r in result["accuracy"] if r["method"] == method]
    assert rows, f"no accuracy rows for {method}"
    return sorted(rows, key=lambda r: r["param"])


def test_every_method_has_finite_errors(result):
    assert result["config"]["pairs"] == 2
    for method in ("polyell", "yade Polyhedra", "yade Polyhedra (volume-matched)", "yade LevelSet"):
        for r in _acc(result, method):
            assert r["pairs"] == 8  # 2 pairs x 4 shapes
            assert 0.0 <= r["miss_fraction"] <= 1.0
            assert math.isfinite(r["mean_depth_error_with_misses"]), r
        finest = _acc(result, method)[-1]
        for key in ("mean_depth_error", "max_depth_error", "mean_normal_error_deg", "max_normal_error_deg"):
            assert math.isfinite(finest[key]) and finest[key] >= 0, (method, key, finest)
    polyell_row = _acc(result, "polyell")[0]
    assert polyell_row["max_depth_error"] < 1e-8  # the exact kernel against itself, tighter tolerance
    lo, hi = polyell_row["depth_over_radius_range"]
    assert 0.005 < lo <= hi < 0.08  # the pairs overlap by about 1-5 % of R


def test_polyhedra_accuracy_improves_with_resolution(result):
    # YADE's Polyhedra contact misses vary from run to run on the same input (seen with
    # YADE 2023.02a), so the checks use margins that this spread does not reach: ~0.15 R at
    # N = 20 against ~0.03 R at N = 150 for the volume-matched hulls.
    rows = _acc(result, "yade Polyhedra (volume-matched)")
    coarse, fine = rows[0], rows[-1]
    assert fine["param"] > coarse["param"]
    assert fine["mean_depth_error"] < coarse["mean_depth_error"], (coarse, fine)
    assert fine["mean_normal_error_deg"] < coarse["mean_normal_error_deg"] + 5.0, (coarse, fine)
    # Inscribed (raw) hulls: more vertices, fewer pairs whose hulls are geometrically apart
    # (computed from the hulls themselves, deterministic).
    raw = _acc(result, "yade Polyhedra")
    assert raw[-1]["hulls_apart_fraction"] < raw[0]["hulls_apart_fraction"], raw


def test_cost_rows(result):
    cost = result.get("cost", [])
    assert cost, result.get("cost_error")
    engines = {r["engine"] for r in cost if "us_per_particle_step" in r}
    assert {"yade spheres", "polyell", "yade LevelSet", "yade Polyhedra (volume-matched)"} <= engines, cost
    for r in cost:
        if "us_per_particle_step" in r:
            assert r["steps"] > 0 and math.isfinite(r["us_per_particle_step"]) and r["us_per_particle_step"] > 0
