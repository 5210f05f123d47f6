import gymnasium as gym
import numpy as np
import torch as th
from conftest import tiny_fog

from sb3_fog import LSD, FoGWrapper


def test_lsd_phi_is_1_lipschitz_and_has_no_dual(tmp_path):
    env = FoGWrapper(gym.make("sb3_fog/HalfCheetah-v0", max_episode_steps=50), skill_dim=2, phi_net_arch=(8,))
    model = tiny_fog(env, algorithm=LSD)
    start_lambda = model.phi.log_lambda.item()
    model.learn(600)
    assert model.phi.log_lambda.item() == start_lambda  # no dual step
    rng = np.random.default_rng(0)
    x = th.as_tensor(rng.standard_normal((512, 18)) * 3, dtype=th.float32)
    y = x + th.as_tensor(rng.standard_normal((512, 18)), dtype=th.float32)
    model.phi.eval()
    with th.no_grad():
        ratio = (model.phi(x) - model.phi(y)).norm(dim=1) / (x - y).norm(dim=1)
    assert float(ratio.max()) <= 1.0 + 1e-3
    model.save(tmp_path / "lsd")
    loaded = LSD.load(tmp_path / "lsd", device="cpu")
    loaded.phi.eval()
    with th.no_grad():
        th.testing.assert_close(loaded.phi(x), model.phi(x))


def test_guided_lsd_re_weights_reward_and_phi_as_fog_and_stays_1_lipschitz(tmp_path):
    from sb3_fog import FoG, GuidedLSD
    from sb3_fog.scores import point_north

    assert GuidedLSD.transition_scores is FoG.transition_scores
    assert GuidedLSD.phi_objective_weights is FoG.phi_objective_weights and not issubclass(GuidedLSD, FoG)
    env = FoGWrapper(gym.make("sb3_fog/PointNav-v0", max_episode_steps=20), skill_dim=2, score=point_north())
    model = tiny_fog(env, algorithm=GuidedLSD, phi_net_arch=(8,))
    model.learn(300)
    batch = model.replay_buffer.sample(64)
    scores = batch.scores.squeeze(-1)
    assert {0.0, 1.0} >= set(scores.unique().tolist())
    rewards, used = model.relabel_rewards(batch)
    assert th.equal(used, scores) and th.all(rewards.squeeze(-1)[scores == 0.0] == 0.0)
    assert th.equal(model.phi_objective_weights(batch), scores)
    assert model.phi.log_lambda.item() == tiny_fog(env, algorithm=GuidedLSD, phi_net_arch=(8,)).phi.log_lambda.item()
    model.save(tmp_path / "guided_lsd")
    loaded = GuidedLSD.load(tmp_path / "guided_lsd", device="cpu")
    assert type(loaded) is GuidedLSD and loaded.weighted_phi_objective
