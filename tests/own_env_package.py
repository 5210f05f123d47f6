"""An env that sb3_fog does not ship, registered under its own namespace as ``own/Walker-v0``.

Importing this module registers it, as a user's package would (``env.module: own_env_package`` in
a config, or ``env.id: own_env_package:own/Walker-v0``). sb3_fog has no layout or statistics for it.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

WALKER_ID = "own/Walker-v0"


class WalkerEnv(gym.Env):
    """A point that walks on a plane with momentum: observation ``[x, y, vx, vy]``, action a push in x and y."""

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, damping: float = 0.8) -> None:
        self.damping = damping
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(4,), dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self._state = np.zeros(4)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self._state = np.concatenate([self.np_random.uniform(-0.1, 0.1, size=2), np.zeros(2)])
        return self._state.astype(np.float32), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        velocity = self.damping * self._state[2:] + (1 - self.damping) * np.clip(action, -1.0, 1.0)
        self._state = np.concatenate([self._state[:2] + velocity, velocity])
        return self._state.astype(np.float32), 0.0, False, False, {}


if WALKER_ID not in gym.registry:
    gym.register(id=WALKER_ID, entry_point="own_env_package:WalkerEnv", max_episode_steps=25)
