"""Drop the skill from FoGWrapper's observation, for skill-free policies (FR-SAC)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces


class SkillFreeObservation(gym.ObservationWrapper):
    """Drops the skill from :class:`sb3_fog.FoGWrapper`'s observation: evaluates a skill-free policy (FR-SAC).

    The wrapped FoGWrapper still fixes a skill per rollout and records the states the metrics read, so
    FR-SAC is measured by the same code as the skill methods; its policy ignores the skill.
    Pixel observations go back to the env's channels-last frames.

    Example::

        >>> import gymnasium as gym
        >>> from sb3_fog import FoGWrapper
        >>> base = gym.make("sb3_fog/PointNav-v0")
        >>> env = SkillFreeObservation(FoGWrapper(base, skill_dim=1), base.observation_space)
        >>> env.reset(seed=0)[0].shape
        (2,)

    :param env: a FoGWrapper-wrapped env.
    :param observation_space: the skill-free space (the base env's).
    """

    def __init__(self, env: gym.Env, observation_space: spaces.Space) -> None:
        super().__init__(env)
        self.observation_space = observation_space
        self._skill_dim = env.get_wrapper_attr("skill_space").dim

    def observation(self, observation: Any) -> Any:
        if isinstance(observation, dict):
            return np.transpose(observation["pixels"], (1, 2, 0))  # (C, H, W) -> (H, W, C)
        return observation[: -self._skill_dim]
