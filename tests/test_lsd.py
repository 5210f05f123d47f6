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
