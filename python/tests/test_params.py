"""Parameters, q laws and wall rules: construction, the crate's validation, pickling."""

import math
import pickle

import pytest

import arching


def test_defaults_are_the_papers_reference_point():
    p = arching.Params()
    assert (p.half_width, p.height, p.width, p.rows) == (30, 60, 61, 61)
    assert p.grains == 61 * 61
    assert (p.threshold, p.alpha, p.noise) == (0.5, 0.838, 0.01)
    assert (p.force_step, p.time_step, p.aspect_ratio) == (1.0, 1.0, 1.0)


def test_height_from_aspect_ratio_or_given():
    assert arching.Params(half_width=30, aspect_ratio=3.0).height == 180
    assert arching.Params(half_width=5, height=8).height == 8
    assert arching.Params(threshold=math.inf).threshold == math.inf


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"half_width": 0}, "half-width L = 0 is out of range: allowed 1..="),
        ({"half_width": -3}, "half-width L = -3 is out of range: allowed 1..="),
        ({"height": 0}, "height H = 0 is out of range: allowed 1..="),
        ({"height": -1}, "height H = -1 is out of range"),
        ({"aspect_ratio": -1.0}, "aspect ratio b = -1 is out of range"),
        ({"aspect_ratio": math.nan}, "aspect ratio b = NaN"),
        ({"threshold": -0.1}, "slip threshold R_c = -0.1 is out of range: allowed 0 <= R_c"),
        ({"alpha": 1.5}, "jamming ability alpha = 1.5 is out of range: allowed 0 <= alpha <= 1"),
        ({"alpha": math.nan}, "jamming ability alpha = NaN"),
        ({"noise": -0.5}, "noise p = -0.5 is out of range: allowed 0 <= p <= 1"),
        ({"force_step": 0.0}, "force step dF = 0 is out of range: allowed 1e-150 <= dF <= 1e150"),
        ({"time_step": math.inf}, "time step dt = inf is out of range: allowed 1e-150 <= dt <= 1e150"),
        ({"half_width": 1_000_000, "height": 1000}, "lattice of L = 1000000, H = 1000 would take"),
    ],
)
def test_bad_values_raise_the_crates_message(kwargs, words):
    with pytest.raises(ValueError) as err:
        arching.Params(**kwargs)
    assert words in str(err.value)


def test_height_and_aspect_ratio_together_are_refused():
    with pytest.raises(ValueError, match="not both"):
        arching.Params(aspect_ratio=1.0, height=10)


def test_replace_validates_and_keeps_the_rest():
    p = arching.Params(half_width=10, alpha=0.5)
    q = p.replace(alpha=0.9)
    assert (q.alpha, q.half_width, q.height) == (0.9, 10, 20)
    assert p.replace(aspect_ratio=2.0).height == 40
    with pytest.raises(ValueError, match="alpha = 2"):
        p.replace(alpha=2.0)


def test_params_equality_hash_and_pickle():
    p = arching.Params(half_width=7, height=9, alpha=0.4, noise=0.2, threshold=math.inf)
    back = pickle.loads(pickle.dumps(p))
    assert back == p and hash(back) == hash(p)
    assert p != p.replace(alpha=0.41)
    assert "half_width=7" in repr(p)


def test_laws_and_walls_validate_and_pickle():
    for obj in [
        arching.UniformQ(),
        arching.ConstantQ(0.25),
        arching.BetaQ(2.0, 3.0),
        arching.AnchoringWall(),
        arching.FrictionWall(0.4),
        arching.ReflectingWall(),
        arching.PeriodicSides(),
    ]:
        back = pickle.loads(pickle.dumps(obj))
        assert back == obj and repr(back) == repr(obj)
    assert arching.ConstantQ(0.25).q == 0.25
    assert (arching.BetaQ(2.0, 3.0).a, arching.BetaQ(2.0, 3.0).b) == (2.0, 3.0)
    assert arching.FrictionWall(0.4).mu == 0.4
    with pytest.raises(ValueError, match="q = 1.5"):
        arching.ConstantQ(1.5)
    with pytest.raises(ValueError, match="mu = -0.1 is out of range: allowed 0 <= mu <= 1"):
        arching.FrictionWall(-0.1)
    with pytest.raises(ValueError, match="shape a = 0 is out of range: allowed finite a > 0"):
        arching.BetaQ(0.0, 1.0)
    with pytest.raises(ValueError, match="shape b = inf"):
        arching.BetaQ(1.0, math.inf)


def test_wrong_rule_types_are_type_errors():
    p = arching.Params(half_width=4)
    with pytest.raises(TypeError, match="law must be"):
        arching.Process(p, 1, law="uniform")
    with pytest.raises(TypeError, match="wall must be"):
        arching.Process(p, 1, wall=arching.UniformQ())
    with pytest.raises(ValueError, match='drawing = "sideways" is out of range'):
        arching.Process(p, 1, drawing="sideways")


def test_estimate_unpacks_and_pickles():
    e = arching.Estimate(0.5, 0.01)
    value, err = e
    assert (value, err) == (0.5, 0.01) and len(e) == 2
    assert pickle.loads(pickle.dumps(e)) == e
