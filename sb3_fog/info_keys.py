"""The ``info`` keys of a skill env: what its wrappers write and the buffers, phi trainers and evaluation read.

One step of a :class:`sb3_fog.wrappers.SkillEnv` (and of :class:`sb3_fog.FoGWrapper`, which stacks
it) fills these entries of ``info``; nothing else in the package spells them out. The readers below
give each entry its type and its default where a wrapper that writes it may be absent (an env without
a score scores every state 1, so FoG's reward is METRA's there).

Example::

    >>> import gymnasium as gym
    >>> from sb3_fog.wrappers import SkillEnv
    >>> env = SkillEnv(gym.make("sb3_fog/PointNav-v0"), skill_dim=2)
    >>> _, info = env.reset(seed=0)
    >>> raw_observation_of(info).shape, skill_of(info).shape, score_of(info)
    ((2,), (2,), 1.0)
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, Final

import numpy as np

#: The observation the skill env received, before the skill was appended and before any state
#: normalisation: a state vector for state envs, the frames ``(H, W, 3k)`` (channels last) for pixel
#: envs. Scores and metrics read it. (The key's text stays ``"state"``, which configs' layouts name.)
RAW_OBSERVATION: Final = "state"
#: The skill of the episode, shape ``(D,)`` (one-hot for discrete skills).
SKILL: Final = "skill"
#: The score f(s') in [0, 1] of the reached state (held between scored steps); absent without a score.
SCORE: Final = "score"
#: The env's own reward of the step, kept here because a skill reward may replace it.
TASK_REWARD: Final = "task_reward"
#: ``(phi(s') - phi(s))^T z`` of the step, unweighted by the score (stock path: :class:`~sb3_fog.wrappers.IntrinsicReward`).
SKILL_REWARD: Final = "skill_reward"
#: SB3's VecEnv key of an episode's true last observation (the returned one is the next episode's first).
TERMINAL_OBSERVATION: Final = "terminal_observation"

#: Every key a skill env's step writes (the score only where the env has a score).
STEP_KEYS: Final = (RAW_OBSERVATION, SKILL, SCORE, TASK_REWARD)

#: The score of a transition whose env has no score: the reward is then METRA's.
UNSCORED: Final = 1.0


def raw_observation_of(info: Mapping[str, Any], key: str = RAW_OBSERVATION) -> np.ndarray:
    """The raw observation of a step (``key``: another info entry holding it, e.g. ``"true_state"``)."""
    try:
        return info[key]
    except KeyError:
        raise KeyError(f"info has no {key!r} entry (it has {sorted(info)}): wrap the env in sb3_fog.wrappers.SkillEnv") from None


def skill_of(info: Mapping[str, Any]) -> np.ndarray:
    """The skill of the step's episode."""
    try:
        return info[SKILL]
    except KeyError:
        raise KeyError(f"info has no {SKILL!r} entry (it has {sorted(info)}): wrap the env in sb3_fog.wrappers.SkillEnv") from None


def score_of(info: Mapping[str, Any]) -> float:
    """The score f(s') of the step's reached state; :data:`UNSCORED` (1) where the env has no score."""
    return float(info.get(SCORE, UNSCORED))


def scores_of(infos: Sequence[Mapping[str, Any]]) -> np.ndarray:
    """The scores of one vectorised step's infos, float32 of shape ``(n_envs,)``."""
    return np.array([info.get(SCORE, UNSCORED) for info in infos], dtype=np.float32)


def task_reward_of(info: Mapping[str, Any]) -> float:
    """The env's own reward of the step (0 where no skill env recorded it)."""
    return float(info.get(TASK_REWARD, 0.0))
