"""Typed readers of what a skill env's wrappers hold, for a gym env or a VecEnv: the one place that names them.

Gymnasium wrappers no longer forward attributes, and SB3's VecEnvs reach them by name
(``get_attr``, ``env_method``); these functions are those names, with their types and a clear error
for an env that is not a skill env.

Example::

    >>> import gymnasium as gym
    >>> from sb3_fog.wrappers import SkillEnv
    >>> env = SkillEnv(gym.make("sb3_fog/PointNav-v0"), skill_dim=3)
    >>> skill_space_of(env).dim, is_skill_env(gym.make("sb3_fog/PointNav-v0"))
    (3, False)
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import VecEnv

from sb3_fog.skills import SkillSpace
from sb3_fog.wrappers.intrinsic_reward import IntrinsicReward

#: Why an env without the attributes is refused, and the fix.
NOT_A_SKILL_ENV = (
    "wrap the env in sb3_fog.wrappers.SkillEnv (skills, scores, state normalisation; what FoG, METRA, LSD, DIAYN "
    "and DoDont train on), or in sb3_fog.FoGWrapper (the same plus FoG's reward, for stock SB3)"
)


def _attribute(env: gym.Env, name: str) -> Any:
    try:
        return env.get_wrapper_attr(name)
    except AttributeError:
        raise TypeError(f"{env} has no {name!r}: {NOT_A_SKILL_ENV}") from None


def is_skill_env(env: gym.Env | VecEnv) -> bool:
    """Whether ``env`` (or every env of a VecEnv) draws skills: a :class:`~sb3_fog.wrappers.SkillEnv` is inside."""
    if isinstance(env, VecEnv):
        return env.has_attr("skill_space")
    try:
        env.get_wrapper_attr("set_skill")
    except AttributeError:
        return False
    return True


def skill_space_of(env: gym.Env | VecEnv) -> SkillSpace:
    """The skill space of a skill env, or the one skill space all envs of a VecEnv share."""
    if not isinstance(env, VecEnv):
        return _attribute(env, "skill_space")
    if not env.has_attr("skill_space"):
        raise TypeError(f"the envs have no skill space: {NOT_A_SKILL_ENV}")
    spaces = env.get_attr("skill_space")
    if any(space != spaces[0] for space in spaces):
        raise ValueError(f"all envs must share one skill space, got {spaces}")
    return spaces[0]


def state_shape_of(env: gym.Env) -> tuple[int, ...]:
    """The shape of what phi reads in a skill env: ``(state_dim,)`` or frames ``(C, H, W)``."""
    return tuple(_attribute(env, "state_shape"))


def set_skill(env: gym.Env, skill: np.ndarray | None) -> None:
    """Fix the skill of ``env``'s following episodes (``None``: draw one per episode again)."""
    _attribute(env, "set_skill")(skill)


def intrinsic_reward_of(env: gym.Env) -> IntrinsicReward | None:
    """The :class:`~sb3_fog.wrappers.IntrinsicReward` layer of a gym env's stack (``None`` without one)."""
    layer: gym.Env = env
    while isinstance(layer, gym.Wrapper):
        if isinstance(layer, IntrinsicReward):
            return layer
        layer = layer.env
    return None


def computes_intrinsic_reward(env: gym.Env | VecEnv) -> bool:
    """Whether ``env`` (every env of a VecEnv) returns FoG's reward rather than its own."""
    if isinstance(env, VecEnv):
        return all(env.env_is_wrapped(IntrinsicReward)) and all(env.get_attr("intrinsic_reward"))
    layer = intrinsic_reward_of(env)
    return layer is not None and layer.intrinsic_reward


def pass_task_reward(env: gym.Env | VecEnv) -> None:
    """Switch FoG's reward off in ``env`` (every env of a VecEnv): its own reward passes through, phi rests.

    For the methods that relabel rewards with their own phi, and for rollouts, which need no reward;
    an env without an :class:`~sb3_fog.wrappers.IntrinsicReward` is left as it is.
    """
    if isinstance(env, VecEnv):
        indices = [index for index, wrapped in enumerate(env.env_is_wrapped(IntrinsicReward)) if wrapped]
        if indices:
            env.env_method("set_intrinsic_reward", False, indices=indices)
        return
    layer = intrinsic_reward_of(env)
    if layer is not None:
        layer.set_intrinsic_reward(False)
