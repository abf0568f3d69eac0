"""Dense and sparse stepping from Python: the default choice, forcing either mode (in
processes, the stick fraction and alpha_c), the conflict with ``drawing``, bad values,
checkpoints, the load field a sparse process reports, and the two modes' agreement in law."""

import copy
import math
import pickle

import numpy as np
import pytest

import arching

SMALL = arching.Params(half_width=8, alpha=0.5, noise=0.05)


def assert_same(estimate, value, std_error):
    """The same numbers, bit for bit (NaN, the error of a chain with no cycle, included)."""
    np.testing.assert_array_equal([estimate.value, estimate.std_error], [value, std_error])
# The smallest half-width the default steps sparse at (Rust: Stepping::SPARSE_FROM_HALF_WIDTH).
SPARSE_FROM = 150
ARRAYS = ["trace_t", "trace_k", "return_times", "slip_heights", "transitions"]


def assert_same_run(a, b):
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


def test_the_default_is_dense_below_150_and_sparse_from_150():
    for half_width, mode in [(1, "dense"), (8, "dense"), (SPARSE_FROM - 1, "dense"),
                             (SPARSE_FROM, "sparse"), (SPARSE_FROM + 1, "sparse")]:
        # Low lattices keep the large ones quick to build.
        params = arching.Params(half_width=half_width, aspect_ratio=0.1 if half_width > 100 else 1.0)
        assert arching.Process(params, 1).stepping == mode, half_width
        assert arching.Process(params, 1, stepping="auto").stepping == mode, half_width
    # The choice is the geometry's: the height does not enter.
    tall = arching.Params(half_width=SPARSE_FROM - 1, aspect_ratio=3.0)
    assert arching.Process(tall, 1).stepping == "dense"


def test_drawing_is_a_dense_setting():
    assert arching.Process(SMALL, 1).drawing == "eager"
    assert arching.Process(SMALL, 1, drawing="lazy").drawing == "lazy"
    sparse = arching.Process(SMALL, 1, stepping="sparse")
    assert sparse.drawing is None
    assert 'stepping="sparse"' in repr(sparse) and "drawing=None" in repr(sparse)


def test_forcing_either_mode():
    big = arching.Params(half_width=SPARSE_FROM, aspect_ratio=0.1, alpha=0.9)
    for params, mode in [(SMALL, "sparse"), (SMALL, "dense"), (big, "dense"), (big, "sparse")]:
        process = arching.Process(params, 2, stepping=mode)
        assert process.stepping == mode
        run = process.run(300)
        assert run.steps == 300 and process.stepping == mode
    # Forcing the default's own mode changes nothing; forcing the other one gives
    # other numbers for the same seed (the same law: see the statistical test below).
    auto = arching.Process(SMALL, 3).run(3000)
    assert_same_run(arching.Process(SMALL, 3, stepping="dense").run(3000), auto)
    other = arching.Process(SMALL, 3, stepping="sparse").run(3000)
    assert not np.array_equal(other.trace_k, auto.trace_k)
    auto_big = arching.Process(big, 4).run(300)
    assert_same_run(arching.Process(big, 4, stepping="sparse").run(300), auto_big)


def test_bad_stepping_and_conflicting_drawing_raise():
    allowed = 'allowed "auto", "dense" or "sparse"'
    for bad in ["Sparse", "lazy", ""]:
        with pytest.raises(ValueError, match=f'stepping = "{bad}" is out of range: {allowed}'):
            arching.Process(SMALL, 1, stepping=bad)
        with pytest.raises(ValueError, match=f'stepping = "{bad}" is out of range'):
            arching.stick_fraction(SMALL, seed=1, steps=4000, batch=100, stepping=bad)
        with pytest.raises(ValueError, match=f'stepping = "{bad}" is out of range'):
            arching.stick_fraction_sweep([SMALL], seed=1, steps=4000, batch=100, stepping=bad)
    # A drawing with sparse stepping, asked for or chosen by "auto", is refused.
    for drawing in ["lazy", "eager"]:
        with pytest.raises(ValueError, match=f'drawing = "{drawing}" applies to dense stepping only, '
                                             'and stepping = "sparse"'):
            arching.Process(SMALL, 1, stepping="sparse", drawing=drawing)
    big = arching.Params(half_width=SPARSE_FROM, aspect_ratio=0.1)
    with pytest.raises(ValueError, match='stepping = "auto" is sparse at half_width = 150'):
        arching.Process(big, 1, drawing="lazy")
    # ... but dense stepping takes it at any size, and a bad drawing is named as such.
    assert arching.Process(big, 1, stepping="dense", drawing="lazy").drawing == "lazy"
    with pytest.raises(ValueError, match='drawing = "slow" is out of range'):
        arching.Process(SMALL, 1, stepping="sparse", drawing="slow")
    with pytest.raises(ValueError, match='drawing = "slow" is out of range'):
        arching.Process(SMALL, 1, drawing="slow")


