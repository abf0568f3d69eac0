"""Every seed argument takes the crate's seeds, 0 <= seed < 2**64, and nothing else: an
integer out of range raises ValueError naming the range, a value that is not an integer
a TypeError naming it too."""

import numpy as np
import pytest

import arching

P = arching.Params(half_width=5, noise=0.1)
RANGE = r"0 <= seed < 2\*\*64"

# Every entry point that takes a seed, as a call of the seed alone (kept cheap).
CALLS = {
    "Process": lambda seed: arching.Process(P, seed),
    "Process(seed=)": lambda seed: arching.Process(P, seed=seed),
    "load_field": lambda seed: arching.load_field(P, seed),
    "stick_fraction": lambda seed: arching.stick_fraction(P, seed=seed, steps=2000, batch=100),
    "p_s": lambda seed: arching.p_s(P, seed=seed, samples=10),
    "q_s": lambda seed: arching.q_s(P, seed=seed, samples=10),
    "stick_fraction_sweep": lambda seed: arching.stick_fraction_sweep(
        [P], seed=seed, steps=2000, batch=100
    ),
    "p_s_sweep": lambda seed: arching.p_s_sweep([P], seed=seed, samples=10),
    "q_s_sweep": lambda seed: arching.q_s_sweep([P], seed=seed, samples=10),
    "alpha_c": lambda seed: arching.alpha_c(P, target_error=0.05, seed=seed),
    "alpha_c_sweep": lambda seed: arching.alpha_c_sweep([P], target_error=0.05, seed=seed),
    "point_seed": lambda seed: arching.point_seed(seed, 0),
    "_rust_run_seconds": lambda seed: arching._rust_run_seconds(P, seed, 10),
}


@pytest.mark.parametrize("name", sorted(CALLS))
@pytest.mark.parametrize("seed", [-1, 2**64, -(2**70), 2**100])
def test_a_seed_out_of_range_raises_value_error_naming_the_range(name, seed):
    with pytest.raises(ValueError, match=f"seed = {seed} is out of range: allowed integers {RANGE}"):
        CALLS[name](seed)


@pytest.mark.parametrize("name", sorted(CALLS))
@pytest.mark.parametrize("seed", [0, 2**64 - 1, np.uint64(2**64 - 1), np.int64(7)])
def test_every_seed_in_range_runs(name, seed):
    CALLS[name](seed)


@pytest.mark.parametrize("name", sorted(CALLS))
def test_a_seed_that_is_not_an_integer_raises_type_error_naming_the_range(name):
    for seed in [1.0, "1", None]:
        with pytest.raises(TypeError, match=RANGE):
            CALLS[name](seed)


def test_the_largest_seed_is_its_own_seed():
    # 2**64 - 1 is a seed like any other: the same numbers again, others than seed 0.
    top = 2**64 - 1
    a = arching.Process(P, top).run(2000)
    b = arching.Process(P, top).run(2000)
    c = arching.Process(P, 0).run(2000)
    np.testing.assert_array_equal(a.trace_k, b.trace_k)
    assert not np.array_equal(a.trace_k, c.trace_k)
    assert arching.point_seed(top, 1) == arching.point_seed(top, 1) != arching.point_seed(0, 1)
    found = arching.alpha_c(P, target_error=0.02, seed=top)
    assert found.target_met and found.reliable
