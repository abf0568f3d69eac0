"""The analysis entry points and sweeps: errors, bounds, and the same numbers on any
number of threads."""

import math

import numpy as np
import pytest

import arching

SMALL = arching.Params(half_width=6, noise=0.1, alpha=0.6)


def assert_same(estimate, value, std_error):
    """The same numbers, bit for bit (NaN, the error of a chain with no cycle, included)."""
    np.testing.assert_array_equal([estimate.value, estimate.std_error], [value, std_error])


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


# The small system of the crate's own alpha_c examples: a search of a few milliseconds.
QUICK = arching.Params(half_width=5, noise=0.1)


def test_alpha_c_meets_its_target_with_a_reliable_error():
    found = arching.alpha_c(QUICK, target_error=0.02, seed=7)
    assert found.target_met and found.reliable and found.reliability == "reliable"
    assert 0.0 < found.value < 1.0 and 0.0 < found.std_error <= 0.02
    assert found.steps > 0 and found.rounds >= 0 and found.elapsed > 0.0
    assert found.estimate.value == found.value and found.estimate.std_error == found.std_error
    n = found.alphas.shape[0]
    assert n >= 2
    for name in ["alphas", "stick_fractions", "errors", "stage", "chain_steps"]:
        assert getattr(found, name).shape == (n,), name
    assert found.alphas.dtype == np.float64 and found.chain_steps.dtype == np.uint64
    assert np.all(np.diff(found.alphas) >= 0)
    assert set(found.stage) <= {"bracket", "refine"} and "bracket" in set(found.stage)
    # Every chain step is counted once, in one stage or the other.
    assert int(found.chain_steps.sum()) == found.steps
    assert (found.stage == "refine").any() == (found.rounds > 0)
    assert "alpha_c = " in str(found) and "CriticalPoint(value=" in repr(found)


def test_alpha_c_same_seed_same_numbers_other_seed_others():
    a = arching.alpha_c(QUICK, target_error=0.02, seed=3)
    b = arching.alpha_c(QUICK, target_error=0.02, seed=3)
    c = arching.alpha_c(QUICK, target_error=0.02, seed=4)
    for name in ["value", "std_error", "reliable", "target_met", "steps", "rounds"]:
        assert getattr(a, name) == getattr(b, name), name
    for name in ["alphas", "stick_fractions", "errors", "stage", "chain_steps"]:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert (a.value, a.std_error) != (c.value, c.std_error)
    # The default seed is 0.
    assert arching.alpha_c(QUICK, target_error=0.02).value == arching.alpha_c(
        QUICK, target_error=0.02, seed=0
    ).value


def test_alpha_c_points_are_the_crates_chains_with_the_crates_seeds():
    # The bracket stage's first round: probes at the ends of [0, 1] and at j / 5, chain
    # j seeded by point_seed(point_seed(seed, 0), j), 2000 steps each here (a quarter
    # of max(8000, 80 / p)), as the Rust search runs them.
    law = arching.BetaQ(2.0, 2.0)
    found = arching.alpha_c(QUICK, target_error=0.02, seed=5, law=law)
    bracket = found.stage == "bracket"
    alphas, values, errors = (x[bracket] for x in (found.alphas, found.stick_fractions, found.errors))
    stage_seed = arching.point_seed(5, 0)
    for j, alpha in enumerate([0.0, 0.2, 0.4, 0.6, 0.8, 1.0]):
        i = int(np.argmin(np.abs(alphas - alpha)))
        assert abs(alphas[i] - alpha) < 1e-12
        mine = arching.stick_fraction(
            QUICK.replace(alpha=float(alphas[i])), seed=arching.point_seed(stage_seed, j),
            steps=2000, burn_in=0, batch=1, law=law,
        )
        assert_same(mine, values[i], errors[i])


