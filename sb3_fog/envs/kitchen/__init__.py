"""Franka Kitchen (gymnasium-robotics' ``FrankaKitchen-v1``) for skill discovery, from states or pixels.

=============================  ===============================  ========  ============================
id                             observation                      episode   true state
=============================  ===============================  ========  ============================
``sb3_fog/Kitchen-v0``         59 floats (robot and objects)    50 steps  end effector ``[x, y, z]``
``sb3_fog/PixelKitchen-v0``    ``uint8`` ``(64, 64, 9)`` frames 50 steps  end effector ``[x, y, z]``
=============================  ===============================  ========  ============================

Both envs wrap gymnasium-robotics' ``KitchenEnv`` with all seven tasks (:data:`KITCHEN_TASKS`), never
terminate and repeat each action twice. METRA's Kitchen runs 50-step episodes and measures how many
of the tasks its skills achieve (:func:`sb3_fog.evaluation.metrics.kitchen_task_coverage`); the end effector's
x-y (:data:`KITCHEN_LAYOUTS`) is for plots: its reach is about a metre, so a state coverage in 1x1 m
cells says little here.

The package, one job a module:

- :mod:`~sb3_fog.envs.kitchen.envs`: the envs, their observations and ``info``;
- :mod:`~sb3_fog.envs.kitchen.tasks`: the tasks and which of them a configuration achieves;
- :mod:`~sb3_fog.envs.kitchen.rendering`: the camera and a fast renderer of the kitchen;
- :mod:`~sb3_fog.envs.kitchen.joint_type_fix`: on MuJoCo 4 the installed gymnasium-robotics fails
  with a bare ``AssertionError``; :func:`patch_joint_type_comparison` (which the envs apply when they
  are built) fixes it;
- this module: the ids, their registration and their :class:`~sb3_fog.envs.StateLayout`.

Example::

    >>> register_kitchen_envs()
    >>> env = gym.make(KITCHEN_ID)
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, info["true_state"].shape, info["tasks_achieved"], env.spec.max_episode_steps
    ((59,), (3,), [], 50)
    >>> env.close()
"""

from __future__ import annotations

import gymnasium as gym

from sb3_fog.envs.kitchen.envs import END_EFFECTOR_SITE, KitchenPixelEnv, KitchenStateEnv
from sb3_fog.envs.kitchen.joint_type_fix import (
    get_joint_qpos,
    get_joint_qvel,
    patch_joint_type_comparison,
    set_joint_qpos,
    set_joint_qvel,
)
from sb3_fog.envs.kitchen.rendering import KITCHEN_VIEW, KitchenRenderer, KitchenView, use_collision_meshes_for_arm
from sb3_fog.envs.kitchen.tasks import KITCHEN_TASKS, achieved_tasks
from sb3_fog.envs.layout import StateLayout

KITCHEN_ID = "sb3_fog/Kitchen-v0"
PIXEL_KITCHEN_ID = "sb3_fog/PixelKitchen-v0"
#: Policy steps per episode (METRA's Kitchen).
KITCHEN_EPISODE_STEPS = 50

_KITCHEN_ENVS: dict[str, str] = {
    KITCHEN_ID: "sb3_fog.envs.kitchen.envs:KitchenStateEnv",
    PIXEL_KITCHEN_ID: "sb3_fog.envs.kitchen.envs:KitchenPixelEnv",
}


def register_kitchen_envs() -> None:
    """Register ``sb3_fog/Kitchen-v0`` and ``sb3_fog/PixelKitchen-v0`` (idempotent; imports neither mujoco
    nor gymnasium-robotics)."""
    for env_id, entry_point in _KITCHEN_ENVS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry_point, max_episode_steps=KITCHEN_EPISODE_STEPS)


def kitchen_layouts() -> dict[str, StateLayout]:
    """:class:`sb3_fog.envs.StateLayout` of both kitchen ids: the end effector's x and y in ``info["true_state"]``."""
    return {env_id: StateLayout(position_dims=(0, 1), state_key="true_state", counts_tasks=True) for env_id in _KITCHEN_ENVS}


KITCHEN_LAYOUTS: dict[str, StateLayout] = kitchen_layouts()


__all__ = [
    "END_EFFECTOR_SITE",
    "KITCHEN_EPISODE_STEPS",
    "KITCHEN_ID",
    "KITCHEN_LAYOUTS",
    "KITCHEN_TASKS",
    "KITCHEN_VIEW",
    "PIXEL_KITCHEN_ID",
    "KitchenPixelEnv",
    "KitchenRenderer",
    "KitchenStateEnv",
    "KitchenView",
    "achieved_tasks",
    "get_joint_qpos",
    "get_joint_qvel",
    "kitchen_layouts",
    "patch_joint_type_comparison",
    "register_kitchen_envs",
    "set_joint_qpos",
    "set_joint_qvel",
    "use_collision_meshes_for_arm",
]
