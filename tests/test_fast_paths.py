"""The speed-ups of FoG's gradient step and collection compute what the plain versions compute."""

from __future__ import annotations

import gymnasium as gym
import pytest
import torch as th
from conftest import every_state_desirable, tiny_fog
from stable_baselines3.common.utils import polyak_update

from sb3_fog import FoGWrapper
from sb3_fog.fog.fog import frozen, polyak_update_all
from sb3_fog.metra.policies import fused_adam_kwargs
from sb3_fog.phi import MetraPhi


def point_model(**kwargs):
    return tiny_fog(FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, score=every_state_desirable()), **kwargs)


def test_actor_gradients_are_the_same_with_the_critics_frozen():
    model = point_model()
    obs = th.randn(16, model.observation_space.shape[0], generator=th.Generator().manual_seed(0))
    gradients = []
    for freeze in (False, True):
        model.actor.optimizer.zero_grad()
        model.critic.optimizer.zero_grad(set_to_none=True)
        th.manual_seed(1)
        actions, _ = model.actor.action_log_prob(obs)
        parameters = model._critic_parameters if freeze else []
        with frozen(parameters):
            q = th.min(th.cat(model.critic(obs, actions), dim=1), dim=1)[0]
        (-q.mean()).backward()
        gradients.append([p.grad.clone() for p in model.actor.parameters()])
        critic_grads = [p.grad for p in model.critic.parameters()]
        # frozen: no gradient for the critics' weights at all, and their flags are back
        assert all(g is None for g in critic_grads) == freeze
        assert all(p.requires_grad for p in model.critic.parameters())
    assert all(th.equal(a, b) for a, b in zip(*gradients))


def test_frozen_restores_the_flags_after_an_error():
    layer = th.nn.Linear(2, 2)
    layer.bias.requires_grad_(False)
    with pytest.raises(RuntimeError), frozen(list(layer.parameters())):
        assert not layer.weight.requires_grad
        raise RuntimeError("boom")
    assert layer.weight.requires_grad and not layer.bias.requires_grad


def test_multi_tensor_polyak_update_gives_sb3s_bits():
    generator = th.Generator().manual_seed(0)
    params = [th.randn(32, 32, generator=generator), th.randn(32, generator=generator)]
    expected = [th.randn(32, 32, generator=generator), th.randn(32, generator=generator)]
    got = [tensor.clone() for tensor in expected]
    for _ in range(5):
        polyak_update(params, expected, 0.005)
        polyak_update_all(params, got, 0.005)
    assert all(th.equal(a, b) for a, b in zip(expected, got))
    polyak_update_all([], [], 0.5)  # no batch-norm statistics: nothing to do
    with pytest.raises(ValueError, match="2 parameters but 1 targets"):
        polyak_update_all(params, got[:1], 0.005)


def test_training_mode_is_still_switched_when_it_differs():
    model = point_model()
    policy = model.policy
    policy.set_training_mode(False)
    assert not policy.training and not policy.actor.training and not policy.critic.training
    policy.actor.train(True)  # someone flipped a part by hand: the next call must set it again
    policy.set_training_mode(False)
    assert not policy.actor.training and not any(module.training for module in policy.actor.modules())
    policy.set_training_mode(True)
    assert all(module.training for part in (policy.actor, policy.critic) for module in part.modules())


def test_adam_is_fused_unless_the_caller_chooses():
    model = point_model()
    assert model.actor.optimizer.defaults["fused"] and model.critic.optimizer.defaults["fused"]
    assert model.phi.optimizer.defaults["fused"] and not model.phi.lambda_optimizer.defaults["fused"]
    plain = point_model(policy_kwargs={"net_arch": [16], "optimizer_kwargs": {"fused": False}})
    assert not plain.actor.optimizer.defaults["fused"]
    assert fused_adam_kwargs(th.optim.Adam, {"foreach": True}) == {"foreach": True}
    assert fused_adam_kwargs(th.optim.SGD, None) == {}


def test_fused_adam_follows_the_plain_one_within_rounding():
    results = []
    for fused in (False, True):
        th.manual_seed(0)
        phi = MetraPhi(3, 2, net_arch=(32, 32), fused_adam=fused)
        generator = th.Generator().manual_seed(1)
        for _ in range(50):
            phi.update(th.randn(64, 3, generator=generator), th.randn(64, 3, generator=generator),
                       th.randn(64, 2, generator=generator))
        results.append([p.detach().clone() for p in phi.parameters()])
    for plain, fused in zip(*results):
        th.testing.assert_close(fused, plain, rtol=1e-5, atol=1e-6)


def test_phi_statistics_as_tensors_equal_the_floats():
    phi_a, phi_b = (MetraPhi(3, 2, net_arch=(8,)) for _ in range(2))
    phi_b.load_state_dict(phi_a.state_dict())
    batch = th.ones(4, 3), th.zeros(4, 3), th.ones(4, 2)
    floats = phi_a.update(*batch)
    tensors = phi_b.update(*batch, as_tensors=True)
    assert all(isinstance(value, th.Tensor) and value.ndim == 0 for value in tensors.values())
    assert {key: value.item() for key, value in tensors.items()} == floats


def test_training_logs_the_means_of_the_steps():
    model = point_model()
    model.learn(300)
    values = model.logger.name_to_value
    assert isinstance(values["train/actor_loss"], float) and values["train/lambda"] == pytest.approx(model.phi.lambda_value, rel=1e-3)


def test_bf16_layers_keep_the_state_dict_and_approximate_fp32(monkeypatch):
    from sb3_fog.metra import policies

    monkeypatch.setattr(policies, "cpu_has_bf16", lambda: True)  # the wrapper runs anywhere; speed needs the CPU
    plain = point_model(policy_kwargs={"net_arch": [64, 64]})
    fast = point_model(policy_kwargs={"net_arch": [64, 64], "bf16_matmuls": True})
    assert isinstance(fast.actor.latent_pi, policies.AutocastSequential)
    assert all(isinstance(q, policies.AutocastSequential) for q in fast.critic.q_networks)
    assert fast.critic.qf0 is fast.critic.q_networks[0] and fast.critic_target.qf1 is fast.critic_target.q_networks[1]
    assert plain.policy.state_dict().keys() == fast.policy.state_dict().keys()
    fast.policy.load_state_dict(plain.policy.state_dict())
    obs = th.randn(32, plain.observation_space.shape[0], generator=th.Generator().manual_seed(0))
    actions = th.rand(32, 2) * 2 - 1
    q_plain, q_fast = plain.critic(obs, actions)[0], fast.critic(obs, actions)[0]
    assert q_fast.dtype == th.float32
    th.testing.assert_close(q_fast, q_plain, rtol=0.05, atol=0.02)
    mean_plain = plain.actor(obs, deterministic=True)
    mean_fast = fast.actor(obs, deterministic=True)
    th.testing.assert_close(mean_fast, mean_plain, rtol=0.05, atol=0.02)
    assert fast.policy._get_constructor_parameters()["bf16_matmuls"] is True
    fast.learn(150)  # trains end to end


def test_bf16_is_refused_without_the_instructions(monkeypatch):
    from sb3_fog.metra import policies

    monkeypatch.setattr(policies, "cpu_has_bf16", lambda: False)
    monkeypatch.setattr(th.cuda, "is_available", lambda: False)
    with pytest.raises(ValueError, match="bf16 instructions"):
        point_model(policy_kwargs={"net_arch": [16], "bf16_matmuls": True})
