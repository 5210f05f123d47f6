"""Pixel environments on Gymnasium's MuJoCo models, registered under the ``sb3_fog/`` namespace.

===============================  ===================  ========  =============================================
id                               base model           episode   floor
===============================  ===================  ========  =============================================
``sb3_fog/PixelCheetah-v0``      HalfCheetah-v5       200       x: green-blue (left) to yellow-orange (right)
``sb3_fog/PixelQuadruped-v0``    Ant-v5               400       x-y: pink-purple bottom-left, green-blue else
``sb3_fog/PixelHumanoid-v0``     Humanoid-v5          400       x-y: red, yellow, blue, green corners
``sb3_fog/PixelPuppet-v0``       Humanoid-v5 + string 400       as the humanoid
===============================  ===================  ========  =============================================

All observe ``uint8`` frames of shape ``(64, 64, 9)`` (3 stacked 64x64 RGB frames, the newest last)
with action repeat 2, and keep the true state in ``info`` (see :mod:`sb3_fog.envs.pixel.envs`).
:data:`PIXEL_LAYOUTS` says where position and pitch lie in ``info["true_state"]``.

Rendering needs a headless OpenGL backend: ``MUJOCO_GL=egl`` (the default chosen when unset and
there is no display) or ``MUJOCO_GL=osmesa`` (see :mod:`sb3_fog.envs.rendering`).

Example::

    >>> import gymnasium as gym
    >>> register_pixel_envs()
    >>> env = gym.make("sb3_fog/PixelQuadruped-v0")
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, info["true_state"].shape, env.spec.max_episode_steps
    ((64, 64, 9), (3,), 400)
    >>> env.close()
"""

from __future__ import annotations

import gymnasium as gym

from sb3_fog.envs.layout import StateLayout
from sb3_fog.envs.pixel.envs import (
    FrameStack,
    PixelCheetahEnv,
    PixelHumanoidEnv,
    PixelMujocoEnv,
    PixelPuppetEnv,
    PixelQuadrupedEnv,
)
from sb3_fog.envs.pixel.floors import (
    CHEETAH_FLOOR,
    HUMANOID_FLOOR,
    QUADRUPED_FLOOR,
    BilinearGradientFloor,
    Floor,
    LinearGradientFloor,
)
from sb3_fog.envs.pixel.models import PuppetString, TrackingCamera
from sb3_fog.envs.pixel.state_with_frames import StateWithFrames

PIXEL_CHEETAH_ID = "sb3_fog/PixelCheetah-v0"
PIXEL_QUADRUPED_ID = "sb3_fog/PixelQuadruped-v0"
PIXEL_HUMANOID_ID = "sb3_fog/PixelHumanoid-v0"
PIXEL_PUPPET_ID = "sb3_fog/PixelPuppet-v0"
#: HalfCheetah with state observations and the pixel cheetah's frames in info["frames"] (DoDont, state policy)
HALFCHEETAH_FRAMES_ID = "sb3_fog/HalfCheetahFrames-v0"

#: id -> (entry point, episode length in steps, base-env frame_skip).
#: The frame skips give DeepMind Control's control timesteps (the paper's pixel tasks are DMC's):
#: cheetah 0.01 s, quadruped 0.02 s, humanoid 0.024 s (DMC: 0.025 s) per base step, so with action
#: repeat 2 a policy step lasts 0.02 s, 0.04 s and 0.048 s.
_PIXEL_ENVS: dict[str, tuple[str, int, int]] = {
    PIXEL_CHEETAH_ID: ("sb3_fog.envs.pixel.envs:PixelCheetahEnv", 200, 1),
    PIXEL_QUADRUPED_ID: ("sb3_fog.envs.pixel.envs:PixelQuadrupedEnv", 400, 2),
    PIXEL_HUMANOID_ID: ("sb3_fog.envs.pixel.envs:PixelHumanoidEnv", 400, 8),
    PIXEL_PUPPET_ID: ("sb3_fog.envs.pixel.envs:PixelPuppetEnv", 400, 8),
}

#: id -> (position dims, pitch dim) in ``info["true_state"]``; :data:`PIXEL_LAYOUTS` as plain tuples.
PIXEL_LAYOUT_DIMS: dict[str, tuple[tuple[int, ...], int | None]] = {
    PIXEL_CHEETAH_ID: ((0,), 2),  # [x, z, pitch]
    PIXEL_QUADRUPED_ID: ((0, 1), None),  # [x, y, z]
    PIXEL_HUMANOID_ID: ((0, 1), None),
    PIXEL_PUPPET_ID: ((0, 1), None),
}


def register_pixel_envs() -> None:
    """Register the ``sb3_fog/Pixel*`` ids (idempotent; registering does not import mujoco)."""
    for env_id, (entry_point, episode_steps, frame_skip) in _PIXEL_ENVS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry_point, max_episode_steps=episode_steps, kwargs={"frame_skip": frame_skip})
    if HALFCHEETAH_FRAMES_ID not in gym.registry:
        gym.register(
            id=HALFCHEETAH_FRAMES_ID,
            entry_point="sb3_fog.envs.pixel.state_with_frames:make_halfcheetah_with_frames",
            max_episode_steps=200,
        )


def pixel_layouts() -> dict[str, StateLayout]:
    """:class:`sb3_fog.envs.StateLayout` of each pixel env id, indexing ``info["true_state"]``."""
    layouts = {
        env_id: StateLayout(position_dims=dims, pitch_dim=pitch, state_key="true_state")
        for env_id, (dims, pitch) in PIXEL_LAYOUT_DIMS.items()
    }
    layouts[HALFCHEETAH_FRAMES_ID] = StateLayout(position_dims=(0,), pitch_dim=2)  # the observation is the state
    return layouts


PIXEL_LAYOUTS: dict[str, StateLayout] = pixel_layouts()


__all__ = [
    "CHEETAH_FLOOR",
    "HALFCHEETAH_FRAMES_ID",
    "HUMANOID_FLOOR",
    "PIXEL_CHEETAH_ID",
    "PIXEL_HUMANOID_ID",
    "PIXEL_LAYOUTS",
    "PIXEL_LAYOUT_DIMS",
    "PIXEL_PUPPET_ID",
    "PIXEL_QUADRUPED_ID",
    "QUADRUPED_FLOOR",
    "BilinearGradientFloor",
    "Floor",
    "FrameStack",
    "LinearGradientFloor",
    "PixelCheetahEnv",
    "PixelHumanoidEnv",
    "PixelMujocoEnv",
    "PixelPuppetEnv",
    "PixelQuadrupedEnv",
    "PuppetString",
    "StateWithFrames",
    "TrackingCamera",
    "pixel_layouts",
    "register_pixel_envs",
]
