import math

import numpy as np
import pytest
import torch as th

from sb3_fog.phi import MetraPhi, metra_losses


def test_losses_match_hand_computed_values():
    phi_s = th.tensor([[0.0, 0.0], [0.0, 0.0]])
    phi_next = th.tensor([[1.0, 2.0], [0.1, 0.0]])
    z = th.tensor([[1.0, 0.0], [0.0, 1.0]])
    log_lambda = th.tensor(math.log(2.0), requires_grad=True)
    losses = metra_losses(phi_s, phi_next, z, log_lambda, slack=1e-3)
    # rewards: (phi' - phi) . z
    np.testing.assert_allclose(losses.skill_reward.numpy(), [1.0, 0.0])
    # penalty = min(eps, 1 - MEAN over dims of squared delta): 1 - 2.5 = -1.5; 1 - 0.005 -> clipped to 1e-3
    np.testing.assert_allclose(losses.penalty.detach().numpy(), [-1.5, 1e-3], rtol=1e-6)
    # phi loss = -mean(r + lambda * penalty) = -mean(1 - 3, 0 + 0.002)
    np.testing.assert_allclose(losses.phi_loss.item(), -np.mean([1.0 - 3.0, 0.002]), rtol=1e-6)
    # lambda loss = log_lambda * mean(penalty)
    np.testing.assert_allclose(losses.lambda_loss.item(), math.log(2.0) * np.mean([-1.5, 1e-3]), rtol=1e-6)


def test_lambda_is_detached_in_phi_loss_and_penalty_in_lambda_loss():
    phi_s = th.zeros(3, 2, requires_grad=True)
    phi_next = th.ones(3, 2) * 2
    log_lambda = th.tensor(1.0, requires_grad=True)
    losses = metra_losses(phi_s, phi_next, th.ones(3, 2), log_lambda)
    (grad_lambda,) = th.autograd.grad(losses.phi_loss, log_lambda, allow_unused=True)
    assert grad_lambda is None
    (grad_phi,) = th.autograd.grad(losses.lambda_loss, phi_s, allow_unused=True)
    assert grad_phi is None
    # d lambda_loss / d log_lambda = mean(penalty) = 1 - 4 = -3 (violated -> lambda grows on descent)
    (grad,) = th.autograd.grad(losses.lambda_loss, log_lambda)
    assert float(grad) == pytest.approx(-3.0)


def test_lambda_step_follows_the_constraint():
    th.manual_seed(0)
    phi = MetraPhi(2, 2, net_arch=(8,), learning_rate=1e-4, initial_lambda=30.0)
    assert phi.lambda_value == pytest.approx(30.0, rel=1e-6)
    start = phi.log_lambda.item()
    # s' far from s: ||phi(s') - phi(s)|| is large -> penalty < 0 -> log lambda rises by one Adam step (= lr)
    with th.no_grad():
        phi.net[-1].weight.mul_(0).add_(th.ones(2, 8) * 50)
    states, next_states = th.zeros(16, 2), th.ones(16, 2) * 10
    stats = phi.update(states, next_states, th.ones(16, 2) / math.sqrt(2))
    assert stats["penalty"] < 0
    assert phi.log_lambda.item() - start == pytest.approx(1e-4, abs=1e-6)
    # satisfied constraint (identical states): penalty = eps > 0 -> log lambda falls by one step
    # (a fresh phi: Adam's momentum would carry the previous step)
    phi = MetraPhi(2, 2, net_arch=(8,), learning_rate=1e-4, initial_lambda=30.0)
    stats = phi.update(states, states, th.ones(16, 2) / math.sqrt(2))
    assert stats["penalty"] == pytest.approx(1e-3)
    assert phi.log_lambda.item() - start == pytest.approx(-1e-4, abs=1e-6)


def test_phi_learns_to_align_with_skills_under_the_constraint():
    th.manual_seed(0)
    phi = MetraPhi(2, 2, net_arch=(32, 32), learning_rate=1e-3)
    rng = np.random.default_rng(0)
    for _ in range(300):
        states = th.as_tensor(rng.uniform(-5, 5, (128, 2)), dtype=th.float32)
        directions = th.as_tensor(rng.standard_normal((128, 2)), dtype=th.float32)
        directions = directions / directions.norm(dim=1, keepdim=True)
        stats = phi.update(states, states + directions, directions)
    # aligned moves of length 1 give a positive reward close to the constraint's bound
    assert 0.5 < stats["skill_reward"] < 1.5


