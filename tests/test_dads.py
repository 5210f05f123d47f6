"""DADS as the METRA code runs it (--algo dads --inner 0 --unit_length 0 --dual_reg 0) and its FoG-guided variant."""

import math
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from conftest import tiny_fog
from stable_baselines3.common.vec_env import DummyVecEnv
from test_diayn import point_env, set_linear

from sb3_fog import DADS, FoG, GaussianSkills, GuidedDADS, SkillEnv
from sb3_fog.dads import SkillDynamics, sample_skills
from sb3_fog.scores import point_north
from sb3_fog.skills import ContinuousSkills, DiscreteSkills
from sb3_fog.wrappers import VecStateScoring

LOG_2PI = math.log(2 * math.pi)


def linear_dynamics(batch_norm: bool = False) -> SkillDynamics:
    """q(s' - s | s, z) = N(s + z, I) for 2-D states and skills: the mean reads [s, z] through W = [I I]."""
    dynamics = SkillDynamics(state_shape=2, skill_dim=2, net_arch=(), batch_norm=batch_norm)
    set_linear(dynamics.net[0], np.hstack([np.eye(2), np.eye(2)]), [0, 0])
    return dynamics


def gaussian_log_prob(x, mean):
    """log N(x; mean, I), summed over dims."""
    return float(sum(-0.5 * (a - b) ** 2 - 0.5 * LOG_2PI for a, b in zip(x, mean)))


def test_log_likelihood_by_hand():
    dynamics = linear_dynamics()
    states = th.tensor([[1.0, 0.0], [0.0, 2.0]])
    next_states = th.tensor([[2.0, 1.0], [0.5, 2.0]])
    skills = th.tensor([[0.5, 0.5], [0.0, 1.0]])
    # target s' - s = (1, 1) and (0.5, 0); mean s + z = (1.5, 0.5) and (0, 3)
    expected = th.tensor([gaussian_log_prob((1, 1), (1.5, 0.5)), gaussian_log_prob((0.5, 0), (0, 3))])
    th.testing.assert_close(dynamics.log_likelihood(states, next_states, skills), expected)
    losses = dynamics.losses(states, next_states, skills)
    th.testing.assert_close(losses.phi_loss, -expected.mean())
    weighted = dynamics.losses(states, next_states, skills, weights=th.tensor([0.0, 2.0]))
    th.testing.assert_close(weighted.phi_loss, -expected[1])  # -mean(w log q)
    assert float(losses.lambda_loss) == 0.0 and float(losses.penalty.abs().sum()) == 0.0


def test_batch_norm_train_and_eval_statistics():
    dynamics = SkillDynamics(state_shape=1, skill_dim=1, net_arch=())
    set_linear(dynamics.net[0], [[0.0, 0.0]], [0.0])  # mean 0: log q reads only the normalised target
    states = th.tensor([[0.0], [2.0]])
    next_states = th.tensor([[1.0], [5.0]])  # differences 1 and 3
    # evaluation mode before any step: running mean 0, var 1 -> targets (1, 3) / sqrt(1 + eps)
    eps = dynamics.target_norm.eps
    expected_eval = th.tensor([-0.5 / (1 + eps) - 0.5 * LOG_2PI, -4.5 / (1 + eps) - 0.5 * LOG_2PI])
    th.testing.assert_close(dynamics.log_likelihood(states, next_states, th.zeros(2, 1)), expected_eval)
    # training mode (the loss): batch mean 2, biased var 1 -> targets (-1, 1) / sqrt(1 + eps)
    log_q = dynamics.losses(states, next_states, th.zeros(2, 1)).skill_reward
    th.testing.assert_close(log_q, th.full((2,), -0.5 / (1 + eps) - 0.5 * LOG_2PI))
    # running statistics moved by momentum 0.01 (the unbiased batch var 2 for var)
    th.testing.assert_close(dynamics.target_norm.running_mean, th.tensor([0.02]))
    th.testing.assert_close(dynamics.target_norm.running_var, th.tensor([0.99 + 0.02]))
    th.testing.assert_close(dynamics.input_norm.running_mean, th.tensor([0.01]))


