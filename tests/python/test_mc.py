# SPDX-License-Identifier: MIT
"""Monte Carlo overlap relaxation (He et al. 1999, extended): Python API contract."""
import math

import numpy as np
import pytest

import polyell
from polyell import _core

MonteCarloPacking = _core.MonteCarloPacking


def test_two_spheres_separate_in_one_step_with_pair_weight():
    mc = MonteCarloPacking(
        np.ones((2, 6)) * [[1.0], [2.0]],
        positions=[[10, 10, 10], [12.0, 10.5, 10]],
        orientations=[[1, 0, 0, 0], [1, 0, 0, 0]],
        box_size=40.0,
        growth="none",
        finish="least-squares",  # converged below the tolerance (the Fire default would jam them)
    )
    before = mc.positions.copy()
    assert mc.step() == 1
    gap = np.linalg.norm(mc.positions[0] - mc.positions[1]) - 3.0
    assert abs(gap) < 1e-12
    moved = np.linalg.norm(mc.positions - before, axis=1)
    assert moved[0] / moved[1] == pytest.approx(8.0)  # m_j / m_i
    assert mc.step() == 1 and mc.converged
    assert mc.mean_relative_overlap < 1e-12


def test_monodisperse_spheres_reach_random_close_packing():
    mc = MonteCarloPacking(np.ones((400, 6)), seed=3)
    assert mc.packing_fraction == pytest.approx(0.86)
    assert mc.run(max_steps=3000)
    assert mc.converged and mc.mean_relative_overlap < 1e-4
    assert 0.60 < mc.packing_fraction < 0.66
    h = mc.overlap_history
    assert h.shape == (mc.steps,) and h[-1] < 1e-4 and np.all(np.isfinite(h))
    assert mc.positions.shape == (400, 3) and mc.orientations.shape == (400, 4)
    assert np.all(mc.positions >= mc.box_lo) and np.all(mc.positions < mc.box_lo + mc.box_size)
    c = mc.contacts(gap_tolerance=0.01)
    assert set(c) == {"i", "j", "point", "normal", "depth"}
    assert np.all(c["i"] < c["j"]) and np.all(c["depth"] > -0.01)
    assert mc.coordination_number(gap_tolerance=0.01) == pytest.approx(2 * len(c["i"]) / 400)


def test_fire_finish_does_not_take_a_dilute_minimum_for_jamming():
    # 300 carrots placed at phi0 = 0.5: the descent leaves two overlapping pairs among free
    # particles. An rms net move over all particles (diluted by the free ones) took that
    # for a jammed minimum ("converged" at phi 0.50, Z 3.4); over the touching particles it
    # is not one, and the finish compresses the packing until it jams (the default's phi
    # ~0.715, Z without rattlers ~9.5 for these carrots).
    axes = polyell.assembly("carrot", 300, seed=5)
    mc = MonteCarloPacking(axes, seed=5, phi0=0.5, threads=1)
    assert mc.run(max_steps=30000)
    assert mc.packing_fraction > 0.69
    assert mc.overlap_count > 3 * 300


def test_rotation_lowers_overlap_faster_than_translation():
    axes = np.tile([1.0, 1.0, 0.5, 0.5, 0.5, 0.5], (300, 1))
    runs = {}
    for rotation in (True, False):
        mc = MonteCarloPacking(axes, seed=5, phi0=0.68, growth="none", rotation=rotation)
        mc.step(60)
        runs[rotation] = mc.mean_relative_overlap
    assert runs[True] < 0.5 * runs[False]


def test_same_seed_same_packing_bitwise():
    axes = polyell.assembly("carrot", 300, seed=2)
    a = MonteCarloPacking(axes, seed=8, threads=1)
    b = MonteCarloPacking(axes, seed=8, threads=2)
    a.step(30)
    b.step(30)
    assert np.array_equal(a.positions, b.positions)
    assert np.array_equal(a.orientations, b.orientations)
    assert np.array_equal(a.overlap_history, b.overlap_history)
    c = MonteCarloPacking(axes, seed=9)
    assert not np.array_equal(a.positions, c.positions)


def test_overlap_never_nan_at_aspect_10_and_size_ratio_12_5():
    needle = np.array([1.0, 1.0, 0.1, 0.1, 0.1, 0.1])
    rows = [needle * (2.5 if k % 10 == 0 else 0.2) for k in range(300)]
    rows += [np.ones(6) * 2.5] * 10
    mc = MonteCarloPacking(np.array(rows), seed=1)
    mc.run(max_steps=100)
    assert np.all(np.isfinite(mc.overlap_history))
    assert np.all(np.isfinite(mc.positions))


def test_walls_callback_and_properties():
    axes = polyell.assembly("oblate", 200, seed=4)
    seen = []
    mc = MonteCarloPacking(axes, seed=1, boundary="walls")
    converged = mc.run(max_steps=5, callback=lambda m: seen.append(m.steps))
    assert not converged and seen == [1, 2, 3, 4, 5]
    mc.run(max_steps=100, callback=lambda m: m.steps < 8)  # False stops
    assert mc.steps == 8
    assert mc.n == 200 and mc.semi_axes.shape == (200, 6)
    np.testing.assert_allclose(mc.semi_axes, axes)
    assert mc.box_size.shape == (3,) and mc.box_lo.shape == (3,)
    assert math.isclose(mc.packing_fraction, axes_volume(axes) / np.prod(mc.box_size))


def axes_volume(axes):
    s = axes[:, 0::2] + axes[:, 1::2]
    return float(np.sum(math.pi / 6 * s[:, 0] * s[:, 1] * s[:, 2]))


@pytest.mark.parametrize(
    "kwargs, word",
    [
        ({"phi0": 0.0}, "phi0"),
        ({"phi0": 1.0}, "phi0"),
        ({"tolerance": 0.0}, "tolerance"),
        ({"boundary": "box"}, "'box'"),
        ({"weight": "mass"}, "'mass'"),
        ({"combine": "max"}, "'max'"),
        ({"update": "async"}, "'async'"),
        ({"growth": "exp"}, "'exp'"),
        ({"growth_rate": -1.0}, "growth_rate"),
        ({"relaxation": 3.0}, "relaxation"),
    ],
)
def test_bad_parameters_raise_value_error(kwargs, word):
    with pytest.raises(ValueError, match=word):
        MonteCarloPacking(np.ones((50, 6)), **kwargs)


def test_empty_assembly_raises():
    with pytest.raises(ValueError, match="empty"):
        MonteCarloPacking(np.zeros((0, 6)))
