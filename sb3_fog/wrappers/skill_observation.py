"""Draw a skill per episode and append it to the observation."""

from __future__ import annotations

from typing import Any, SupportsFloat, TypeVar

import gymnasium as gym
import numpy as np
import torch as th
from gymnasium import spaces

from sb3_fog.info_keys import RAW_OBSERVATION, SKILL
from sb3_fog.skills import SkillSpace

ObservationT = TypeVar("ObservationT", np.ndarray, th.Tensor)


def observation_kind(space: spaces.Space, wrapper: str) -> str:
    """``"state"`` for a flat Box of numbers, ``"pixels"`` for uint8 frames ``(H, W, 3k)``; else a clear error."""
    if not isinstance(space, spaces.Box):
        raise TypeError(
            f"{wrapper} needs a Box observation space: a flat state vector, or uint8 frames (H, W, 3k); got "
            f"{space}. Flatten Dict/Tuple observations first (gymnasium.wrappers.FlattenObservation) or "
            "select the state part."
        )
    if len(space.shape) == 3:
        if space.dtype != np.uint8 or space.shape[-1] % 3 != 0:
            raise TypeError(
                f"{wrapper} reads 3-D observations as RGB frames: uint8, channels last, 3 per stacked frame "
                f"(H, W, 3k); got dtype {space.dtype} and shape {space.shape}"
            )
        return "pixels"
    if len(space.shape) != 1:
        raise TypeError(
            f"{wrapper} needs a 1-D Box observation (a state vector) or 3-D uint8 frames; got shape {space.shape}"
        )
    if not np.issubdtype(space.dtype, np.number) or np.issubdtype(space.dtype, np.complexfloating):
        raise TypeError(f"{wrapper} needs real-valued observations; got dtype {space.dtype}")
    return "state"


def split_skill(observation: Any, skill_dim: int) -> tuple[Any, Any]:
    """``[s, z]`` (a flat array or a batch) or ``{"pixels", "skill"}`` -> (what phi reads, the skill)."""
    if isinstance(observation, dict):
        return observation["pixels"], observation["skill"]
    return observation[..., :-skill_dim], observation[..., -skill_dim:]


class SkillObservation(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Draws a skill z at every reset and adds it to the observation.

    A flat state ``s`` becomes ``[s, z]`` (a flat Box, for ``"MlpPolicy"``). Frames ``(H, W, 3k)``
    become ``{"pixels": frames channels first (3k, H, W), "skill": z}`` (a Dict, for
    ``"MultiInputPolicy"``; channels first so that SB3 does not transpose them, and phi, policy and
    critics all read the same layout).

    The raw observation (without the skill, frames channels last) is put in ``info["state"]`` and the skill in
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

    :param env: an environment with a flat Box observation space, or uint8 frames.
    :param skills: the skill space to draw from.
    """

    def __init__(self, env: gym.Env, skills: SkillSpace) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, skills=skills)
        gym.Wrapper.__init__(self, env)
        self.kind = observation_kind(env.observation_space, type(self).__name__)
        state_space: spaces.Box = env.observation_space  # type: ignore[assignment]
        self.skills = skills
        skill_space = skills.observation_space
        if self.kind == "pixels":
            height, width, channels = state_space.shape
            #: the shape of what phi reads: (state_dim,) or frames (C, H, W)
            self.state_shape: tuple[int, ...] = (channels, height, width)
            self.observation_space = spaces.Dict(
                {"pixels": spaces.Box(0, 255, self.state_shape, np.uint8), "skill": skill_space}
            )
        else:
            self.state_shape = (int(state_space.shape[0]),)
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

    @property
    def state_dim(self) -> int:
        """The size of a flat state (frames: their number of values)."""
        return int(np.prod(self.state_shape))

    def _observe(self, state: np.ndarray, info: dict[str, Any]) -> Any:
        info[SKILL] = self.skill.copy()
        if self.kind == "pixels":
            frames = np.asarray(state, dtype=np.uint8)
            info[RAW_OBSERVATION] = frames
            return {"pixels": np.ascontiguousarray(frames.transpose(2, 0, 1)), "skill": self.skill.copy()}
        state = np.asarray(state, dtype=np.float32)
        info[RAW_OBSERVATION] = state.copy()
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
