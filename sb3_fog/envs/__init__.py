"""Environments with METRA-style observations, registered under the ``sb3_fog/`` namespace.

=========================  ========  ======================================================
id                         obs dims  what
=========================  ========  ======================================================
``sb3_fog/HalfCheetah-v0``  18       HalfCheetah-v5 with x included, 200-step episodes
``sb3_fog/Ant-v0``          29       Ant-v5 with x, y included, no contact forces, no early
                                     termination, 200-step episodes
``sb3_fog/PointNav-v0``     2        a point on a plane, 50-step episodes (tests, demos)
=========================  ========  ======================================================

:data:`ENV_RECORDS` holds one :class:`EnvRecord` per id: where the env keeps its position and pitch
(for metrics) and its preset state statistics; :data:`LAYOUTS` is a read-only view of the layouts.
"""

from __future__ import annotations

import gymnasium as gym

from sb3_fog.envs.kitchen import (
    KITCHEN_ID,
    KITCHEN_TASKS,
    PIXEL_KITCHEN_ID,
    register_kitchen_envs,
)
from sb3_fog.envs.layout import StateLayout, StateStatistics
from sb3_fog.envs.pixel import (
    PIXEL_CHEETAH_ID,
    PIXEL_HUMANOID_ID,
    PIXEL_PUPPET_ID,
    PIXEL_QUADRUPED_ID,
    register_pixel_envs,
)
from sb3_fog.envs.pixel.floors import ORANGE, TEAL
from sb3_fog.envs.point import PixelPointNavEnv, PointNavEnv
from sb3_fog.envs.records import (
    ANT_ID,
    ENV_RECORDS,
    HALFCHEETAH_ID,
    LAYOUTS,
    PIXEL_POINT_FLOOR_ID,
    PIXEL_POINT_ID,
    POINT_ID,
    EnvRecord,
    env_layout,
)


def layout_of(env: gym.Env) -> StateLayout:
    """The :class:`StateLayout` of a registered env (its spec id's record).

    :raises KeyError: the id has no record with a layout (the message names the ids that have one).
    """
    spec = env.unwrapped.spec
    return env_layout(spec.id if spec is not None else None)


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
        entry_point="sb3_fog.envs.total_mass:AntEnv",  # Ant-v5, triton loaded before its first frame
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
    # the same, on a floor whose colour marks the half: green-blue north, yellow-orange south (the colours
    # of the pixel cheetah's desirable and hazardous areas), walled so that every state is in the frame
    gym.register(
        id=PIXEL_POINT_FLOOR_ID,
        entry_point="sb3_fog.envs.point:PixelPointNavEnv",
        max_episode_steps=50,
        kwargs={"floor": (TEAL, ORANGE), "walls": True},
    )


register_envs()
register_pixel_envs()
# Franka Kitchen (gymnasium-robotics); registering imports neither mujoco nor gymnasium-robotics.
register_kitchen_envs()

__all__ = [
    "ANT_ID",
    "ENV_RECORDS",
    "HALFCHEETAH_ID",
    "KITCHEN_ID",
    "KITCHEN_TASKS",
    "LAYOUTS",
    "PIXEL_CHEETAH_ID",
    "PIXEL_HUMANOID_ID",
    "PIXEL_KITCHEN_ID",
    "PIXEL_PUPPET_ID",
    "PIXEL_QUADRUPED_ID",
    "PIXEL_POINT_FLOOR_ID",
    "PIXEL_POINT_ID",
    "POINT_ID",
    "PixelPointNavEnv",
    "EnvRecord",
    "PointNavEnv",
    "StateLayout",
    "StateStatistics",
    "layout_of",
    "register_envs",
    "register_kitchen_envs",
    "register_pixel_envs",
]
