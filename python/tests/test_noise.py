"""Noise rules from Python: the four built-ins (construction, the crate's validation,
repr, equality, pickling), processes with each (dense stepping, checkpoints that resume
bit for bit, redraw_share, what each rule redraws), the uniform rule's stream unchanged,
checkpoints from before noise rules, and the analysis entry points with a rule."""

import copy
import math
import pickle
import re

import numpy as np
import pytest

import arching

SMALL = arching.Params(half_width=8, alpha=0.5, noise=0.05)
# The smallest half-width the default steps sparse at (Rust: Stepping::SPARSE_FROM_HALF_WIDTH);
# low, so that it is quick to build.
BIG = arching.Params(half_width=150, aspect_ratio=0.1, alpha=0.9)
ARRAYS = ["trace_t", "trace_k", "return_times", "slip_heights", "transitions"]

# The rules that are not uniform, with the name the crate's messages give them.
NOISY = [
    (arching.LoadNoise(1.5, 0.01), "load"),
    (arching.LoadNoise(-1.0, 0.02, wall=0.3), "load"),
    (arching.WallNoise(), "walls only"),
    (arching.DepthNoise.linear(SMALL, 0.0, 0.1), "depth"),
]
RULES = [arching.UniformNoise()] + [rule for rule, _ in NOISY]


def assert_same_run(a, b):
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


@pytest.mark.parametrize("rule", RULES, ids=repr)
def test_each_rule_reprs_compares_and_pickles(rule):
    # The repr is the call that builds an equal rule.
    assert eval(repr(rule), vars(arching)) == rule
    assert pickle.loads(pickle.dumps(rule)) == rule
    assert copy.deepcopy(rule) == rule and copy.copy(rule) == rule
    assert rule != arching.UniformQ() and rule != 0.05
    for other in RULES:
        assert (other == rule) == (other is rule), (rule, other)


