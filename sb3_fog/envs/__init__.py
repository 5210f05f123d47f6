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

from dataclasses import dataclass

import gymnasium as gym

from sb3_fog.envs.point import PointNavEnv

HALFCHEETAH_ID = "sb3_fog/HalfCheetah-v0"
ANT_ID = "sb3_fog/Ant-v0"
POINT_ID = "sb3_fog/PointNav-v0"


@dataclass(frozen=True)
class StateLayout:
    """Where the metrics find position and pitch: indices into ``info[state_key]``.

    :param position_dims: the coordinates whose 1x1 cells count for coverage (x, or x and y).
    :param pitch_dim: the root pitch angle for the flip metric, or ``None`` if the body cannot flip.
    :param state_key: the info key of the state to read: ``"state"`` (the raw observation, for state
        envs) or e.g. ``"true_state"`` (pixel envs, whose observation is frames).
    :param counts_tasks: the env reports ``info["tasks_achieved"]`` (Franka Kitchen): evaluation then
        gives the task coverage, the number of distinct tasks any skill achieves.
    """

    position_dims: tuple[int, ...]
    pitch_dim: int | None = None
    state_key: str = "state"
    counts_tasks: bool = False


LAYOUTS: dict[str, StateLayout] = {
    HALFCHEETAH_ID: StateLayout(position_dims=(0,), pitch_dim=2),
    ANT_ID: StateLayout(position_dims=(0, 1)),
    POINT_ID: StateLayout(position_dims=(0, 1)),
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
        entry_point="gymnasium.envs.mujoco.half_cheetah_v5:HalfCheetahEnv",
        max_episode_steps=200,
        kwargs={"exclude_current_positions_from_observation": False},
    )
    gym.register(
        id=ANT_ID,
        entry_point="gymnasium.envs.mujoco.ant_v5:AntEnv",
        max_episode_steps=200,
        kwargs={
            "exclude_current_positions_from_observation": False,
            "include_cfrc_ext_in_observation": False,
            "terminate_when_unhealthy": False,
        },
    )
    gym.register(id=POINT_ID, entry_point="sb3_fog.envs.point:PointNavEnv", max_episode_steps=50)


register_envs()

__all__ = ["ANT_ID", "HALFCHEETAH_ID", "LAYOUTS", "POINT_ID", "PointNavEnv", "StateLayout", "layout_of", "register_envs"]

# The pixel envs import StateLayout from here: register them after it exists.
from sb3_fog.envs.pixel import (  # noqa: E402
    PIXEL_CHEETAH_ID,
    PIXEL_HUMANOID_ID,
    PIXEL_LAYOUTS,
    PIXEL_PUPPET_ID,
    PIXEL_QUADRUPED_ID,
    register_pixel_envs,
)

LAYOUTS.update(PIXEL_LAYOUTS)
register_pixel_envs()
__all__ += ["PIXEL_CHEETAH_ID", "PIXEL_HUMANOID_ID", "PIXEL_PUPPET_ID", "PIXEL_QUADRUPED_ID", "register_pixel_envs"]

# Franka Kitchen (gymnasium-robotics); registering imports neither mujoco nor gymnasium-robotics.
from sb3_fog.envs.kitchen import (  # noqa: E402
    KITCHEN_ID,
    KITCHEN_TASKS,
    PIXEL_KITCHEN_ID,
    kitchen_layouts,
    register_kitchen_envs,
)

LAYOUTS.update(kitchen_layouts())
register_kitchen_envs()
__all__ += ["KITCHEN_ID", "KITCHEN_TASKS", "PIXEL_KITCHEN_ID", "register_kitchen_envs"]