def test_lsd_variant_has_no_dual_and_is_spectrally_normalised():
    th.manual_seed(0)
    phi = MetraPhi(3, 2, net_arch=(16,), use_dual=False, spectral_normalization=True)
    before = phi.log_lambda.item()
    phi.update(th.zeros(8, 3), th.ones(8, 3) * 5, th.ones(8, 2))
    assert phi.log_lambda.item() == before
    x, y = th.randn(64, 3), th.randn(64, 3)
    with th.no_grad():
        phi.eval()
        ratio = (phi(x) - phi(y)).norm(dim=1) / (x - y).norm(dim=1)
    assert float(ratio.max()) <= 1.0 + 1e-3


def test_initial_lambda_must_be_positive():
    with pytest.raises(ValueError, match="initial_lambda"):
        MetraPhi(2, 2, initial_lambda=0.0)


def test_weights_reweight_only_the_skill_reward_in_phis_objective():
    # FoG's phi objective (appendix A, eq. dsd_fog_1): f(s') r_skill + lambda * penalty. A transition with
    # f = 0 must contribute only its constraint term to phi's gradient.
    th.manual_seed(0)
    rng = np.random.default_rng(0)
    states = th.as_tensor(rng.standard_normal((6, 3)), dtype=th.float32)
    next_states = states + th.as_tensor(rng.standard_normal((6, 3)), dtype=th.float32)
    skills = th.nn.functional.normalize(th.as_tensor(rng.standard_normal((6, 2)), dtype=th.float32), dim=1)
    weights = th.tensor([1.0, 0.0, 0.5, 0.0, 1.0, 0.25])

    def gradient(phi, loss_fn):
        phi.zero_grad()
        loss_fn().backward()
        return th.cat([p.grad.flatten() for p in phi.net.parameters()])

    phi = MetraPhi(3, 2, net_arch=(16,), slack=1e-3)
    with th.no_grad():  # a phi that violates the constraint on some pairs, so the penalty term has a gradient
        phi.net[-1].weight.mul_(4.0)
    weighted = gradient(phi, lambda: phi.losses(states, next_states, skills, weights).phi_loss)

    def by_hand():
        phi_s, phi_next = phi(states), phi(next_states)
        delta = phi_next - phi_s
        penalty = th.clamp(1.0 - delta.pow(2).mean(-1), max=1e-3)
        return -(weights * (delta * skills).sum(-1) + 30.0 * penalty).mean()

    th.testing.assert_close(weighted, gradient(phi, by_hand), rtol=1e-4, atol=1e-5)  # lambda = exp(log 30)
    # the f = 0 transitions: their skills (the reward term) do not move phi's gradient, only their constraint does
    zero = weights == 0
    other_skills = skills.clone()
    other_skills[zero] = -skills[zero]
    th.testing.assert_close(gradient(phi, lambda: phi.losses(states, next_states, other_skills, weights).phi_loss), weighted)
    other_skills = skills.clone()
    other_skills[~zero] = -skills[~zero]
    assert not th.allclose(gradient(phi, lambda: phi.losses(states, next_states, other_skills, weights).phi_loss), weighted)
    # ... while moving their next states (the constraint term) does
    far = next_states.clone()
    far[zero] = far[zero] * 3.0
    assert not th.allclose(gradient(phi, lambda: phi.losses(states, far, skills, weights).phi_loss), weighted)
    # and without weights it is METRA's objective, which differs from the weighted one here
    unweighted = gradient(phi, lambda: phi.losses(states, next_states, skills).phi_loss)
    assert not th.allclose(unweighted, weighted)
    # weights of ones are METRA's objective exactly
    th.testing.assert_close(gradient(phi, lambda: phi.losses(states, next_states, skills, th.ones(6)).phi_loss), unweighted)
    # the reported skill reward stays unweighted; the objective's reward is weighted
    losses = phi.losses(states, next_states, skills, weights)
    th.testing.assert_close(losses.objective_reward, weights * losses.skill_reward)


def test_phi_is_xavier_uniform_with_zero_biases_like_metra():
    phi = MetraPhi(18, 4, net_arch=(1024, 1024))
    linears = [layer for layer in phi.net if isinstance(layer, th.nn.Linear)]
    for layer in linears:
        fan_out, fan_in = layer.weight.shape
        bound = math.sqrt(6.0 / (fan_in + fan_out))
        assert float(layer.weight.detach().abs().max()) <= bound
        assert float(layer.weight.detach().abs().max()) > 0.95 * bound  # uniform up to the bound, not PyTorch's smaller one
        assert th.count_nonzero(layer.bias) == 0
    # PyTorch's default (kaiming-uniform, a = sqrt(5)): bound 1 / sqrt(fan_in), biases not zero
    default = MetraPhi(18, 4, net_arch=(1024, 1024), xavier_init=False)
    first = default.net[0]
    assert float(first.weight.detach().abs().max()) <= 1 / math.sqrt(18) + 1e-6 and th.count_nonzero(first.bias) > 0