def test_parameters_are_read_only_properties():
    load = arching.LoadNoise(1.5, 0.01)
    assert (load.gamma, load.floor, load.wall) == (1.5, 0.01, 0.01)
    assert repr(load) == "LoadNoise(1.5, 0.01)"
    walls = arching.LoadNoise(-1.0, 0.02, wall=0.3)
    assert (walls.gamma, walls.floor, walls.wall) == (-1.0, 0.02, 0.3)
    assert repr(walls) == "LoadNoise(-1.0, 0.02, wall=0.3)"
    # Rules that redraw alike are equal (and hash alike): a wall probability equal to
    # the floor is the floor.
    same = arching.LoadNoise(1.5, 0.01, wall=0.01)
    assert same == load and hash(same) == hash(load) and repr(same) == repr(load)
    assert arching.LoadNoise(0.0, 0.1) == arching.LoadNoise(-0.0, 0.1)
    assert hash(arching.LoadNoise(0.0, 0.1)) == hash(arching.LoadNoise(-0.0, 0.1))
    assert load != arching.LoadNoise(1.5, 0.02) and load != walls
    with pytest.raises(AttributeError):
        load.gamma = 2.0
    depth = arching.DepthNoise([0.0, 0.5, 1.0])
    assert depth.profile.dtype == np.float64
    np.testing.assert_array_equal(depth.profile, [0.0, 0.5, 1.0])
    # The property is a copy: writing to it leaves the rule as it was.
    profile = depth.profile
    profile[0] = 0.9
    assert depth.profile[0] == 0.0
    with pytest.raises(AttributeError):
        depth.profile = [0.1]
    assert arching.DepthNoise(np.array([0.0, 0.5, 1.0])) == depth
    assert arching.DepthNoise((0.0, 0.5, 1.0)) == depth
    assert hash(arching.DepthNoise([0.0, 0.5, 1.0])) == hash(depth)
    assert depth != arching.DepthNoise([0.0, 0.5])
    # linear: from the bottom row to the top one, one probability per row.
    linear = arching.DepthNoise.linear(SMALL, 0.02, 0.1)
    assert linear.profile.shape == (SMALL.rows,)
    assert linear.profile[0] == 0.02 and math.isclose(linear.profile[-1], 0.1)
    assert np.all(np.diff(linear.profile) > 0)


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: arching.LoadNoise(float("nan"), 0.1),
         "load noise rule: gamma = NaN is out of range: allowed -64 <= gamma <= 64"),
        (lambda: arching.LoadNoise(65.0, 0.1), "load noise rule: gamma = 65 is out of range"),
        (lambda: arching.LoadNoise(1.0, 1.5),
         "load noise rule: floor p_0 = 1.5 is out of range: allowed 0 <= value <= 1"),
        (lambda: arching.LoadNoise(1.0, float("nan")), "load noise rule: floor p_0 = NaN"),
        (lambda: arching.LoadNoise(1.0, 0.1, wall=-0.5),
         "load noise rule: wall probability = -0.5 is out of range: allowed 0 <= value <= 1"),
        (lambda: arching.DepthNoise([0.1, 1.5]),
         "depth noise rule: p(n = 1) = 1.5 is out of range: allowed 0 <= p(n) <= 1"),
        (lambda: arching.DepthNoise([float("nan")]), "depth noise rule: p(n = 0) = NaN is out of range"),
        (lambda: arching.DepthNoise([]), "depth noise rule: 0 rows in the profile"),
        # 0 at row 0 up to 2 at row H = 16: row 9 is the first above 1.
        (lambda: arching.DepthNoise.linear(SMALL, 0.0, 2.0), "depth noise rule: p(n = 9) = 1.125"),
        (lambda: arching.Process(SMALL, 1, noise=arching.DepthNoise([0.1, 0.2])),
         "depth noise rule: 2 rows in the profile: allowed exactly H + 1 = 17"),
        (lambda: arching.stick_fraction(SMALL, seed=1, steps=4000, batch=100,
                                        noise=arching.DepthNoise([0.1] * 16)),
         "depth noise rule: 16 rows in the profile: allowed exactly H + 1 = 17"),
        (lambda: arching.alpha_c(SMALL, target_error=0.02, noise=arching.DepthNoise([0.1])),
         "depth noise rule: 1 rows in the profile"),
    ],
)
def test_bad_parameters_raise_the_crates_message(make, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        make()


def test_a_rule_of_another_type_is_refused():
    for call in [
        lambda noise: arching.Process(SMALL, 1, noise=noise),
        lambda noise: arching.alpha_c(SMALL, noise=noise),
        lambda noise: arching.alpha_c_sweep([SMALL], noise=noise),
        lambda noise: arching.stick_fraction(SMALL, seed=1, noise=noise),
        lambda noise: arching.stick_fraction_sweep([SMALL], seed=1, noise=noise),
    ]:
        for bad in [0.05, "walls", arching.UniformQ()]:
            with pytest.raises(TypeError, match="noise must be UniformNoise"):
                call(bad)


def test_uniform_noise_is_the_default_bit_for_bit():
    for params, stepping in [(SMALL, "auto"), (SMALL, "sparse"), (SMALL, "dense"), (BIG, "auto")]:
        default = arching.Process(params, 9, stepping=stepping)
        uniform = arching.Process(params, 9, stepping=stepping, noise=arching.UniformNoise())
        assert default.noise == uniform.noise == arching.UniformNoise()
        assert default.stepping == uniform.stepping
        steps = 300 if params is BIG else 4000
        assert_same_run(default.run(steps), uniform.run(steps))
        assert (default.k, default.t) == (uniform.k, uniform.t)
        # The uniform rule redraws the share p exactly.
        assert tuple(uniform.redraw_share) == (params.noise, 0.0)
    assert "noise=UniformNoise()" in repr(arching.Process(SMALL, 1))


@pytest.mark.parametrize("rule, name", NOISY, ids=repr)
def test_a_rule_that_is_not_uniform_steps_densely(rule, name):
    assert arching.Process(SMALL, 1, noise=rule).stepping == "dense"
    # "auto" is dense at any size with such a rule, and takes a drawing then.
    big = arching.DepthNoise.linear(BIG, 0.0, 0.02) if name == "depth" else rule
    process = arching.Process(BIG, 2, noise=big, drawing="lazy")
    assert process.stepping == "dense" and process.drawing == "lazy"
    assert process.run(200).steps == 200
    message = (f"stepping Sparse with the {name} noise rule: allowed Dense only (the rule gives "
               "numbers their own probabilities; only a uniform rule steps sparsely)")
    for params in [SMALL, BIG]:
        given = arching.DepthNoise.linear(params, 0.0, 0.02) if name == "depth" else rule
        with pytest.raises(ValueError, match=re.escape(message)):
            arching.Process(params, 1, noise=given, stepping="sparse")
    # The rule is used: the same seed gives another run than the paper's rule.
    paper = arching.Process(SMALL, 5).run(3000)
    assert not np.array_equal(arching.Process(SMALL, 5, noise=rule).run(3000).trace_k, paper.trace_k)


@pytest.mark.parametrize(
    "rule, law, wall, drawing",
    [(rule, None, None, "eager") for rule in RULES]
    + [
        (arching.LoadNoise(2.0, 0.0, wall=0.1), arching.BetaQ(2.0, 2.0), arching.ReflectingWall(),
         "lazy"),
        (arching.WallNoise(), arching.ConstantQ(0.5), arching.FrictionWall(0.3), "eager"),
        (arching.DepthNoise.linear(SMALL, 0.1, 0.0), arching.BetaQ(0.5, 1.5), arching.PeriodicSides(),
         "lazy"),
    ],
    ids=repr,
)
def test_a_process_with_each_rule_pickles_and_resumes_bit_for_bit(rule, law, wall, drawing):
    process = arching.Process(SMALL, 21, law=law, wall=wall, noise=rule, drawing=drawing)
    assert process.noise == rule and f"noise={rule!r}" in repr(process)
    process.run(1234)
    saved = pickle.dumps(process)
    twin = copy.deepcopy(process)
    # A copy carries what the share has counted so far.
    np.testing.assert_array_equal(tuple(twin.redraw_share), tuple(process.redraw_share))
    reference = process.run(3000)
    back = pickle.loads(saved)
    assert back.noise == rule and back.drawing == drawing
    assert repr(back.law) == repr(process.law) and repr(back.wall) == repr(process.wall)
    again = back.run(3000)
    assert (back.k, back.t) == (process.k, process.t)
    assert_same_run(again, reference)
    assert_same_run(twin.run(3000), reference)
    assert (twin.k, twin.t) == (process.k, process.t)
    np.testing.assert_array_equal(tuple(twin.redraw_share), tuple(process.redraw_share))


def test_wall_noise_redraws_the_share_of_the_wall_numbers_exactly():
    # p a power of two: p summed over the 2(H + 1) wall numbers is exact, so the share
    # is 2(H + 1) p / N to the bit, with N = (2L + 1)(H + 1) + 2(H + 1).
    params = SMALL.replace(noise=0.125)
    process = arching.Process(params, 4, noise=arching.WallNoise())
    assert math.isnan(process.redraw_share.value)  # no stick yet
    run = process.run(2000)
    assert run.sticks > 0
    n = params.grains + 2 * params.rows
    assert tuple(process.redraw_share) == (2 * params.rows * params.noise / n, 0.0)
    # A checkpoint does not carry the count: it starts again after a restore.
    back = pickle.loads(pickle.dumps(process))
    assert math.isnan(back.redraw_share.value)
    back.run(100)
    assert tuple(back.redraw_share) == tuple(process.redraw_share)


def test_the_share_of_the_load_rule_has_an_error_bar():
    process = arching.Process(SMALL, 6, noise=arching.LoadNoise(1.0, 0.01))
    process.run(20_000)
    value, err = process.redraw_share
    assert 0.0 < value < 1.0 and 0.0 < err < 0.1 * value


def sticks_one_at_a_time(process, steps):
    """(field before, field after) for each of ``steps`` steps that stuck."""
    for _ in range(steps):
        before = process.load_field()
        if process.run(1).slips == 0:
            yield before, process.load_field()


@pytest.mark.parametrize(
    "rule, kept",
    [
        # Only the wall numbers move: every q is kept.
        (arching.WallNoise(), lambda before: np.ones_like(before.q, dtype=bool)),
        # p(n) = 0 in the bottom rows: those rows are kept whole.
        (arching.DepthNoise([0.0] * 8 + [0.5] * 9), lambda before: np.arange(SMALL.rows)[:, None] < 8),
        # A floor of 0: the unloaded grains are kept (and the walls, with probability 0).
        (arching.LoadNoise(1.0, 0.0), lambda before: before.loads == 0),
    ],
    ids=repr,
)
def test_each_rule_redraws_what_it_says(rule, kept):
    process = arching.Process(SMALL.replace(alpha=0.9, noise=0.3), 3, noise=rule)
    sticks = moved = walls_moved = 0
    for before, after in sticks_one_at_a_time(process, 400):
        sticks += 1
        keep = np.broadcast_to(kept(before), before.q.shape)
        np.testing.assert_array_equal(after.q[keep], before.q[keep])
        moved += int((after.q != before.q).sum())
        walls_moved += int((after.wall_numbers != before.wall_numbers).sum())
    assert sticks > 50
    assert (moved == 0) == isinstance(rule, arching.WallNoise)
    assert (walls_moved == 0) == isinstance(rule, arching.LoadNoise)


def test_a_checkpoint_from_before_noise_rules_restores_with_the_uniform_rule():
    process = arching.Process(SMALL, 21)
    process.run(1234)
    state = process.__getstate__()
    # The paper's rule is saved as null (what the Rust crate's UniformNoise writes).
    assert state.count(b'"noise":null,') == 1
    old = state.replace(b'"noise":null,', b"")
    back = arching.Process(SMALL, 0, noise=arching.WallNoise())
    back.__setstate__(old)
    assert back.noise == arching.UniformNoise() and back.stepping == "dense"
    assert_same_run(back.run(3000), process.run(3000))
    assert (back.k, back.t) == (process.k, process.t)
    # And a sparse one keeps stepping sparsely.
    sparse = arching.Process(SMALL, 22, stepping="sparse")
    sparse.run(500)
    back = arching.Process(SMALL, 0)
    back.__setstate__(sparse.__getstate__().replace(b'"noise":null,', b""))
    assert back.stepping == "sparse" and back.noise == arching.UniformNoise()
    assert_same_run(back.run(2000), sparse.run(2000))


def test_corrupt_rules_in_checkpoints_are_refused():
    depth = arching.Process(SMALL, 1, noise=arching.DepthNoise.linear(SMALL, 0.0, 0.1))
    state = depth.__getstate__()
    assert state.count(b'"profile":[0.0,') == 1
    with pytest.raises(ValueError, match=re.escape("checkpoint: depth noise rule: p(n = 0) = 1.5")):
        depth.__setstate__(state.replace(b'"profile":[0.0,', b'"profile":[1.5,'))
    with pytest.raises(ValueError, match=re.escape("depth noise rule: 16 rows in the profile")):
        depth.__setstate__(state.replace(b'"profile":[0.0,', b'"profile":['))
    walls = arching.Process(SMALL, 1, noise=arching.WallNoise()).__getstate__()
    with pytest.raises(ValueError, match="checkpoint: unknown variant `wind`"):
        depth.__setstate__(walls.replace(b'"rule":"walls"', b'"rule":"wind"'))
    # A sparse checkpoint with a rule that is not uniform is the crate's SparseNoise.
    sparse = arching.Process(SMALL, 1, stepping="sparse").__getstate__()
    with pytest.raises(ValueError, match="stepping Sparse with the walls only noise rule"):
        depth.__setstate__(sparse.replace(b'"noise":null', b'"noise":{"rule":"walls"}'))
    # A refused checkpoint leaves the process as it was.
    assert depth.noise == arching.DepthNoise.linear(SMALL, 0.0, 0.1) and (depth.k, depth.t) == (0, 0)


# The small system of the crate's own alpha_c examples: a search of a few milliseconds.
QUICK = arching.Params(half_width=5, noise=0.1)


def test_alpha_c_with_a_noise_rule():
    uniform = arching.alpha_c(QUICK, target_error=0.02, seed=7)
    explicit = arching.alpha_c(QUICK, target_error=0.02, seed=7, noise=arching.UniformNoise())
    for name in ["value", "std_error", "steps", "rounds"]:
        assert getattr(explicit, name) == getattr(uniform, name), name
    walls = arching.alpha_c(QUICK, target_error=0.02, seed=7, noise=arching.WallNoise())
    assert math.isfinite(walls.value) and 0.0 <= walls.value <= 1.0
    assert walls.value != uniform.value
    # A rule that is not uniform steps densely whatever stepping says (the crate's search).
    forced = arching.alpha_c(
        QUICK, target_error=0.02, seed=7, noise=arching.WallNoise(), stepping="sparse"
    )
    assert (forced.value, forced.std_error) == (walls.value, walls.std_error)
    # The sweep takes the rule too: point j is the single call with point_seed(seed, j).
    kw = dict(target_error=0.02, noise=arching.WallNoise())
    values, errors = arching.alpha_c_sweep([QUICK], seed=4, **kw)
    single = arching.alpha_c(QUICK, seed=arching.point_seed(4, 0), **kw)
    assert (values[0], errors[0]) == (single.value, single.std_error)


def test_stick_fraction_with_a_noise_rule():
    rule = arching.LoadNoise(1.0, 0.05)
    kw = dict(steps=20_000, batch=1000, noise=rule)
    value, err = arching.stick_fraction(SMALL, seed=1, **kw)
    assert 0.0 < value < 1.0 and 0.0 < err < 0.1
    paper = arching.stick_fraction(SMALL, seed=1, steps=20_000, batch=1000)
    assert (value, err) != (paper.value, paper.std_error)
    same = arching.stick_fraction(SMALL, seed=1, noise=arching.UniformNoise(), steps=20_000, batch=1000)
    assert (same.value, same.std_error) == (paper.value, paper.std_error)
    # Dense whatever stepping says.
    for stepping in ["dense", "sparse"]:
        forced = arching.stick_fraction(SMALL, seed=1, stepping=stepping, **kw)
        assert (forced.value, forced.std_error) == (value, err)
    values, errors = arching.stick_fraction_sweep([SMALL, SMALL.replace(alpha=0.7)], seed=3, **kw)
    for j, p in enumerate([SMALL, SMALL.replace(alpha=0.7)]):
        single = arching.stick_fraction(p, seed=arching.point_seed(3, j), **kw)
        assert (values[j], errors[j]) == (single.value, single.std_error)
