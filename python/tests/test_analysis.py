"""The analysis entry points and sweeps: errors, bounds, and the same numbers on any
number of threads."""

import math

import numpy as np
import pytest

import arching

SMALL = arching.Params(half_width=6, noise=0.1, alpha=0.6)


def test_stick_fraction_and_its_error():
    value, err = arching.stick_fraction(SMALL, seed=1, steps=20_000, batch=1000)
    assert 0 < value < 1 and 0 < err < 0.05
    again = arching.stick_fraction(SMALL, seed=1, steps=20_000, batch=1000)
    assert (again.value, again.std_error) == (value, err)
    with pytest.raises(ValueError, match="chain steps = 10 is out of range"):
        arching.stick_fraction(SMALL, seed=1, steps=10, batch=1000)


def test_stick_fraction_grows_with_alpha_for_every_wall():
    for wall in [arching.AnchoringWall(), arching.FrictionWall(0.5)]:
        lo = arching.stick_fraction(SMALL.replace(alpha=0.1), seed=2, steps=20_000, batch=1000, wall=wall)
        hi = arching.stick_fraction(SMALL.replace(alpha=0.95), seed=2, steps=20_000, batch=1000, wall=wall)
        assert hi.value >= lo.value


def test_p_s_and_q_s():
    p_s = arching.p_s(SMALL.replace(alpha=0.0), seed=1, samples=2000)
    assert p_s.value > 0.95
    value, err = arching.p_s(SMALL, seed=3, samples=4000)
    assert math.isclose(err, math.sqrt(value * (1 - value) / 4000))
    q = arching.q_s(SMALL, seed=3, samples=2000)
    assert 0 <= q.value <= 1
    # q_s(p = 1) is p_s exactly in law; q_s(p = 0) is 0 exactly.
    assert arching.q_s(SMALL, seed=3, samples=500, noise=0.0).value == 0.0
    with pytest.raises(ValueError, match="samples = 0 is out of range"):
        arching.p_s(SMALL, seed=1, samples=0)
    with pytest.raises(ValueError, match="noise p = 2 is out of range"):
        arching.q_s(SMALL, seed=1, samples=10, noise=2.0)


def test_alpha_c_with_its_error():
    found = arching.alpha_c(
        SMALL, seed=3, steps=5000, lower=0.3, upper=1.0, points_per_round=4, rounds=2,
        tolerance=0.01, min_half_width=0.05,
    )
    assert 0.3 < found.value < 1.0 and found.std_error > 0
    assert found.alphas.shape == found.stick_fractions.shape == found.errors.shape
    assert np.all(np.diff(found.alphas) >= 0)
    assert found.estimate.value == found.value
    with pytest.raises(ValueError, match="points per round = 1 is out of range"):
        arching.alpha_c(SMALL, seed=3, points_per_round=1)


POINTS = [SMALL.replace(alpha=a) for a in np.linspace(0.2, 1.0, 6)]


def test_sweeps_give_the_same_numbers_on_one_thread_and_several():
    one = arching.stick_fraction_sweep(POINTS, seed=5, steps=8000, batch=400, threads=1)
    three = arching.stick_fraction_sweep(POINTS, seed=5, steps=8000, batch=400, threads=3)
    default = arching.stick_fraction_sweep(POINTS, seed=5, steps=8000, batch=400)
    for a, b, c in zip(one, three, default):
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(a, c)
    assert one[0].dtype == np.float64 and one[0].shape == (6,)
    p1 = arching.p_s_sweep(POINTS, seed=5, samples=500, threads=1)
    p2 = arching.p_s_sweep(POINTS, seed=5, samples=500, threads=2)
    np.testing.assert_array_equal(p1[0], p2[0])
    q1 = arching.q_s_sweep(POINTS[-3:], seed=5, samples=300, threads=1)
    q2 = arching.q_s_sweep(POINTS[-3:], seed=5, samples=300, threads=2)
    np.testing.assert_array_equal(q1[0], q2[0])


def test_sweep_point_j_is_the_single_call_with_point_seed():
    values, errors = arching.stick_fraction_sweep(POINTS, seed=5, steps=8000, batch=400)
    for j, p in enumerate(POINTS):
        single = arching.stick_fraction(p, seed=arching.point_seed(5, j), steps=8000, batch=400)
        assert (single.value, single.std_error) == (values[j], errors[j])
    v, e = arching.p_s_sweep(POINTS[:2], seed=8, samples=300)
    assert arching.p_s(POINTS[1], seed=arching.point_seed(8, 1), samples=300).value == v[1]


def test_alpha_c_sweep_is_alpha_c_at_each_point():
    kw = dict(steps=4000, lower=0.3, upper=1.0, points_per_round=4, rounds=1, tolerance=0.05, min_half_width=0.3)
    pts = [SMALL, SMALL.replace(noise=0.2)]
    values, errors = arching.alpha_c_sweep(pts, seed=4, threads=2, **kw)
    for j, p in enumerate(pts):
        single = arching.alpha_c(p, seed=arching.point_seed(4, j), **kw)
        assert (single.value, single.std_error) == (values[j], errors[j])


def test_threads_setting():
    assert arching.threads() >= 1
    with pytest.raises(ValueError, match="threads = 0 is out of range"):
        arching.p_s_sweep(POINTS, seed=1, samples=10, threads=0)
