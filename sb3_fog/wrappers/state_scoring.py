"""Score every reached state (every N-th one, held in between) into ``info["score"]``."""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np

from sb3_fog.envs.coordinates import StateCoordinates, state_coordinates_of
from sb3_fog.info_keys import SCORE
from sb3_fog.scores.base import Score, checked_scores


def checked_stride(score: Score, score_every: int) -> int:
    """Validate a score and its stride N (shared by the gym and VecEnv scoring wrappers)."""
    if not isinstance(score, Score):
        raise TypeError(f"score must be a sb3_fog.scores.Score (e.g. StateScore(fn)), got {type(score).__name__}")
    if not isinstance(score_every, (int, np.integer)) or score_every < 1:
        raise ValueError(f"score_every must be an integer >= 1, got {score_every!r}")
    return int(score_every)


def adapted_score(score: Score, coordinates: StateCoordinates) -> Score:
    """``score`` as it reads states laid out as ``coordinates``: a score that reads named coordinates (a
    ready score: ``for_coordinates``) adapts to them or refuses them with a ``ValueError``; any other
    score is returned as it is (shared by the gym and VecEnv scoring wrappers)."""
    adapt = getattr(score, "for_coordinates", None)
    return score if adapt is None else adapt(coordinates)


class StateScoring(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Puts the score f(s') of each reached state in ``info["score"]``.

    The score is computed on the raw observation the wrapped env returns (or on ``info[score_key]``,
    e.g. camera frames beside a state observation), every ``score_every``-th
    step of an episode (steps 0, N, 2N, ... counted from reset) and held for the N-1 steps after
    it, as the paper does to save foundation-model calls (ablation N = 1, 10, 20). The observation
    and reward pass through unchanged. A score that misbehaves raises
    :class:`sb3_fog.scores.ScoreError`. A ready score (:class:`sb3_fog.scores.library.ReadyStateScore`)
    reads its coordinates where this env keeps them (:func:`~sb3_fog.envs.coordinates.state_coordinates_of`),
    or stops with a ``ValueError`` here when the env's layout lacks them or is unknown.

    Example::

        >>> import gymnasium as gym
        >>> from sb3_fog.scores import point_north
        >>> env = StateScoring(gym.make("sb3_fog/PointNav-v0"), point_north(alpha=0.0))
        >>> _ = env.reset(seed=0)
        >>> _, _, _, _, info = env.step(np.array([0.0, 1.0], dtype=np.float32))
        >>> float(info["score"])
        1.0

    :param env: the environment whose observations are scored.
    :param score: any :class:`sb3_fog.scores.Score`.
    :param score_every: N, the stride between scored states.
    :param score_key: score ``info[score_key]`` instead of the observation (``None``: the observation).
    """

    def __init__(self, env: gym.Env, score: Score, score_every: int = 1, score_key: str | None = None) -> None:
        gym.utils.RecordConstructorArgs.__init__(
            self, score=score, score_every=score_every, score_key=score_key, _disable_deepcopy=True
        )
        gym.Wrapper.__init__(self, env)
        self.score_every = checked_stride(score, score_every)
        #: the score as it reads this env (a ready score adapted to its layout)
        self.score = adapted_score(score, state_coordinates_of(env, score_key))
        self.score_key = score_key
        self._steps = 0
        self._held = 1.0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict]:
        self._steps = 0
        return self.env.reset(seed=seed, options=options)

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        if self._steps % self.score_every == 0:
            self._held = float(checked_scores(self.score, np.asarray(self._scored(obs, info))[None])[0])
        self._steps += 1
        info[SCORE] = self._held
        return obs, reward, terminated, truncated, info

    def _scored(self, obs: Any, info: dict[str, Any]) -> Any:
        if self.score_key is None:
            return obs
        if self.score_key not in info:
            raise KeyError(f"StateScoring scores info[{self.score_key!r}], but the env's info has only {sorted(info)}")
        return info[self.score_key]