@pytest.mark.parametrize(
    "params, stepping, law, wall",
    [
        (SMALL, "sparse", None, None),
        (SMALL, "sparse", arching.BetaQ(0.5, 1.5), arching.PeriodicSides()),
        (SMALL, "sparse", arching.ConstantQ(0.5), arching.FrictionWall(0.3)),
        (arching.Params(half_width=SPARSE_FROM, aspect_ratio=0.1, alpha=0.9), "auto", None, None),
        (arching.Params(half_width=SPARSE_FROM, aspect_ratio=0.1, alpha=0.9), "dense", None, None),
    ],
)
def test_sparse_checkpoints_pickle_and_resume_bit_for_bit(params, stepping, law, wall):
    process = arching.Process(params, 21, law=law, wall=wall, stepping=stepping)
    mode = process.stepping
    process.run(777)
    saved = pickle.dumps(process)
    twin = copy.deepcopy(process)
    reference = process.run(2000)
    back = pickle.loads(saved)
    assert back.stepping == twin.stepping == mode
    again = back.run(2000)
    assert (back.k, back.t) == (process.k, process.t)
    assert_same_run(again, reference)
    assert_same_run(twin.run(2000), reference)


@pytest.mark.parametrize("stepping, drawing", [("sparse", None), ("dense", "lazy"), ("dense", "eager")])
def test_the_load_field_is_the_one_the_next_step_tests(stepping, drawing):
    params = arching.Params(half_width=10, alpha=0.6, noise=0.05)
    process = arching.Process(params, 8, stepping=stepping, drawing=drawing)
    untouched = arching.Process(params, 8, stepping=stepping, drawing=drawing)
    tested = slipped = 0
    for _ in range(400):
        field = process.load_field(2.0)
        assert math.isclose(field.walls + field.free_surface, 2.0, rel_tol=1e-12)
        k = process.k
        run = process.run(1)
        if k > 0:
            tested += 1
            slipped += run.slips
            assert (run.slips == 1) == field.transmits, (process.t, k)
    assert tested > 100 and 0 < slipped < tested
    # Looking at the field draws nothing from the process's generator.
    untouched.run(400)
    assert (untouched.k, untouched.t) == (process.k, process.t)
    assert_same_run(untouched.run(500), process.run(500))


def test_a_sparse_field_shows_what_is_known():
    # Sparse from the start (the default at this size): no number is known before read.
    process = arching.Process(arching.Params(half_width=SPARSE_FROM, aspect_ratio=0.5, alpha=0.5), 5)
    process.run(20)
    field = process.load_field()
    known = ~np.isnan(field.q)
    # Every grain the load reached has its number; the load never reached the others.
    assert np.all(known[field.loads > 0])
    assert np.all(field.loads[~known] == 0) and (~known).sum() > 0
    assert np.all((field.q[known] >= 0) & (field.q[known] <= 1))


def binomial(p, n):
    return math.sqrt(p * (1 - p) / n)


def test_dense_and_sparse_agree_on_p_s():
    # After a slip every number is redrawn, so each tested step after a slip is an
    # independent draw of a fresh configuration: slip -> slip is Bernoulli(p_s) and
    # Run.p_s's binomial error is exact. The modes differ by less than 4 sigma, with
    # sigma^2 the sum of the two binomial variances (each about 0.003: p_s ~ 0.58 over
    # about 2.7e4 events), and each agrees with the mean-field p_s of 4e4 independent
    # fresh configurations (sigma 0.0025).
    params = arching.Params(half_width=6, alpha=0.9, noise=0.3)
    dense = arching.Process(params, 11, stepping="dense").run(60_000, trace_every=None)
    sparse = arching.Process(params, 12, stepping="sparse").run(60_000, trace_every=None)
    fresh = arching.p_s(params, seed=13, samples=40_000)
    (d, _), (s, _) = dense.p_s, sparse.p_s
    nd = int(dense.transitions[1].sum())
    ns = int(sparse.transitions[1].sum())
    assert nd > 20_000 and ns > 20_000 and 0.4 < fresh.value < 0.7
    for a, na, b, nb in [(d, nd, s, ns), (d, nd, fresh.value, 40_000), (s, ns, fresh.value, 40_000)]:
        sigma = math.hypot(binomial(a, na), binomial(b, nb))
        assert abs(a - b) < 4 * sigma, (a, b, sigma)


def test_dense_and_sparse_agree_on_the_stick_fraction():
    # Batch-means errors (at least 20 batches of 1000 steps; about 0.004 at pi_J ~ 0.34):
    # 4 sigma with sigma the two errors in quadrature.
    params = arching.Params(half_width=6, alpha=0.8, noise=0.1)
    d = arching.stick_fraction(params, seed=1, steps=40_000, batch=1000, stepping="dense")
    s = arching.stick_fraction(params, seed=2, steps=40_000, batch=1000, stepping="sparse")
    assert 0.05 < d.value < 0.95 and d.std_error > 0 and s.std_error > 0
    assert abs(d.value - s.value) < 4 * math.hypot(d.std_error, s.std_error)
    # The sweep runs the same chains as the single calls, in each forced mode.
    for mode in ["dense", "sparse"]:
        values, errors = arching.stick_fraction_sweep(
            [params], seed=0, steps=40_000, batch=1000, stepping=mode
        )
        again = arching.stick_fraction(
            params, seed=arching.point_seed(0, 0), steps=40_000, batch=1000, stepping=mode
        )
        assert (values[0], errors[0]) == (again.value, again.std_error)