def test_dads_reward_by_hand():
    dynamics = linear_dynamics()
    states, next_states = th.tensor([[0.0, 0.0]]), th.tensor([[1.0, 0.0]])  # target (1, 0)
    skill = th.tensor([[1.0, 0.0]])  # mean (1, 0): the best fit
    alternatives = th.tensor([[[0.0, 0.0]], [[1.0, 1.0]]])  # L = 2: means (0, 0), (1, 1)
    log_q = gaussian_log_prob((1, 0), (1, 0))
    log_alt = [gaussian_log_prob((1, 0), (0, 0)), gaussian_log_prob((1, 0), (1, 1))]
    # iod/dads.py: log(L + 1) - log(1 + sum_i exp(log q_i - log q))
    expected = math.log(3) - math.log(1 + sum(math.exp(a - log_q) for a in log_alt))
    reward = dynamics.dads_reward(states, next_states, skill, alternatives)
    th.testing.assert_close(reward, th.tensor([expected]))
    # = log q - log of the marginal over the L + 1 skills, the skill's own included
    marginal = (math.exp(log_q) + sum(math.exp(a) for a in log_alt)) / 3
    assert reward.item() == pytest.approx(log_q - math.log(marginal), abs=1e-5)
    assert reward.item() > 0  # the skill explains the transition better than the prior's others


def test_prior_samples():
    th.manual_seed(0)
    one_hots = sample_skills(DiscreteSkills(3), 100)
    assert set(one_hots.sum(dim=1).tolist()) == {1.0} and set(one_hots.argmax(dim=1).tolist()) == {0, 1, 2}
    sphere = sample_skills(ContinuousSkills(3), 50)
    th.testing.assert_close(sphere.norm(dim=1), th.ones(50))
    gaussian = sample_skills(GaussianSkills(3), 20_000)
    assert abs(gaussian.mean().item()) < 0.03 and abs(gaussian.std().item() - 1) < 0.03


def batch_of(states, skills, next_states, scores, dones):
    """The fields of a replay minibatch that relabelling and the dynamics' weights read."""
    return SimpleNamespace(
        observations=th.cat([th.as_tensor(states), th.as_tensor(skills)], dim=1),
        next_observations=th.cat([th.as_tensor(next_states), th.as_tensor(skills)], dim=1),
        scores=th.as_tensor(scores).reshape(-1, 1),
        dones=th.as_tensor(dones, dtype=th.float32).reshape(-1, 1),
    )


@pytest.mark.parametrize("guided", [False, True])
def test_relabelled_reward_weights_and_f_zero_pays_zero(guided):
    env = point_env(unit_length=False, score=point_north())
    model = tiny_fog(env, algorithm=GuidedDADS if guided else DADS, phi_net_arch=(), num_alt_samples=7)
    assert isinstance(model.phi, SkillDynamics) and isinstance(model.skill_space, GaussianSkills)
    set_linear(model.phi.net[0], np.hstack([np.eye(2), np.eye(2)]), [0, 0])
    skills = th.tensor([[0.5, -1.0], [1.0, -1.0], [0.2, 0.3]])
    next_states = th.tensor([[0.5, -1.0], [1.0, -1.0], [0.0, 0.0]])
    f = th.tensor([0.0, 0.25, 1.0])
    batch = batch_of(th.zeros(3, 2), skills, next_states, f.tolist(), [0, 0, 1])
    th.manual_seed(3)
    alternatives = sample_skills(model.skill_space, 7 * 3).view(7, 3, 2)
    expected = model.phi.dads_reward(th.zeros(3, 2), next_states, skills, alternatives)
    th.manual_seed(3)
    rewards, scores = model.relabel_rewards(batch)
    factor = f if guided else th.ones(3)
    th.testing.assert_close(rewards.squeeze(-1), factor * expected)
    th.testing.assert_close(scores, factor)
    # the code's -sum((1 - d) log q) / sum(1 - d): weights (1 - d) B / sum(1 - d) = (1.5, 1.5, 0)
    mask_weights = th.tensor([1.5, 1.5, 0.0])
    th.testing.assert_close(model.phi_objective_weights(batch), factor * mask_weights)
    if guided:
        assert rewards[0].item() == 0.0  # f = 0: paid exactly nothing, whatever the dynamics say
        model.weighted_phi_objective = False
        th.testing.assert_close(model.phi_objective_weights(batch), mask_weights)


def test_masked_loss_is_the_codes_mean_over_non_terminal_transitions():
    model = tiny_fog(point_env(unit_length=False), algorithm=DADS, phi_net_arch=())
    model.phi.batch_norm = False
    set_linear(model.phi.net[0], np.hstack([np.eye(2), np.eye(2)]), [0, 0])
    states, next_states, skills = th.zeros(3, 2), th.tensor([[1.0, 0.0], [0.0, 2.0], [3.0, 3.0]]), th.zeros(3, 2)
    batch = batch_of(states, skills, next_states, [1.0, 1.0, 1.0], [0, 1, 0])
    log_q = model.phi.log_likelihood(states, next_states, skills)
    loss = model.phi.losses(states, next_states, skills, weights=model.phi_objective_weights(batch)).phi_loss
    th.testing.assert_close(loss, -(log_q[0] + log_q[2]) / 2)


