"""OnlinePhiTrainer: the stock path's one phi trainer (memory + minibatch phi steps)."""

import numpy as np
import pytest
import torch as th

from sb3_fog.online_phi import OnlinePhiTrainer, TransitionMemory, derived_seed, seeded_phi_weights
from sb3_fog.phi import MetraPhi


def filled(trainer, n, score=1.0):
    for i in range(n):
        trainer.add(np.array([i, 0.0]), np.array([i + 1.0, 0.5]), np.array([0.6, 0.8]), score=score)


def test_no_phi_step_before_learning_starts_then_gradient_steps_each():
    trainer = OnlinePhiTrainer(MetraPhi(2, 2, net_arch=(8,)), batch_size=4, learning_starts=6, gradient_steps=3, seed=0)
    filled(trainer, 5)
    assert not trainer.ready and trainer.train() == [] and trainer.last_stats == {}
    filled(trainer, 1)
    stats = trainer.train()
    assert len(stats) == 3 and trainer.last_stats is stats[-1]


def test_learning_starts_is_at_least_a_batch():
    assert OnlinePhiTrainer(MetraPhi(2, 2, net_arch=(8,)), batch_size=32, learning_starts=0).learning_starts == 32


def test_the_same_seed_trains_the_same_phi_and_scores_weigh_the_objective():
    def trained(seed, weighted=True, score=0.0):
        th.manual_seed(0)
        trainer = OnlinePhiTrainer(MetraPhi(2, 2, net_arch=(8,)), batch_size=4, learning_starts=4, seed=seed,
                                   weighted_objective=weighted)
        filled(trainer, 8, score=score)
        trainer.train()
        return trainer.phi.net[0].weight.detach().clone()

    assert th.equal(trained(0), trained(0))
    assert not th.equal(trained(0, weighted=True), trained(0, weighted=False))  # f = 0 drops the skill term


def test_reseed_is_in_place_and_fits_checks_the_memory():
    phi = MetraPhi(2, 2, net_arch=(8,))
    trainer = OnlinePhiTrainer(phi, buffer_size=10)
    generator = trainer.rng
    assert not trainer.seeded
    trainer.reseed(5)
    assert trainer.rng is generator and trainer.seeded
    assert generator.integers(100) == np.random.default_rng(5).integers(100)
    assert trainer.fits(phi, 10) and not trainer.fits(phi, 11) and not trainer.fits(MetraPhi(3, 2, net_arch=(8,)), 10)


def test_careless_settings_are_refused():
    phi = MetraPhi(2, 2, net_arch=(8,))
    with pytest.raises(ValueError, match="batch_size"):
        OnlinePhiTrainer(phi, batch_size=0)
    with pytest.raises(ValueError, match="gradient_steps"):
        OnlinePhiTrainer(phi, gradient_steps=-1)
    with pytest.raises(ValueError, match="capacity"):
        TransitionMemory(0, 2, 2)


def test_seeded_phi_weights_is_in_place_repeatable_and_leaves_torch_alone():
    phi = MetraPhi(2, 2, net_arch=(8,))
    th.manual_seed(7)
    expected = th.rand(1)
    th.manual_seed(7)
    seeded_phi_weights(phi, 3)
    assert th.equal(th.rand(1), expected)
    first = phi.net[0].weight.detach().clone()
    other = MetraPhi(2, 2, net_arch=(8,))
    seeded_phi_weights(other, 3)
    assert th.equal(other.net[0].weight, first)
    assert derived_seed(0, 1) != derived_seed(0, 2) and derived_seed(0, 1) == derived_seed(0, 1)
