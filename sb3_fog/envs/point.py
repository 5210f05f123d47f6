"""A cheap 2-D point-navigation environment for fast tests and demos."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces


class PointNavEnv(gym.Env):
    """A point on an open plane: the observation is its position ``[x, y]``.

    An action ``a`` in ``[-1, 1]^2`` moves the point by ``max_step * a``; the start is the origin plus
    uniform noise of ``start_noise``. There is no task reward (0) and no termination: the registered id
    ``sb3_fog/PointNav-v0`` ends episodes after 50 steps. METRA's temporal-distance constraint lets
    phi move by at most ~1 per step, so with ``max_step = 1`` a skill can reach about 50 cells of
    1x1 in one episode: coverage differences between methods show after a few minutes of CPU.

    Example::

        >>> env = PointNavEnv()
        >>> obs, _ = env.reset(seed=0)
        >>> obs, reward, terminated, truncated, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
        >>> float(round(info["x_position"] - obs[0], 6)), reward
        (0.0, 0.0)

    :param max_step: the largest move per step along each axis.
    :param start_noise: half-width of the uniform noise of the start position.
    """

    metadata = {"render_modes": []}

    def __init__(self, max_step: float = 1.0, start_noise: float = 0.1) -> None:
        if max_step <= 0:
            raise ValueError(f"max_step must be > 0, got {max_step}")
        self.max_step = float(max_step)
        self.start_noise = float(start_noise)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(2,), dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self._position = np.zeros(2, dtype=np.float32)

    def _info(self) -> dict[str, Any]:
        return {"x_position": float(self._position[0]), "y_position": float(self._position[1])}

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        noise = self.np_random.uniform(-self.start_noise, self.start_noise, size=2)
        self._position = noise.astype(np.float32)
        return self._position.copy(), self._info()

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        action = np.clip(np.asarray(action, dtype=np.float32), -1.0, 1.0)
        if action.shape != (2,):
            raise ValueError(f"PointNavEnv takes actions of shape (2,), got {action.shape}")
        self._position = (self._position + self.max_step * action).astype(np.float32)
        return self._position.copy(), 0.0, False, False, self._info()