def test_spectral_normalisation_covers_the_pixel_encoder():
    phi = MetraPhi((9, 64, 64), 2, net_arch=(16,), use_dual=False, spectral_normalization=True)
    layers = [m for m in phi.net.modules() if isinstance(m, (th.nn.Conv2d, th.nn.Linear))]
    assert sum(isinstance(m, th.nn.Conv2d) for m in layers) == 4
    assert all(th.nn.utils.parametrize.is_parametrized(m, "weight") for m in layers)


def _trained_phi(**kwargs) -> MetraPhi:
    phi = MetraPhi(3, 2, net_arch=(16,), **kwargs)
    generator = th.Generator().manual_seed(0)
    for _ in range(3):
        phi.update(th.randn(8, 3, generator=generator), th.randn(8, 3, generator=generator), th.randn(8, 2, generator=generator),
                   weights=th.rand(8, generator=generator))
    return phi


@pytest.mark.parametrize("spectral_normalization", [False, True])
def test_pickle_and_deepcopy_keep_weights_lambda_and_optimiser_states(spectral_normalization):
    import copy
    import pickle

    phi = _trained_phi(spectral_normalization=spectral_normalization, learning_rate=3e-4, dual_learning_rate=1e-3)
    state = th.random.get_rng_state()
    copies = [pickle.loads(pickle.dumps(phi)), copy.deepcopy(phi)]
    assert th.equal(state, th.random.get_rng_state())  # rebuilding draws no global random numbers
    batch = th.ones(8, 3), th.zeros(8, 3), th.ones(8, 2) / 2**0.5
    expected = phi.update(*batch)
    for twin in copies:
        assert twin.optimizer.param_groups[0]["lr"] == 3e-4 and twin.lambda_optimizer.param_groups[0]["lr"] == 1e-3
        # the same next step: same weights, same Adam moments and step counts, same lambda
        assert twin.update(*batch) == expected
        assert all(a.data_ptr() != b.data_ptr() for a, b in zip(twin.parameters(), phi.parameters()))


def test_pickled_phi_holds_cpu_tensors_and_loads_without_the_saved_device(monkeypatch):
    import pickle

    from sb3_fog import phi as phi_module

    phi = _trained_phi()
    rebuild, (cls, init_kwargs, state, device) = phi.__reduce__()
    tensors = [value for value in state["module"].values()]
    assert all(tensor.device.type == "cpu" for tensor in tensors) and device == "cpu"
    # A phi pickled on a GPU machine: the device string says cuda; without CUDA it lands on the CPU.
    monkeypatch.setattr(th.cuda, "is_available", lambda: False)
    restored = rebuild(cls, init_kwargs, state, "cuda:0")
    assert restored.log_lambda.device.type == "cpu" and restored.lambda_value == phi.lambda_value
    assert phi_module._available("cuda:1") == th.device("cpu")
    assert pickle.loads(pickle.dumps(restored)).lambda_value == phi.lambda_value


def test_fast_tanh_is_tanh_within_a_few_ulps_with_tanhs_gradient():
    from sb3_fog.networks import FastTanh

    inputs = th.cat([th.randn(4096) * 3.0, th.tensor([0.0, 1e-8, -1e-8, 20.0, -20.0, 100.0, -100.0])])
    inputs.requires_grad_(True)
    outputs = FastTanh()(inputs)
    assert (outputs - th.tanh(inputs)).abs().max().item() < 5e-7
    assert outputs.min().item() >= -1.0 and outputs.max().item() <= 1.0
    (grad,) = th.autograd.grad(outputs.sum(), inputs)
    (reference,) = th.autograd.grad(th.tanh(inputs).sum(), inputs)
    assert (grad - reference).abs().max().item() < 1e-6
    doubles = th.randn(8, dtype=th.float64, requires_grad=True)
    assert th.autograd.gradcheck(FastTanh(), (doubles,))


def test_a_model_with_fast_tanh_trains_saves_and_loads(tmp_path):
    import gymnasium as gym
    from conftest import tiny_fog

    from sb3_fog import METRA, FoGWrapper
    from sb3_fog.networks import FastTanh

    env = FoGWrapper(gym.make("sb3_fog/PointNav-v0", max_episode_steps=20), skill_dim=2)
    model = tiny_fog(env, algorithm=METRA, policy_kwargs={"net_arch": [16, 16], "actor_activation_fn": FastTanh})
    assert any(isinstance(module, FastTanh) for module in model.actor.modules())
    model.learn(160)
    model.save(tmp_path / "model.zip")
    loaded = METRA.load(tmp_path / "model.zip", env=env)
    assert any(isinstance(module, FastTanh) for module in loaded.actor.modules())
    observation, _ = env.reset(seed=0)
    assert np.array_equal(model.predict(observation, deterministic=True)[0], loaded.predict(observation, deterministic=True)[0])
