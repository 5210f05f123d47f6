import numpy as np
import pytest

from sb3_fog.scores import NoisyScore, StateScore


def north(alpha=0.0):
    return StateScore(lambda s: s[0] > 0, alpha=alpha, name="north")


def test_flip_rate_matches_b_and_flips_map_one_and_alpha():
    states = np.ones((20_000, 1))
    values = NoisyScore(north(alpha=0.2), flip_probability=0.3, seed=0)(states)
    low = np.isclose(values, 0.2)
    assert np.all(low | np.isclose(values, 1.0))
    assert low.mean() == pytest.approx(0.3, abs=0.02)
    # the low value flips to 1
    assert NoisyScore(north(alpha=0.2), flip_probability=1.0, seed=0)(-states[:5]).tolist() == [1.0] * 5


def test_no_noise_is_the_score_and_seeds_repeat():
    states = np.random.default_rng(0).standard_normal((100, 1))
    np.testing.assert_array_equal(NoisyScore(north(), 0.0, seed=1)(states), north()(states))
    a, b = NoisyScore(north(), 0.5, seed=7)(states), NoisyScore(north(), 0.5, seed=7)(states)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, NoisyScore(north(), 0.5, seed=8)(states))


def test_bad_probability():
    with pytest.raises(ValueError, match="flip_probability"):
        NoisyScore(north(), 1.5)
