import gymnasium as gym
import numpy as np
import pytest
import torch as th

from sb3_fog.phi import MetraPhi
from sb3_fog.scores import point_north
from sb3_fog.skills import ContinuousSkills, DiscreteSkills
from sb3_fog.wrappers import SkillObservation, SkillReward, StateScoring, TransitionMemory


def linear_phi(skill_dim=2):
    """phi(s) = s exactly (an identity linear net), so rewards can be computed by hand."""
    phi = MetraPhi(2, skill_dim, net_arch=())
    with th.no_grad():
        phi.net[0].weight.copy_(th.eye(skill_dim, 2))
        phi.net[0].bias.zero_()
    return phi


def test_reward_is_score_times_phi_difference_dot_skill():
    inner = SkillObservation(StateScoring(gym.make("sb3_fog/PointNav-v0"), point_north(alpha=0.5)), ContinuousSkills(2))
    env = SkillReward(inner, linear_phi(), train_phi=False)
    env.get_wrapper_attr("set_skill")(np.array([0.6, 0.8]))
    env.reset(seed=0)
    # north: score 1, move (0.5, 1.0): reward = 0.6 * 0.5 + 0.8 * 1.0
    _, reward, _, _, info = env.step(np.array([0.5, 1.0], dtype=np.float32))
    assert reward == pytest.approx(1.1, rel=1e-5)
    assert info["skill_reward"] == pytest.approx(1.1, rel=1e-5) and info["task_reward"] == 0.0
    # move to the south: score 0.5
    _, reward, _, _, info = env.step(np.array([0.0, -1.0], dtype=np.float32))
    assert info["state"][1] < 0 and reward == pytest.approx(0.5 * -0.8, rel=1e-5)


def test_discrete_reward_uses_centred_one_hot():
    env = SkillReward(SkillObservation(gym.make("sb3_fog/PointNav-v0"), DiscreteSkills(2)), linear_phi(), train_phi=False)
    env.get_wrapper_attr("set_skill")(np.array([1.0, 0.0]))
    env.reset(seed=0)
    # centred one-hot of skill 0 among 2 is (1, -1): move (1, 1) gives 1 - 1 = 0; move (1, 0) gives 1
    assert env.step(np.array([1.0, 1.0], dtype=np.float32))[1] == pytest.approx(0.0, abs=1e-5)
    assert env.step(np.array([1.0, 0.0], dtype=np.float32))[1] == pytest.approx(1.0, rel=1e-5)


def test_online_phi_training_changes_phi_and_lambda():
    th.manual_seed(0)
    phi = MetraPhi(2, 2, net_arch=(16,))
    env = SkillReward(
        SkillObservation(gym.make("sb3_fog/PointNav-v0"), ContinuousSkills(2)), phi, phi_batch_size=16, phi_learning_starts=16
    )
    before = [p.detach().clone() for p in phi.parameters()]
    env.reset(seed=0)
    for _ in range(40):
        env.step(env.action_space.sample())
    assert env.memory.size == 40
    assert set(env.last_phi_stats) >= {"lambda", "penalty", "skill_reward"}
    assert any(not th.equal(a, b) for a, b in zip(before, phi.parameters()))


def test_disabled_intrinsic_reward_returns_zero_and_leaves_phi():
    phi = MetraPhi(2, 2, net_arch=(8,))
    env = SkillReward(SkillObservation(gym.make("sb3_fog/PointNav-v0"), ContinuousSkills(2)), phi, phi_learning_starts=1, phi_batch_size=1)
    env.set_intrinsic_reward(False)
    env.reset(seed=0)
    _, reward, _, _, info = env.step(np.ones(2, dtype=np.float32))
    assert reward == 0.0 and env.memory.size == 0 and "skill_reward" not in info


def test_mismatched_phi_is_rejected():
    with pytest.raises(ValueError, match=r"phi maps \(3,\) -> 2"):
        SkillReward(SkillObservation(gym.make("sb3_fog/PointNav-v0"), ContinuousSkills(2)), MetraPhi(3, 2, net_arch=(4,)))


def test_transition_memory_is_a_ring():
    memory = TransitionMemory(3, 1, 1)
    for i in range(5):
        memory.add(np.array([i]), np.array([i + 1]), np.array([1.0]))
    assert memory.size == 3 and sorted(memory.states[:, 0].tolist()) == [2, 3, 4]


def test_online_phi_objective_is_reweighted_by_the_scores():
    # The stock-SAC path trains phi on FoG's objective too: the memory keeps each transition's score
    # and phi's step weighs the skill reward by it; weighted_phi_objective=False is METRA's objective.
    def trained(weighted):
        th.manual_seed(0)
        phi = MetraPhi(2, 2, net_arch=(16,))
        inner = SkillObservation(StateScoring(gym.make("sb3_fog/PointNav-v0"), point_north(alpha=0.0)), ContinuousSkills(2))
        env = SkillReward(inner, phi, phi_batch_size=16, phi_learning_starts=16, weighted_phi_objective=weighted, seed=0)
        env.get_wrapper_attr("set_skill")(np.array([0.0, -1.0]))  # walk south: most scores are 0
        env.reset(seed=0)
        for _ in range(40):
            env.step(np.array([0.1, -1.0], dtype=np.float32))
        return env, [p.detach().clone() for p in phi.net.parameters()]

    env, weighted = trained(True)
    assert env.memory.scores[: env.memory.size].tolist().count(0.0) >= 35
    _, unweighted = trained(False)
    assert any(not th.equal(a, b) for a, b in zip(weighted, unweighted))
    _, again = trained(True)
    assert all(th.equal(a, b) for a, b in zip(weighted, again))


def test_transition_memory_samples_scores_with_the_transitions():
    memory = TransitionMemory(4, 1, 1)
    for i in range(4):
        memory.add(np.array([i]), np.array([i + 1]), np.array([1.0]), score=i / 4)
    states, next_states, _, scores = memory.sample(16, np.random.default_rng(0))
    np.testing.assert_allclose(scores, states[:, 0] / 4)
    assert TransitionMemory(2, 1, 1).scores.tolist() == [1.0, 1.0]  # a transition without a score counts fully


def test_set_phi_checks_the_shape_and_load_phi_state_copies_weights():
    from sb3_fog import FoGWrapper

    env = FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, phi_net_arch=(16,))
    with pytest.raises(ValueError, match="phi maps"):
        env.set_phi(MetraPhi(3, 2, net_arch=(16,)))
    other = MetraPhi(2, 2, net_arch=(16,), initial_lambda=5.0)
    env.load_phi_state(other.state_dict())
    assert env.phi is not other and env.phi.lambda_value == pytest.approx(5.0)
    env.set_phi(other)
    assert env.phi is other
    env.set_phi_training(False)
    assert env.memory is None and not env.train_phi
    env.set_phi_training(True)
    assert env.memory is not None and env.memory.capacity == 100_000
