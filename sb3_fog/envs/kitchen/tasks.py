"""The seven Franka Kitchen tasks and which of them a configuration achieves."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from sb3_fog.extras import require

#: The seven Franka Kitchen tasks, with gymnasium-robotics' names.
KITCHEN_TASKS: tuple[str, ...] = (
    "microwave",
    "kettle",
    "light switch",
    "top burner",
    "bottom burner",
    "slide cabinet",
    "hinge cabinet",
)


def achieved_tasks(qpos: np.ndarray, tasks: Iterable[str] = KITCHEN_TASKS, threshold: float | None = None) -> list[str]:
    """The tasks whose objects are within ``threshold`` of their goal configuration in ``qpos``.

    The goals, the joints of each task and the default threshold (``BONUS_THRESH``, 0.3, a Euclidean
    distance over the task's joint positions) are gymnasium-robotics'.

    Example::

        >>> from gymnasium_robotics.envs.franka_kitchen.kitchen_env import OBS_ELEMENT_GOALS, OBS_ELEMENT_INDICES
        >>> qpos = np.zeros(30)
        >>> qpos[OBS_ELEMENT_INDICES["microwave"]] = OBS_ELEMENT_GOALS["microwave"]
        >>> achieved_tasks(qpos)
        ['microwave']

    :param qpos: the kitchen's 30 joint positions (``data.qpos``).
    :param tasks: the tasks to check, in the order of the result.
    :param threshold: the success distance (default: gymnasium-robotics' ``BONUS_THRESH``).
    :return: the achieved tasks.
    """
    # gymnasium-robotics imports mujoco, which must wait for the GL backend (sb3_fog.envs.rendering).
    kitchen_env = require("gymnasium_robotics.envs.franka_kitchen.kitchen_env", "The kitchen envs")
    goals, indices = kitchen_env.OBS_ELEMENT_GOALS, kitchen_env.OBS_ELEMENT_INDICES

    threshold = kitchen_env.BONUS_THRESH if threshold is None else float(threshold)
    qpos = np.asarray(qpos, dtype=np.float64)
    achieved = []
    for task in tasks:
        if task not in goals:
            raise ValueError(f"unknown kitchen task {task!r}; the tasks are {list(KITCHEN_TASKS)}")
        if np.linalg.norm(qpos[indices[task]] - goals[task]) < threshold:
            achieved.append(task)
    return achieved


__all__ = ["KITCHEN_TASKS", "achieved_tasks"]
