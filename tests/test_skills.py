import numpy as np
import pytest
import torch as th

from sb3_fog.skills import ContinuousSkills, DiscreteSkills, make_skill_space


def test_continuous_skills_are_unit_vectors_and_reward_is_the_skill():
    skills = ContinuousSkills(4)
    rng = np.random.default_rng(0)
    samples = np.stack([skills.sample(rng) for _ in range(100)])
    assert samples.shape == (100, 4) and samples.dtype == np.float32
    np.testing.assert_allclose(np.linalg.norm(samples, axis=1), 1.0, rtol=1e-5)
    # not all the same direction: gaussian-normalised
    assert np.abs(samples.mean(axis=0)).max() < 0.3
    np.testing.assert_array_equal(skills.reward_vector(samples), samples)


def test_centred_one_hot_matches_hand_values():
    skills = DiscreteSkills(4)
    one_hot = np.eye(4, dtype=np.float32)
    centred = skills.reward_vector(one_hot)
    expected = np.full((4, 4), -1 / 3)
    np.fill_diagonal(expected, 1.0)
    np.testing.assert_allclose(centred, expected, atol=1e-6)
    np.testing.assert_allclose(centred.sum(axis=1), 0.0, atol=1e-6)
    # the same map on torch tensors (the algorithm relabels on torch)
    torch_centred = skills.reward_vector(th.as_tensor(one_hot))
    np.testing.assert_allclose(torch_centred.numpy(), expected, atol=1e-6)


def test_discrete_evaluation_is_round_robin_and_continuous_is_fresh():
    rng = np.random.default_rng(0)
    discrete = DiscreteSkills(16).evaluation_skills(48, rng)
    assert (discrete.argmax(axis=1) == np.arange(48) % 16).all()
    continuous = ContinuousSkills(2).evaluation_skills(48, rng)
    assert len(np.unique(continuous.round(6), axis=0)) == 48


@pytest.mark.parametrize("dim", [0, -1, 2.5, True])
def test_bad_dims_are_rejected(dim):
    with pytest.raises(ValueError, match="positive integer"):
        ContinuousSkills(dim)


def test_single_discrete_skill_is_rejected():
    with pytest.raises(ValueError, match="dim >= 2"):
        make_skill_space(1, discrete=True)


def test_validate():
    assert ContinuousSkills(2).validate([0.6, 0.8]).dtype == np.float32
    with pytest.raises(ValueError, match="unit sphere"):
        ContinuousSkills(2).validate([1.0, 1.0])
    with pytest.raises(ValueError, match="shape"):
        ContinuousSkills(2).validate([1.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="one-hot"):
        DiscreteSkills(3).validate([0.5, 0.5, 0.0])
    with pytest.raises(ValueError, match="non-finite"):
        DiscreteSkills(2).validate([np.nan, 1.0])