# alpha_c of SMALL at this target: a search of a few hundredths of a second.
ALPHA_C = dict(target_error=0.01)
# The bracket stage's probes at SMALL's noise: a quarter of max(8000, 80 / p) steps.
PROBE_STEPS = 2000


def first_round(found, seed):
    """The six probes of the bracket stage's first round of an alpha_c search of SMALL
    over [0, 1] with ``seed``: (index in found, params, chain seed)."""
    stage_seed = arching.point_seed(seed, 0)
    for j in range(6):
        alpha = j / 5
        i = int(np.argmin(np.where(found.stage == "bracket", np.abs(found.alphas - alpha), np.inf)))
        assert abs(found.alphas[i] - alpha) < 1e-12 and found.chain_steps[i] == PROBE_STEPS
        yield i, SMALL.replace(alpha=float(found.alphas[i])), arching.point_seed(stage_seed, j)


def probe(params, seed, stepping):
    return arching.stick_fraction(
        params, seed=seed, steps=PROBE_STEPS, burn_in=0, batch=1, stepping=stepping
    )


def test_stick_fraction_at_the_default_is_the_librarys_chain():
    # alpha_c's points and stick_fraction are the Rust crate's own stick fraction: at
    # the default stepping, forced or not, the same bits.
    found = arching.alpha_c(SMALL, seed=3, **ALPHA_C)
    for i, params, seed in first_round(found, 3):
        for stepping in ["auto", "dense"]:
            mine = probe(params, seed, stepping)
            assert_same(mine, found.stick_fractions[i], found.errors[i])
    # The library's checks, with its messages.
    with pytest.raises(ValueError, match="chain steps = 10 is out of range"):
        arching.stick_fraction(SMALL, seed=1, steps=10, batch=1000, stepping="sparse")
    with pytest.raises(ValueError, match="chain batch = 0 is out of range"):
        arching.stick_fraction(SMALL, seed=1, steps=4000, batch=0, stepping="sparse")
    with pytest.raises(ValueError, match="chain burn-in \\+ steps"):
        arching.stick_fraction(SMALL, seed=1, steps=2**53, burn_in=1, batch=1, stepping="dense")


def test_alpha_c_forces_the_stepping_of_every_chain():
    fields = ["value", "std_error", "rounds", "steps", "target_met"]
    arrays = ["alphas", "stick_fractions", "errors", "stage", "chain_steps"]
    auto = arching.alpha_c(SMALL, seed=3, **ALPHA_C)
    dense = arching.alpha_c(SMALL, seed=3, stepping="dense", **ALPHA_C)
    sparse = arching.alpha_c(SMALL, seed=3, stepping="sparse", **ALPHA_C)
    # Dense is the default at half_width = 8: the same search, bit for bit.
    assert [getattr(auto, f) for f in fields] == [getattr(dense, f) for f in fields]
    for name in arrays:
        np.testing.assert_array_equal(getattr(auto, name), getattr(dense, name), err_msg=name)
    assert (sparse.value, sparse.std_error) != (auto.value, auto.std_error)
    # The first round's six probes are sparse chains with the search's seeds.
    for i, params, seed in first_round(sparse, 3):
        mine = probe(params, seed, "sparse")
        assert_same(mine, sparse.stick_fractions[i], sparse.errors[i])
        if mine.std_error > 0:  # a point with spread: the dense chain is another one
            other = probe(params, seed, "dense")
            assert (other.value, other.std_error) != (mine.value, mine.std_error)
    # The sweep forces it too: point j is the single call with point_seed(4, j).
    values, errors = arching.alpha_c_sweep([SMALL], seed=4, stepping="sparse", **ALPHA_C)
    single = arching.alpha_c(SMALL, seed=arching.point_seed(4, 0), stepping="sparse", **ALPHA_C)
    assert (values[0], errors[0]) == (single.value, single.std_error)
    auto_values, _ = arching.alpha_c_sweep([SMALL], seed=4, **ALPHA_C)
    assert auto_values[0] != values[0]
    for bad in ["Sparse", "fast"]:
        with pytest.raises(ValueError, match=f'stepping = "{bad}" is out of range'):
            arching.alpha_c(SMALL, seed=1, stepping=bad, **ALPHA_C)
        with pytest.raises(ValueError, match=f'stepping = "{bad}" is out of range'):
            arching.alpha_c_sweep([SMALL], seed=1, stepping=bad, **ALPHA_C)
