"""State observations for the policy, camera frames beside them in ``info`` (DoDont's state setting).

DoDont's instruction network classifies pairs of frames, but its policy may read states (the
DoDont paper's own setup). :class:`StateWithFrames` turns a pixel env around: the observation is
the body's full state ``[qpos, qvel]`` (for the cheetah the layout of ``sb3_fog/HalfCheetah-v0``:
x, z, pitch, joint angles, then velocities) and the stacked frames go to ``info["frames"]``, where
``FoGWrapper(..., score_key="frames")`` scores them.
"""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sb3_fog.envs.pixel.envs import PixelCheetahEnv, PixelMujocoEnv


class StateWithFrames(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Observe ``[qpos, qvel]`` of a :class:`~sb3_fog.envs.pixel.PixelMujocoEnv` and put its frames in ``info["frames"]``.

    Example::

        >>> env = StateWithFrames(PixelCheetahEnv(frame_skip=5, action_repeat=1, frame_stack=2))
        >>> obs, info = env.reset(seed=0)
        >>> obs.shape, info["frames"].shape
        ((18,), (64, 64, 6))

    :param env: a pixel env of this package (its base MuJoCo env holds the state).
    """

    def __init__(self, env: gym.Env) -> None:
        gym.utils.RecordConstructorArgs.__init__(self)
        gym.Wrapper.__init__(self, env)
        if not isinstance(env.unwrapped, PixelMujocoEnv):
            raise TypeError(f"StateWithFrames wraps sb3_fog's pixel envs, got {type(env.unwrapped).__name__}")
        data = env.unwrapped.base.data
        size = len(data.qpos) + len(data.qvel)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(size,), dtype=np.float64)

    def _state(self) -> np.ndarray:
        data = self.env.unwrapped.base.data
        return np.concatenate([data.qpos, data.qvel]).astype(np.float64)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        frames, info = self.env.reset(seed=seed, options=options)
        info["frames"] = frames
        return self._state(), info

    def step(self, action: Any) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict]:
        frames, reward, terminated, truncated, info = self.env.step(action)
        info["frames"] = frames
        return self._state(), reward, terminated, truncated, info


def make_halfcheetah_with_frames(frame_stack: int = 2, **kwargs: Any) -> StateWithFrames:
    """``sb3_fog/HalfCheetahFrames-v0``: HalfCheetah-v0's timing (0.05 s per step: frame skip 5, no
    action repeat) and state layout, with the pixel cheetah's floor and camera frames in ``info``."""
    options = {"frame_skip": 5, "action_repeat": 1, **kwargs}
    return StateWithFrames(PixelCheetahEnv(frame_stack=frame_stack, **options))
