"""Normalise the state part of ``[s, z]`` observations with fixed statistics (METRA's preset normaliser)."""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sb3_fog.envs.statistics import StateStatistics


class StateNormalization(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Replaces the state ``s`` of a :class:`~sb3_fog.wrappers.SkillObservation`'s ``[s, z]`` by ``(s - mean) / std``.

    The policy, the critics and phi then read normalised states, as in METRA (which fixes the
    statistics before training: a running normaliser would change phi's input under its feet and
    break the relabelling of old transitions). The skill is left alone, and ``info["state"]`` keeps
    the raw state, so scores and metrics are unaffected.

    Example::

        >>> import gymnasium as gym
        >>> from sb3_fog.envs.statistics import StateStatistics
        >>> from sb3_fog.skills import ContinuousSkills
        >>> from sb3_fog.wrappers import SkillObservation
        >>> env = SkillObservation(gym.make("sb3_fog/PointNav-v0"), ContinuousSkills(2))
        >>> env = StateNormalization(env, StateStatistics(mean=(0.0, 0.0), std=(2.0, 2.0)))
        >>> obs, info = env.reset(seed=0)
        >>> bool(np.allclose(obs[:2], info["state"] / 2.0))
        True

    :param env: an env whose observation is SkillObservation's flat ``[s, z]``.
    :param statistics: the per-dimension mean and std of ``s``.
    """

    def __init__(self, env: gym.Env, statistics: StateStatistics) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, statistics=statistics)
        gym.Wrapper.__init__(self, env)
        space = env.observation_space
        state_shape = env.get_wrapper_attr("state_shape")
        if not isinstance(space, spaces.Box) or len(state_shape) != 1:
            raise TypeError(f"StateNormalization needs flat [s, z] states; got observation space {space} (pixels are not normalised)")
        if statistics.dim != state_shape[0]:
            raise ValueError(f"the statistics have {statistics.dim} dims but the states have {state_shape[0]}")
        self.statistics = statistics
        self._state_dim = state_shape[0]
        self.observation_space = spaces.Box(low=self.normalize(space.low), high=self.normalize(space.high), dtype=np.float32)

    @property
    def state_normalization(self) -> StateStatistics:
        return self.statistics

    def normalize(self, observation: np.ndarray) -> np.ndarray:
        """``[s, z]`` -> ``[(s - mean) / std, z]`` (also for a batch of observations)."""
        observation = np.array(observation, dtype=np.float32)
        observation[..., : self._state_dim] = self.statistics.normalize(observation[..., : self._state_dim])
        return observation

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        obs, info = self.env.reset(seed=seed, options=options)
        return self.normalize(obs), info

    def step(self, action: Any) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        return self.normalize(obs), reward, terminated, truncated, info
