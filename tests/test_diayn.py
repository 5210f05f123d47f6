"""DIAYN as the METRA code runs it (--inner 0 --unit_length 0 --dual_reg 0) and its FoG-guided variant."""

import math
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from conftest import tiny_fog

from sb3_fog import DIAYN, FoG, FoGWrapper, GaussianSkills, GuidedDIAYN
from sb3_fog.diayn import DIAYNPhi, skill_log_prior
from sb3_fog.scores import point_north
from sb3_fog.skills import ContinuousSkills, DiscreteSkills

LOG_2PI = math.log(2 * math.pi)


def point_env(**kwargs):
    return FoGWrapper(gym.make("sb3_fog/PointNav-v0", max_episode_steps=50), skill_dim=2, **kwargs)


def set_linear(layer: th.nn.Linear, weight, bias) -> None:
    with th.no_grad():
        layer.weight.copy_(th.as_tensor(weight, dtype=th.float32))
        layer.bias.copy_(th.as_tensor(bias, dtype=th.float32))


def discrete_phi() -> DIAYNPhi:
    """q(z|s') = softmax(W s'), W = [[1, 0], [0, 1], [1, 1]]: logits (1, 2, 3) at s' = (1, 2)."""
    phi = DIAYNPhi(state_shape=2, skill_dim=3, discrete=True, net_arch=())
    set_linear(phi.net[0], [[1, 0], [0, 1], [1, 1]], [0, 0, 0])
    return phi


def gaussian_phi() -> DIAYNPhi:
    """q(z|s') = N(s', 0.5^2 I)."""
    phi = DIAYNPhi(state_shape=2, skill_dim=2, discrete=False, net_arch=())
    set_linear(phi.net[0], np.eye(2), [0, 0])
    set_linear(phi.log_std_net[0], np.zeros((2, 2)), [math.log(0.5)] * 2)
    return phi


def test_discrete_log_likelihood_and_loss_by_hand():
    phi = discrete_phi()
    next_states = th.tensor([[1.0, 2.0], [1.0, 2.0]])
    skills = th.eye(3)[[2, 0]]
    log_z = math.log(math.e + math.e**2 + math.e**3)
    expected = th.tensor([3 - log_z, 1 - log_z])  # -cross_entropy(logits, argmax z), iod/metra.py
    th.testing.assert_close(phi.log_likelihood(next_states, skills), expected)
    # the centred one-hot of the reward (DiscreteSkills.reward_vector) has the same argmax
    centred = DiscreteSkills(3).reward_vector(skills)
    th.testing.assert_close(phi.skill_reward(th.zeros(2, 2), next_states, centred), expected)
    losses = phi.losses(th.zeros(2, 2), next_states, centred)
    th.testing.assert_close(losses.phi_loss, -expected.mean())  # loss_te = -rewards.mean() (dual_reg=0)
    weighted = phi.losses(th.zeros(2, 2), next_states, centred, weights=th.tensor([0.0, 1.0]))
    th.testing.assert_close(weighted.phi_loss, -expected[1] / 2)  # -mean(f log q)
    assert float(losses.penalty.abs().sum()) == 0.0 and float(losses.lambda_loss) == 0.0


def test_gaussian_log_likelihood_and_loss_by_hand():
    phi = gaussian_phi()
    next_states = th.tensor([[0.0, 0.0], [1.0, -1.0]])
    skills = th.tensor([[0.5, -1.0], [1.0, -1.0]])
    # sum over dims of -((z - mu) / sigma)^2 / 2 - log sigma - log(2 pi) / 2, sigma = 0.5
    expected = th.tensor([-0.5 * (1.0 + 4.0) - 2 * math.log(0.5) - LOG_2PI, -2 * math.log(0.5) - LOG_2PI])
    th.testing.assert_close(phi.log_likelihood(next_states, skills), expected)
    reference = th.distributions.Independent(th.distributions.Normal(next_states, 0.5), 1).log_prob(skills)
    th.testing.assert_close(phi.log_likelihood(next_states, skills), reference)
    th.testing.assert_close(phi.losses(th.zeros(2, 2), next_states, skills).phi_loss, -expected.mean())


def test_gaussian_std_is_clamped_at_min_std():
    phi = DIAYNPhi(state_shape=1, skill_dim=1, discrete=False, net_arch=(), min_std=1e-6)
    set_linear(phi.net[0], [[0.0]], [0.0])
    set_linear(phi.log_std_net[0], [[0.0]], [-50.0])
    expected = -math.log(1e-6) - 0.5 * LOG_2PI  # z = mu: only -log(min_std) - log(2 pi) / 2
    th.testing.assert_close(phi.log_likelihood(th.zeros(1, 1), th.zeros(1, 1)), th.tensor([expected]))


def test_log_priors():
    z = th.tensor([[0.6, -0.8]])
    th.testing.assert_close(skill_log_prior(DiscreteSkills(4), th.eye(4)[:1]), th.tensor([-math.log(4)]))
    th.testing.assert_close(skill_log_prior(GaussianSkills(2), z), th.tensor([-0.5 - LOG_2PI]))
    th.testing.assert_close(skill_log_prior(ContinuousSkills(2), z), th.tensor([-math.log(2 * math.pi)]))  # circle


