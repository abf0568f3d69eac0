"""Load fields: shapes, conservation of the load row by row and in all, the q laws."""

import math

import numpy as np
import pytest

import arching

RULES = [
    arching.AnchoringWall(),
    arching.FrictionWall(0.3),
    arching.ReflectingWall(),
    arching.PeriodicSides(),
]


@pytest.mark.parametrize("wall", RULES, ids=repr)
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_fields_conserve_the_load(wall, seed):
    params = arching.Params(half_width=12, aspect_ratio=1.5, alpha=0.6, threshold=0.4)
    force = 7.0
    field = arching.load_field(params, seed, force=force, wall=wall)
    rows, width = params.rows, params.width
    assert field.loads.shape == (rows, width) and field.loads.dtype == np.float64
    assert field.wall_loads.shape == (rows, 2) and field.wall_loads.dtype == np.float64
    assert field.q.shape == (rows, width) and field.wall_numbers.shape == (rows, 2)
    assert np.all(field.loads >= 0) and np.all(field.wall_loads >= 0)
    # The piston loads each bottom grain with F / W.
    np.testing.assert_allclose(field.loads[0], force / width, rtol=1e-15)
    # What a row carries is what the row below carried minus what its walls took.
    row = field.loads.sum(axis=1)
    into_walls = field.wall_loads.sum(axis=1)
    np.testing.assert_allclose(row[1:], row[:-1] - into_walls[:-1], rtol=1e-12, atol=1e-12 * force)
    np.testing.assert_allclose(field.free_surface, row[-1] - into_walls[-1], rtol=1e-12, atol=1e-12 * force)
    # In all: applied = walls + free surface, and the walls are the wall loads' sum.
    assert field.applied == force
    np.testing.assert_allclose(field.walls, into_walls.sum(), rtol=1e-12)
    np.testing.assert_allclose(field.applied, field.walls + field.free_surface, rtol=1e-12)
    assert field.transmits == (field.free_surface > 0)
    if isinstance(wall, arching.PeriodicSides):
        assert np.all(field.wall_loads == 0)


def test_field_is_linear_in_the_force():
    params = arching.Params(half_width=6, alpha=0.3)
    one = arching.load_field(params, 9, force=1.0)
    five = arching.load_field(params, 9, force=5.0)
    np.testing.assert_allclose(five.loads, 5.0 * one.loads, rtol=1e-14)
    np.testing.assert_array_equal(five.q, one.q)


def test_a_process_shows_the_field_of_its_configuration():
    params = arching.Params(half_width=6, alpha=0.3)
    process = arching.Process(params, 9)
    fresh = arching.load_field(params, 9)
    np.testing.assert_array_equal(process.load_field().loads, fresh.loads)
    process.run(100)
    assert not np.array_equal(process.load_field().q, fresh.q)


def test_q_laws():
    params = arching.Params(half_width=10, alpha=0.5)
    const = arching.load_field(params, 1, law=arching.ConstantQ(0.3))
    assert np.all(const.q == 0.3)
    beta = arching.load_field(params, 1, law=arching.BetaQ(5.0, 5.0)).q
    uniform = arching.load_field(params, 1).q
    assert np.all((beta >= 0) & (beta <= 1)) and np.all((uniform > 0) & (uniform < 1))
    # Sample variances of n = 441 independent q: sd(s^2) = sqrt((mu4 - sigma^4) / n), with
    # mu4 = 1/80 for the uniform law and mu4 = (3 - 6/13) sigma^4 for Beta(5, 5) (excess
    # kurtosis -6/13). Each must lie within 5 sd of its law's variance (1/12 and 1/44,
    # which are 17 and 45 of those sd apart).
    n = beta.size
    sd_beta = (1 / 44) * math.sqrt((2 - 6 / 13) / n)
    sd_uniform = math.sqrt((1 / 80 - 1 / 144) / n)
    assert abs(beta.var() - 1 / 44) < 5 * sd_beta
    assert abs(uniform.var() - 1 / 12) < 5 * sd_uniform

def test_bad_force_is_the_crates_error():
    with pytest.raises(ValueError, match="applied force F = -1 is out of range"):
        arching.load_field(arching.Params(half_width=3), 1, force=-1.0)


def test_extent_for_imshow():
    field = arching.load_field(arching.Params(half_width=3, height=5), 1)
    assert field.extent == (-3.5, 3.5, -0.5, 5.5)
