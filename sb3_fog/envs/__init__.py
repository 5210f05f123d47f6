"""Environments with METRA-style observations, registered under the ``sb3_fog/`` namespace.

=========================  ========  ======================================================
id                         obs dims  what
=========================  ========  ======================================================
``sb3_fog/HalfCheetah-v0``  18       HalfCheetah-v5 with x included, 200-step episodes
``sb3_fog/Ant-v0``          29       Ant-v5 with x, y included, no contact forces, no early
                                     termination, 200-step episodes
``sb3_fog/PointNav-v0``     2        a point on a plane, 50-step episodes (tests, demos)
=========================  ========  ======================================================

:data:`LAYOUTS` says where each env keeps its position and pitch in the observation, for metrics.
"""

from __future__ import annotations

import gymnasium as gym

from sb3_fog.envs.kitchen import (
    KITCHEN_ID,
    KITCHEN_LAYOUTS,
    KITCHEN_TASKS,
    PIXEL_KITCHEN_ID,
    register_kitchen_envs,
)
from sb3_fog.envs.layout import StateLayout
from sb3_fog.envs.pixel import (
    PIXEL_CHEETAH_ID,
    PIXEL_HUMANOID_ID,
    PIXEL_LAYOUTS,
    PIXEL_PUPPET_ID,
    PIXEL_QUADRUPED_ID,
    register_pixel_envs,
)
from sb3_fog.envs.point import PixelPointNavEnv, PointNavEnv

HALFCHEETAH_ID = "sb3_fog/HalfCheetah-v0"
ANT_ID = "sb3_fog/Ant-v0"
POINT_ID = "sb3_fog/PointNav-v0"
PIXEL_POINT_ID = "sb3_fog/PixelPointNav-v0"


LAYOUTS: dict[str, StateLayout] = {
    HALFCHEETAH_ID: StateLayout(position_dims=(0,), pitch_dim=2),
    ANT_ID: StateLayout(position_dims=(0, 1)),
    POINT_ID: StateLayout(position_dims=(0, 1)),
    PIXEL_POINT_ID: StateLayout(position_dims=(0, 1), state_key="true_state"),
    **PIXEL_LAYOUTS,
    **KITCHEN_LAYOUTS,
}


def layout_of(env: gym.Env) -> StateLayout:
    """The :class:`StateLayout` of a registered env (looked up by its spec id)."""
    spec = env.unwrapped.spec
    env_id = spec.id if spec is not None else None
    if env_id not in LAYOUTS:
        raise KeyError(
            f"no state layout is known for env id {env_id!r}; pass layout=StateLayout(position_dims=...) "
            f"explicitly (known ids: {sorted(LAYOUTS)})"
        )
    return LAYOUTS[env_id]


def register_envs() -> None:
    """Register the ``sb3_fog/`` ids (idempotent; runs on ``import sb3_fog``)."""
    if HALFCHEETAH_ID in gym.registry:
        return
    gym.register(
        id=HALFCHEETAH_ID,
        entry_point="sb3_fog.envs.total_mass:HalfCheetahEnv",  # v5, without MuJoCo 4's settotalmass warning
        max_episode_steps=200,
        # "track": videos follow the body (Gymnasium's default free camera stays at the start)
        kwargs={"exclude_current_positions_from_observation": False, "camera_name": "track"},
    )
    gym.register(
        id=ANT_ID,
        entry_point="gymnasium.envs.mujoco.ant_v5:AntEnv",
        max_episode_steps=200,
        kwargs={
            "exclude_current_positions_from_observation": False,
            "include_cfrc_ext_in_observation": False,
            "terminate_when_unhealthy": False,
            "camera_name": "track",
        },
    )
    gym.register(id=POINT_ID, entry_point="sb3_fog.envs.point:PointNavEnv", max_episode_steps=50)
    gym.register(id=PIXEL_POINT_ID, entry_point="sb3_fog.envs.point:PixelPointNavEnv", max_episode_steps=50)


register_envs()
register_pixel_envs()
# Franka Kitchen (gymnasium-robotics); registering imports neither mujoco nor gymnasium-robotics.
register_kitchen_envs()

__all__ = [
    "ANT_ID",
    "HALFCHEETAH_ID",
    "KITCHEN_ID",
    "KITCHEN_TASKS",
    "LAYOUTS",
    "PIXEL_CHEETAH_ID",
    "PIXEL_HUMANOID_ID",
    "PIXEL_KITCHEN_ID",
    "PIXEL_PUPPET_ID",
    "PIXEL_QUADRUPED_ID",
    "PIXEL_POINT_ID",
    "POINT_ID",
    "PixelPointNavEnv",
    "PointNavEnv",
    "StateLayout",
    "layout_of",
    "register_envs",
    "register_kitchen_envs",
    "register_pixel_envs",
]

