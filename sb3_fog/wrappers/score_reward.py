"""Use the score itself as the reward (FR-SAC: "foundation rewards")."""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np  # noqa: F401  (the doctest uses it)

from sb3_fog.info_keys import SCORE, TASK_REWARD
from sb3_fog.scores.base import Score
from sb3_fog.wrappers.state_scoring import StateScoring


class ScoreReward(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Replaces the reward by the score f(s') of the reached state; the task reward goes to ``info``.

    The paper's FR-SAC baseline: SAC rewarded with the foundation model's (softmax) score only, to
    show that the score alone does not make skills. Observations are the env's own (no skill).

    Example::

        >>> import gymnasium as gym
        >>> from sb3_fog.scores import point_north
        >>> env = ScoreReward(gym.make("sb3_fog/PointNav-v0"), point_north(alpha=0.0))
        >>> _ = env.reset(seed=0)
        >>> env.step(np.array([0.0, 1.0], dtype=np.float32))[1]
        1.0

    :param env: the environment.
    :param score: the score.
    :param score_every: N: score every N-th state, hold it for the N-1 after.
    """

    def __init__(self, env: gym.Env, score: Score, score_every: int = 1) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, score=score, score_every=score_every, _disable_deepcopy=True)
        gym.Wrapper.__init__(self, StateScoring(env, score, score_every))
        self.score = score

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict]:
        obs, task_reward, terminated, truncated, info = self.env.step(action)
        info[TASK_REWARD] = float(task_reward)
        return obs, float(info[SCORE]), terminated, truncated, info
