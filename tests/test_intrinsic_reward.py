"""IntrinsicReward: FoG's reward from a phi it reads; it trains phi only through a trainer it is given."""

import gymnasium as gym
import numpy as np
import pytest
import torch as th

from sb3_fog.online_phi import OnlinePhiTrainer
from sb3_fog.phi import MetraPhi
from sb3_fog.scores import point_north
from sb3_fog.wrappers import IntrinsicReward, SkillEnv


def identity_phi():
    """phi(s) = s exactly, so that rewards can be computed by hand."""
    phi = MetraPhi(2, 2, net_arch=())
    with th.no_grad():
        phi.net[0].weight.copy_(th.eye(2))
        phi.net[0].bias.zero_()
    return phi


def point(score=None):
    return SkillEnv(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, score=score)


def test_reward_is_the_score_times_the_skill_reward():
    env = IntrinsicReward(point(point_north(alpha=0.5)), identity_phi())
    env.get_wrapper_attr("set_skill")(np.array([0.6, 0.8]))
    env.reset(seed=0)
    _, reward, _, _, info = env.step(np.array([0.5, 1.0], dtype=np.float32))  # north: f = 1
    assert reward == pytest.approx(1.1, rel=1e-5) and info["skill_reward"] == pytest.approx(1.1, rel=1e-5)
    _, reward, _, _, info = env.step(np.array([0.0, -3.0], dtype=np.float32))  # south: f = 0.5
    assert info["state"][1] < 0 and reward == pytest.approx(0.5 * info["skill_reward"], rel=1e-6)
    assert info["task_reward"] == 0.0  # the point env's own reward, kept aside


def test_it_only_reads_phi_without_a_trainer():
    phi = MetraPhi(2, 2, net_arch=(8,))
    before = {key: value.clone() for key, value in phi.state_dict().items()}
    env = IntrinsicReward(point(), phi)
    env.reset(seed=0)
    for _ in range(20):
        env.step(env.action_space.sample())
    assert not env.train_phi and env.last_phi_stats == {}
    assert all(th.equal(before[key], value) for key, value in phi.state_dict().items())


def test_a_given_trainer_gets_every_transition_and_trains_phi():
    phi = MetraPhi(2, 2, net_arch=(8,))
    trainer = OnlinePhiTrainer(phi, batch_size=8, learning_starts=8, seed=0)
    env = IntrinsicReward(point(point_north(alpha=0.0)), phi, trainer=trainer)
    env.reset(seed=0)
    for _ in range(12):
        env.step(env.action_space.sample())
    assert trainer.memory.size == 12 and "lambda" in env.last_phi_stats
    assert set(trainer.memory.scores[:12].tolist()) <= {0.0, 1.0}  # the scores of the reached states
    env.set_trainer(None)
    env.step(env.action_space.sample())
    assert trainer.memory.size == 12


def test_switched_off_it_passes_the_task_reward_through():
    env = IntrinsicReward(point(), identity_phi())
    env.set_intrinsic_reward(False)
    env.reset(seed=0)
    _, reward, _, _, info = env.step(np.ones(2, dtype=np.float32))
    assert reward == info["task_reward"] and "skill_reward" not in info


def test_an_unseeded_trainer_takes_its_stream_from_the_reset_seed():
    def sampled(reset_seed):
        phi = MetraPhi(2, 2, net_arch=(8,))
        trainer = OnlinePhiTrainer(phi, batch_size=4, learning_starts=4)
        env = IntrinsicReward(point(), phi, trainer=trainer)
        env.reset(seed=reset_seed)
        return trainer.rng.integers(1_000_000, size=4).tolist()

    assert sampled(3) == sampled(3) != sampled(4)


def test_careless_inputs_are_refused():
    with pytest.raises(ValueError, match=r"phi maps \(3,\) -> 2"):
        IntrinsicReward(point(), MetraPhi(3, 2, net_arch=(4,)))
    with pytest.raises(TypeError, match="MetraPhi"):
        IntrinsicReward(point(), th.nn.Linear(2, 2))
    phi = identity_phi()
    with pytest.raises(ValueError, match="another phi"):
        IntrinsicReward(point(), phi, trainer=OnlinePhiTrainer(MetraPhi(2, 2, net_arch=(4,))))
    without = IntrinsicReward(point(), None)
    with pytest.raises(ValueError, match="set_phi"):
        without.set_intrinsic_reward(True)
    with pytest.raises(ValueError, match="set_trainer"):
        IntrinsicReward(point(), phi).set_phi_training(True)
    env = IntrinsicReward(point(), phi)
    with pytest.raises(gym.error.ResetNeeded):
        env.step(np.zeros(2, dtype=np.float32))
