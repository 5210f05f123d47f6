"""CSF as its official code runs it (metra_sf, log_sum_exp, sample_new_z, infonce_lam 5, turn_off_dones) and guided CSF."""

import math
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from conftest import tiny_fog
from test_dads import state_of
from test_diayn import point_env, set_linear

from sb3_fog import CSF, FoG, GuidedCSF
from sb3_fog.csf import ContrastivePhi
from sb3_fog.scores import point_north
from sb3_fog.skills import ContinuousSkills


def identity_phi(**kwargs) -> ContrastivePhi:
    phi = ContrastivePhi(state_shape=2, skill_dim=2, skill_space=ContinuousSkills(2), net_arch=(), **kwargs)
    set_linear(phi.net[0], np.eye(2), [0, 0])
    return phi


def test_contrastive_loss_by_hand():
    phi = identity_phi(infonce_lambda=5.0)
    states = th.tensor([[0.0, 0.0], [1.0, 1.0]])
    next_states = th.tensor([[1.0, 0.0], [1.0, 3.0]])  # phi(s') - phi(s) = (1, 0), (0, 2)
    skills = th.tensor([[1.0, 0.0], [0.6, 0.8]])
    negatives = th.tensor([[1.0, 0.0], [0.0, -1.0]])
    rewards = [1.0, 1.6]  # delta^T z
    log_sum_exp = [math.log(math.e + 1.0), math.log(1.0 + math.exp(-2.0))]  # over delta^T z_k
    losses = phi.contrastive_losses(states, next_states, skills, negatives)
    th.testing.assert_close(losses.skill_reward, th.tensor(rewards))
    expected = -np.mean([r - 5.0 * lse for r, lse in zip(rewards, log_sum_exp)])
    th.testing.assert_close(losses.phi_loss, th.tensor(expected, dtype=th.float32))
    th.testing.assert_close(losses.penalty, -th.tensor(log_sum_exp))
    assert float(losses.lambda_loss) == 0.0  # no dual term
    # guided: the inner product is re-weighted, the log-sum-exp (the constraint's stand-in) is not
    weighted = phi.contrastive_losses(states, next_states, skills, negatives, weights=th.tensor([0.0, 0.5]))
    expected = -np.mean([0.0 - 5.0 * log_sum_exp[0], 0.5 * 1.6 - 5.0 * log_sum_exp[1]])
    th.testing.assert_close(weighted.phi_loss, th.tensor(expected, dtype=th.float32))


def test_fresh_negatives_from_the_skill_prior():
    phi = identity_phi(num_negatives=4)
    states, next_states, skills = th.zeros(3, 2), th.ones(3, 2), th.eye(2)[[0, 1, 0]]
    th.manual_seed(0)
    gaussian = th.randn(4, 2)
    negatives = gaussian / gaussian.norm(dim=-1, keepdim=True)  # sample_new_z with unit_length
    th.manual_seed(0)
    th.testing.assert_close(phi.losses(states, next_states, skills), phi.contrastive_losses(states, next_states, skills, negatives))


def batch_of(states, skills, next_states, actions, scores, dones):
    return SimpleNamespace(
        observations=th.cat([th.as_tensor(states), th.as_tensor(skills)], dim=1),
        next_observations=th.cat([th.as_tensor(next_states), th.as_tensor(skills)], dim=1),
        actions=th.as_tensor(actions),
        scores=th.as_tensor(scores).reshape(-1, 1),
        dones=th.as_tensor(dones, dtype=th.float32).reshape(-1, 1),
    )


def linear_csf(algorithm, **kwargs):
    """A CSF whose phi is the identity and whose psi networks are linear in [s, z] (zero on the action)."""
    env = point_env(score=point_north())
    model = tiny_fog(env, algorithm=algorithm, phi_net_arch=(), policy_kwargs={"net_arch": []}, **kwargs)
    set_linear(model.phi.net[0], np.eye(2), [0, 0])
    assert all(q_net[-1].out_features == 2 for q_net in model.critic.q_networks)  # psi in R^D
    # target psi_1(s', a', z) = s', psi_2 = -s' (inputs [s, z, a]: 2 + 2 + 2)
    first = np.hstack([np.eye(2), np.zeros((2, 4))])
    set_linear(model.critic_target.q_networks[0][-1], first, [0, 0])
    set_linear(model.critic_target.q_networks[1][-1], -first, [0, 0])
    return model


