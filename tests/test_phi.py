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
