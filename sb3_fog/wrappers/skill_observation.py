"""Draw a skill per episode and append it to the observation."""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sb3_fog.skills import SkillSpace


def check_flat_box(space: spaces.Space, wrapper: str) -> spaces.Box:
    """Return ``space`` if it is a flat Box of numbers; otherwise raise a ``TypeError`` saying why."""
    if not isinstance(space, spaces.Box):
        raise TypeError(
            f"{wrapper} needs a Box observation space (a flat vector of numbers) so that the skill can be "
            f"appended to it and phi can read it; got {space}. Flatten Dict/Tuple observations first "
            "(gymnasium.wrappers.FlattenObservation) or select the state part."
        )
    if len(space.shape) != 1:
        raise TypeError(
            f"{wrapper} needs a 1-D Box observation (a state vector); got shape {space.shape}. Image "
            "observations need a CNN for phi and a Dict observation for the policy, which this wrapper "
            "does not build; flatten the observation only if it really is a state."
        )
    if not np.issubdtype(space.dtype, np.number) or np.issubdtype(space.dtype, np.complexfloating):
        raise TypeError(f"{wrapper} needs real-valued observations; got dtype {space.dtype}")
    return space


class SkillObservation(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Draws a skill z at every reset and appends it to the observation: ``[s, z]``.

    The raw state ``s`` (without the skill) is put in ``info["state"]`` and the skill in
    ``info["skill"]`` at reset and at every step, for scores, phi and metrics. With
    :meth:`set_skill` the wrapper keeps one skill across resets (evaluation); ``set_skill(None)``
    goes back to drawing.

    Example::

        >>> import gymnasium as gym
        >>> from sb3_fog.skills import ContinuousSkills
        >>> env = SkillObservation(gym.make("sb3_fog/PointNav-v0"), ContinuousSkills(2))
        >>> obs, info = env.reset(seed=0)
        >>> obs.shape, info["state"].shape
        ((4,), (2,))

    :param env: an environment with a flat Box observation space.
    :param skills: the skill space to draw from.
    """

    def __init__(self, env: gym.Env, skills: SkillSpace) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, skills=skills)
        gym.Wrapper.__init__(self, env)
        state_space = check_flat_box(env.observation_space, type(self).__name__)
        self.skills = skills
        self.state_dim = int(state_space.shape[0])
        skill_space = skills.observation_space
        self.observation_space = spaces.Box(
            low=np.concatenate([state_space.low.astype(np.float32), skill_space.low]),
            high=np.concatenate([state_space.high.astype(np.float32), skill_space.high]),
            dtype=np.float32,
        )
        self._rng = np.random.default_rng()
        self._fixed_skill: np.ndarray | None = None
        self.skill = skills.sample(self._rng)

    @property
    def skill_space(self) -> SkillSpace:
        return self.skills

    def set_skill(self, skill: np.ndarray | None) -> None:
        """Use ``skill`` for every episode from the next reset on (``None``: draw again)."""
        self._fixed_skill = None if skill is None else self.skills.validate(skill)

    def _observe(self, state: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        state = np.asarray(state, dtype=np.float32)
        info["state"] = state.copy()
        info["skill"] = self.skill.copy()
        return np.concatenate([state, self.skill])

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        if seed is not None:
            # A separate stream, so that the skill sequence does not shift the env's own randomness.
            self._rng = np.random.default_rng([seed, 0x5F0C])
        state, info = self.env.reset(seed=seed, options=options)
        self.skill = self._fixed_skill.copy() if self._fixed_skill is not None else self.skills.sample(self._rng)
        return self._observe(state, info), info

    def step(self, action: Any) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict]:
        state, reward, terminated, truncated, info = self.env.step(action)
        return self._observe(state, info), reward, terminated, truncated, info