@pytest.mark.parametrize("guided", [False, True])
def test_successor_feature_target_by_hand_and_f_zero_pays_zero(guided):
    model = linear_csf(GuidedCSF if guided else CSF, gamma=0.5)
    states = th.tensor([[0.0, 0.0], [1.0, 0.0]])
    next_states = th.tensor([[1.0, 2.0], [0.0, 1.0]])  # phi(s') - phi(s) = (1, 2), (-1, 1)
    skills = th.tensor([[1.0, 0.0], [0.0, -1.0]])
    f = th.tensor([0.0, 0.5])
    batch = batch_of(states, skills, next_states, th.zeros(2, 2), f.tolist(), [0, 1])
    factor = f if guided else th.ones(2)
    features = th.tensor([[1.0, 2.0], [-1.0, 1.0]]) * factor.unsqueeze(-1)
    # psi_target^T z: transition 0: s'^T z = 1 vs -1 -> psi_2 = (-1, -2); transition 1: -1 vs 1 -> psi_1 = (0, 1)
    next_psi = th.tensor([[-1.0, -2.0], [0.0, 1.0]])
    target, got_features, scores = model.successor_feature_target(batch)
    th.testing.assert_close(got_features, features)
    th.testing.assert_close(target, features + 0.5 * next_psi)  # turn_off_dones: transition 1 bootstraps too
    model.turn_off_dones = False
    th.testing.assert_close(model.successor_feature_target(batch)[0], features + 0.5 * next_psi * th.tensor([[1.0], [0.0]]))
    rewards, scores = model.relabel_rewards(batch)
    th.testing.assert_close(rewards.squeeze(-1), (features * skills).sum(-1))  # f(s') (phi(s') - phi(s))^T z
    th.testing.assert_close(scores, factor)
    th.testing.assert_close(model.q_values([th.tensor([[1.0, 2.0]]), th.tensor([[0.0, 3.0]])], th.tensor([[1.0, 1.0]])), th.tensor([[3.0]]))
    if guided:
        assert rewards[0].item() == 0.0 and got_features[0].abs().sum().item() == 0.0  # f = 0 adds nothing
        th.testing.assert_close(model.phi_objective_weights(batch), f)
    else:
        assert model.phi_objective_weights(batch) is None


def test_careless_inputs_get_clear_errors():
    with pytest.raises(ValueError, match="no '?score"):  # refused at construction or at the first stored step
        tiny_fog(point_env(), algorithm=GuidedCSF).learn(200)
    with pytest.raises(ValueError, match="discrete skills are not supported"):
        tiny_fog(point_env(discrete=True, score=point_north()), algorithm=CSF)
    with pytest.raises(TypeError, match="FoGWrapper"):
        CSF("MlpPolicy", gym.make("sb3_fog/PointNav-v0"))
    assert not issubclass(GuidedCSF, FoG) and GuidedCSF.phi_objective_weights is FoG.phi_objective_weights


@pytest.mark.parametrize("algorithm", [CSF, GuidedCSF])
def test_learns_on_point_env_and_round_trips(tmp_path, algorithm):
    env = point_env(score=point_north())
    model = tiny_fog(env, algorithm=algorithm, learning_starts=100, num_negatives=16)
    start = [parameter.detach().clone() for parameter in model.phi.parameters()]
    model.learn(400)
    assert model.logger.name_to_value["train/n_updates"] > 0
    assert any(not th.equal(a, b) for a, b in zip(start, model.phi.parameters()))  # phi trained
    assert model.phi.log_lambda.item() == pytest.approx(math.log(30.0))  # no dual step
    model.save(tmp_path / "model")
    loaded = algorithm.load(tmp_path / "model", device="cpu")
    assert type(loaded.phi) is ContrastivePhi and loaded.phi.num_negatives == 16
    assert all(q_net[-1].out_features == 2 for q_net in loaded.critic_target.q_networks)
    saved, restored = state_of(model), state_of(loaded)
    assert saved.keys() == restored.keys()
    for key in saved:
        th.testing.assert_close(restored[key], saved[key], msg=key)
    other = CSF if algorithm is GuidedCSF else GuidedCSF
    with pytest.raises(ValueError, match="load it with"):
        other.load(tmp_path / "model", device="cpu")
    loaded.set_env(point_env(score=point_north()))
    loaded.learn(100, reset_num_timesteps=False)
    assert loaded.logger.name_to_value["train/n_updates"] > model.logger.name_to_value["train/n_updates"]


@pytest.mark.parametrize("algorithm", [CSF, GuidedCSF])
def test_learns_from_pixels_with_an_encoder_per_network_and_round_trips(tmp_path, algorithm):
    from sb3_fog import SkillEnv
    from sb3_fog.csf import CSFMultiInputPolicy
    from sb3_fog.envs import PIXEL_POINT_FLOOR_ID
    from sb3_fog.scores import pixel_point_north_floor

    def make():
        return SkillEnv(gym.make(PIXEL_POINT_FLOOR_ID, size=16), skill_dim=2, score=pixel_point_north_floor())

    model = algorithm("MultiInputPolicy", make(), learning_starts=100, batch_size=16, gradient_steps=2, num_negatives=8,
                      policy_kwargs={"net_arch": [16, 16], "features_extractor_kwargs": {"channels": (4,)}},
                      phi_net_arch=(16, 16), phi_cnn_channels=(4,), seed=0, device="cpu")
    assert isinstance(model.policy, CSFMultiInputPolicy)
    encoders = {id(model.critic.features_extractor), *map(id, model.critic.extra_extractors), id(model.actor.features_extractor)}
    assert len(encoders) == 3  # each twin critic and the actor have their own CNN, as in METRA
    start = [parameter.detach().clone() for parameter in model.phi.parameters()]
    model.learn(200)
    assert model.logger.name_to_value["train/n_updates"] > 0
    assert any(not th.equal(a, b) for a, b in zip(start, model.phi.parameters()))  # phi trained, on frames
    batch = model.replay_buffer.sample(4)
    psis = model.critic(batch.observations, batch.actions)
    assert [psi.shape for psi in psis] == [(4, 2), (4, 2)]  # successor features in R^D, D = skill dim
    model.save(tmp_path / "model")
    loaded = algorithm.load(tmp_path / "model", device="cpu")
    assert isinstance(loaded.policy, CSFMultiInputPolicy)
    for saved, restored in zip(model.critic(batch.observations, batch.actions), loaded.critic(batch.observations, batch.actions)):
        th.testing.assert_close(restored, saved)