def test_guided_dads_needs_a_score_and_inputs_are_checked():
    with pytest.raises(ValueError, match="no '?score"):  # refused at construction or at the first stored step
        tiny_fog(point_env(unit_length=False), algorithm=GuidedDADS).learn(200)
    batched = VecStateScoring(DummyVecEnv([lambda: point_env(unit_length=False)]), point_north())
    tiny_fog(batched, algorithm=GuidedDADS).learn(200)  # scored per batch of envs (the CLI's LLM scores): no error
    with pytest.raises(TypeError, match="FoGWrapper"):
        DADS("MlpPolicy", gym.make("sb3_fog/PointNav-v0"))
    with pytest.raises(ValueError, match="flat states"):
        SkillDynamics(state_shape=(3, 8, 8), skill_dim=2)
    # pixels: refused by name, before anything is built (a config says so in one line: the CLI's check)
    pixels = SkillEnv(gym.make("sb3_fog/PixelPointNav-v0", size=16), skill_dim=2, unit_length=False)
    with pytest.raises(ValueError, match="MultiInputPolicy"):
        DADS("MultiInputPolicy", pixels)
    from sb3_fog.experiments.config import ConfigError
    from sb3_fog.experiments.loading import load_config

    with pytest.raises(ConfigError, match="unknown policy 'MultiInputPolicy' for DADS"):
        load_config("configs/pixel_point_north.yaml", overrides=["method=dads"])
    with pytest.raises(ValueError, match="num_alt_samples"):
        tiny_fog(point_env(unit_length=False), algorithm=DADS, num_alt_samples=0)
    assert not issubclass(GuidedDADS, FoG) and GuidedDADS.transition_scores is FoG.transition_scores


def state_of(model):
    """Every network's and optimiser's state, as comparable tensors."""
    tensors = {}
    modules = {"actor": model.actor, "critic": model.critic, "critic_target": model.critic_target, "phi": model.phi}
    for name, module in modules.items():
        tensors.update({f"{name}.{key}": value for key, value in module.state_dict().items()})
    optimizers = {
        "actor.optimizer": model.actor.optimizer, "critic.optimizer": model.critic.optimizer,
        "ent_coef_optimizer": model.ent_coef_optimizer, "phi.optimizer": model.phi.optimizer,
    }
    for name, optimizer in optimizers.items():
        for index, state in optimizer.state_dict()["state"].items():
            tensors.update({f"{name}.{index}.{key}": th.as_tensor(value) for key, value in state.items()})
    tensors["log_ent_coef"] = model.log_ent_coef.detach()
    return tensors


@pytest.mark.parametrize(("algorithm", "discrete"), [(DADS, False), (GuidedDADS, True)])
def test_learns_on_point_env_and_round_trips(tmp_path, algorithm, discrete):
    env = point_env(discrete=discrete, unit_length=False, score=point_north())
    model = tiny_fog(env, algorithm=algorithm, learning_starts=100, num_alt_samples=10)
    start = [parameter.detach().clone() for parameter in model.phi.parameters()]
    model.learn(400)
    assert model.logger.name_to_value["train/n_updates"] > 0
    assert any(not th.equal(a, b) for a, b in zip(start, model.phi.parameters()))  # the dynamics trained
    assert model.phi.target_norm.running_var.ne(1.0).all()  # batch-norm statistics moved
    assert model.phi.log_lambda.item() == pytest.approx(math.log(30.0))  # no dual step
    model.save(tmp_path / "model")
    loaded = algorithm.load(tmp_path / "model", device="cpu")
    assert type(loaded.phi) is SkillDynamics and loaded.num_alt_samples == 10
    saved, restored = state_of(model), state_of(loaded)
    assert saved.keys() == restored.keys() and any("running_mean" in key for key in saved)
    for key in saved:
        th.testing.assert_close(restored[key], saved[key], msg=key)
    other = DADS if algorithm is GuidedDADS else GuidedDADS
    with pytest.raises(ValueError, match="load it with"):
        other.load(tmp_path / "model", device="cpu")
    loaded.set_env(point_env(discrete=discrete, unit_length=False, score=point_north()))
    loaded.learn(100, reset_num_timesteps=False)
    assert loaded.logger.name_to_value["train/n_updates"] > model.logger.name_to_value["train/n_updates"]
