import os

os.environ.setdefault("MUJOCO_GL", "egl")  # headless rendering, before anything imports mujoco

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
import torch as th  # noqa: E402
from stable_baselines3.common.callbacks import BaseCallback  # noqa: E402

import sb3_fog  # noqa: E402, F401  (registers the env ids)
from sb3_fog import FoG, FoGWrapper  # noqa: E402
from sb3_fog.scores import StateScore  # noqa: E402

th.set_num_threads(1)

TINY = {"policy_kwargs": {"net_arch": [32, 32]}, "phi_net_arch": (32, 32), "device": "cpu"}


@pytest.fixture
def point_env():
    return FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, seed=0)


def tiny_fog(env, algorithm=FoG, **kwargs):
    """A FoG/METRA model small enough for unit tests."""
    options = {"learning_starts": 100, "batch_size": 32, "gradient_steps": 5, "seed": 0, **TINY, **kwargs}
    return algorithm("MlpPolicy", env, **options)


def every_state_desirable() -> StateScore:
    """f(s) = 1 for every state: FoG then trains as METRA does, on an env whose steps carry a score
    (FoG refuses steps without one)."""
    return StateScore(lambda state: True, name="every_state_desirable")


def random_states(n: int, dim: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).standard_normal((n, dim)).astype(np.float32)


class Killed(Exception):
    """Raised by :class:`KillAt`: a training process killed there."""


class KillAt(BaseCallback):
    """Simulates a kill at env step ``at`` (raises :class:`Killed`)."""

    def __init__(self, at: int) -> None:
        super().__init__()
        self.at = at

    def _on_step(self) -> bool:
        if self.num_timesteps == self.at:
            raise Killed
        return True