def test_alpha_c_honours_the_q_law_and_the_wall_rule():
    uniform = arching.alpha_c(QUICK, target_error=0.01, seed=2)
    explicit = arching.alpha_c(
        QUICK, target_error=0.01, seed=2, law=arching.UniformQ(), wall=arching.AnchoringWall()
    )
    assert (explicit.value, explicit.std_error) == (uniform.value, uniform.std_error)
    beta = arching.alpha_c(QUICK, target_error=0.01, seed=2, law=arching.BetaQ(2.0, 2.0))
    assert beta.target_met and 0.0 < beta.value < 1.0
    assert beta.value != uniform.value
    # A friction wall ignores alpha: pi_J never crosses 1/2, and the search says so (it
    # would return a number if the wall were not used).
    with pytest.raises(ValueError, match="alpha_c bracket: 0 usable alphas where pi_J"):
        arching.alpha_c(QUICK, target_error=0.01, wall=arching.FrictionWall(0.3))
    with pytest.raises(TypeError, match="law must be"):
        arching.alpha_c(QUICK, law="uniform")
    with pytest.raises(TypeError, match="wall must be"):
        arching.alpha_c(QUICK, wall=0.3)


def test_alpha_c_time_budget():
    # The bracket stage and the first refine round always run; a budget of 1 ms stops
    # the search there, before a target it cannot reach.
    short = arching.alpha_c(QUICK, target_error=1e-4, time_budget=0.001, seed=1)
    assert not short.target_met and short.rounds == 1
    assert np.isfinite(short.value) and short.steps == int(short.chain_steps.sum())
    # A generous budget changes nothing where the target is met well within it.
    met = arching.alpha_c(QUICK, target_error=0.02, seed=1)
    roomy = arching.alpha_c(QUICK, target_error=0.02, seed=1, time_budget=600.0)
    assert (roomy.value, roomy.std_error, roomy.steps) == (met.value, met.std_error, met.steps)
    with pytest.raises(ValueError, match="time budget in microseconds = 500 is out of range"):
        arching.alpha_c(QUICK, time_budget=0.0005)
    for bad in [-1.0, float("nan"), float("inf")]:
        with pytest.raises(ValueError, match="time budget = .* is out of range"):
            arching.alpha_c(QUICK, time_budget=bad)


@pytest.mark.parametrize(
    "kw, message",
    [
        (dict(target_error=0.0), "target error of alpha_c = 0 is out of range: allowed finite > 0"),
        (dict(target_error=float("nan")), "target error of alpha_c = NaN is out of range"),
        (dict(bracket=(0.6, 0.4)), "lower end of the alpha_c bracket = 0.6 is out of range"),
        (dict(bracket=(0.2, 1.5)), "upper end of the alpha_c bracket = 1.5 is out of range"),
        (dict(points_per_round=1), "alpha_c points per round = 1 is out of range: allowed >= 2"),
        (dict(max_rounds=0), "alpha_c refine rounds = 0 is out of range: allowed >= 1"),
        (dict(stepping="fast"), 'stepping = "fast" is out of range'),
    ],
)
def test_alpha_c_invalid_settings_raise_the_crates_message(kw, message):
    with pytest.raises(ValueError, match=message):
        arching.alpha_c(QUICK, **kw)
    with pytest.raises(ValueError, match=message):
        arching.alpha_c_sweep([QUICK], **kw)


def test_alpha_c_has_no_former_knobs():
    for old in ["steps", "lower", "upper", "rounds", "tolerance", "min_half_width"]:
        with pytest.raises(TypeError, match=old):
            arching.alpha_c(QUICK, **{old: 1})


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
        assert_same(single, values[j], errors[j])
    v, e = arching.p_s_sweep(POINTS[:2], seed=8, samples=300)
    assert arching.p_s(POINTS[1], seed=arching.point_seed(8, 1), samples=300).value == v[1]


def test_alpha_c_sweep_is_alpha_c_at_each_point():
    kw = dict(target_error=0.02, law=arching.BetaQ(2.0, 3.0), bracket=(0.2, 1.0))
    pts = [QUICK, QUICK.replace(noise=0.2)]
    values, errors = arching.alpha_c_sweep(pts, seed=4, threads=2, **kw)
    assert values.dtype == errors.dtype == np.float64 and values.shape == (2,)
    for j, p in enumerate(pts):
        single = arching.alpha_c(p, seed=arching.point_seed(4, j), **kw)
        assert_same(single, values[j], errors[j])
    one = arching.alpha_c_sweep(pts, seed=4, threads=1, **kw)
    np.testing.assert_array_equal(one[0], values)
    np.testing.assert_array_equal(one[1], errors)


def test_threads_setting():
    assert arching.threads() >= 1
    with pytest.raises(ValueError, match="threads = 0 is out of range"):
        arching.p_s_sweep(POINTS, seed=1, samples=10, threads=0)