def batch_of(states, skills, next_states, scores):
    """The fields of a replay minibatch that relabelling reads."""
    return SimpleNamespace(
        observations=th.cat([th.as_tensor(states), th.as_tensor(skills)], dim=1),
        next_observations=th.cat([th.as_tensor(next_states), th.as_tensor(skills)], dim=1),
        scores=th.as_tensor(scores).reshape(-1, 1),
    )


@pytest.mark.parametrize("guided", [False, True])
def test_relabelled_reward_by_hand_and_f_zero_pays_zero(guided):
    env = point_env(unit_length=False, score=point_north())
    model = tiny_fog(env, algorithm=GuidedDIAYN if guided else DIAYN, phi_net_arch=())
    assert isinstance(model.phi, DIAYNPhi) and isinstance(model.skill_space, GaussianSkills)
    set_linear(model.phi.net[0], np.eye(2), [0, 0])
    set_linear(model.phi.log_std_net[0], np.zeros((2, 2)), [math.log(0.5)] * 2)
    skills = th.tensor([[0.5, -1.0], [1.0, -1.0]])
    batch = batch_of(th.zeros(2, 2), skills, th.tensor([[0.0, 0.0], [1.0, -1.0]]), [0.0, 0.25])
    log_q = th.tensor([-0.5 * 5.0 - 2 * math.log(0.5) - LOG_2PI, -2 * math.log(0.5) - LOG_2PI])
    log_p = th.tensor([-0.5 * 1.25 - LOG_2PI, -0.5 * 2.0 - LOG_2PI])
    f = th.tensor([0.0, 0.25]) if guided else th.ones(2)
    rewards, scores = model.relabel_rewards(batch)
    th.testing.assert_close(rewards.squeeze(-1), f * (log_q - log_p))
    th.testing.assert_close(scores, f)
    if guided:
        assert rewards[0].item() == 0.0  # f = 0: paid exactly nothing, whatever q says
        th.testing.assert_close(model.phi_objective_weights(batch), f)
    else:
        assert model.phi_objective_weights(batch) is None  # the score is ignored, as in METRA
    model.subtract_log_prior = False  # the METRA code's reward: log q(z|s') alone
    th.testing.assert_close(model.relabel_rewards(batch)[0].squeeze(-1), f * log_q)


def test_guided_diayn_shares_fog_weighting_and_not_fogs_class():
    assert not issubclass(GuidedDIAYN, FoG) and not issubclass(DIAYN, FoG)
    assert GuidedDIAYN.transition_scores is FoG.transition_scores
    assert GuidedDIAYN.phi_objective_weights is FoG.phi_objective_weights


@pytest.mark.parametrize(("algorithm", "discrete"), [(DIAYN, True), (GuidedDIAYN, False)])
def test_learns_on_point_env_and_round_trips(tmp_path, algorithm, discrete):
    env = point_env(discrete=discrete, unit_length=False, score=point_north())
    model = tiny_fog(env, algorithm=algorithm, learning_starts=100, subtract_log_prior=True)
    start = [parameter.detach().clone() for parameter in model.phi.parameters()]
    model.learn(400)
    assert model.logger.name_to_value["train/n_updates"] > 0
    assert any(not th.equal(a, b) for a, b in zip(start, model.phi.parameters()))  # q trained
    assert model.phi.log_lambda.item() == pytest.approx(math.log(30.0))  # no dual step
    assert (model.phi.log_std_net is None) == discrete
    model.save(tmp_path / "model")
    loaded = algorithm.load(tmp_path / "model", device="cpu")
    assert type(loaded.phi) is DIAYNPhi and loaded.skill_space == model.skill_space
    states = th.as_tensor(np.random.default_rng(0).standard_normal((16, 2)), dtype=th.float32)
    skills = th.as_tensor(np.stack([model.skill_space.sample(np.random.default_rng(i)) for i in range(16)]))
    th.testing.assert_close(loaded.phi.log_likelihood(states, skills), model.phi.log_likelihood(states, skills))
    saved_state = model.phi.optimizer.state_dict()["state"]
    loaded_state = loaded.phi.optimizer.state_dict()["state"]
    assert saved_state.keys() == loaded_state.keys() and len(saved_state) == len(list(model.phi.net.parameters())) * (
        1 if discrete else 2
    )
    for key in saved_state:
        th.testing.assert_close(loaded_state[key]["exp_avg"], saved_state[key]["exp_avg"])
    other = DIAYN if algorithm is GuidedDIAYN else GuidedDIAYN
    with pytest.raises(ValueError, match="load it with"):
        other.load(tmp_path / "model", device="cpu")
    loaded.set_env(point_env(discrete=discrete, unit_length=False, score=point_north()))
    loaded.learn(100, reset_num_timesteps=False)
