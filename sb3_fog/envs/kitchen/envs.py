"""The Franka Kitchen envs: gymnasium-robotics' ``KitchenEnv`` with all seven tasks, observed as states or frames.

Both envs never terminate (finishing every task ends nothing: skill discovery runs the whole
episode) and repeat each action twice (a policy step lasts 2 x 0.08 s); action repeat, frame
stacking and ``render()`` are :class:`~sb3_fog.envs.mujoco_env.WrappedMujocoEnv`'s.

``info`` holds, at reset and at every step:

- ``tasks_achieved``: the tasks whose objects are within gymnasium-robotics' ``BONUS_THRESH`` (0.3,
  Euclidean) of their goal configuration now, computed here from the noise-free joint positions (the
  base env's own bookkeeping removes a task once done, so it cannot say what holds now);
- ``eef_position``: ``[x, y, z]`` of the gripper's ``end_effector`` site, in metres;
- ``true_state``: the same ``[x, y, z]``, for metrics and x-y plots (:data:`~sb3_fog.envs.kitchen.KITCHEN_LAYOUTS`);
- ``qpos``: all 30 joint positions (9 robot, 21 objects; a copy);
- ``task_reward_base`` (steps only): the base env's reward summed over the repeated steps (the number
  of tasks achieved at each), also returned as the reward; FoG and METRA ignore it.

The 59 observation dims of :class:`KitchenStateEnv` are the base env's ``observation`` entry (with
its small uniform noise, scaled by ``robot_noise_ratio`` and ``object_noise_ratio``)::

    0-8    robot joint positions: 7 arm hinges, 2 finger slides
    9-17   robot joint velocities (same order)
    18-25  oven: 4 knob hinges, each followed by its burner slide (bottom right, bottom left,
           top right, top left)
    26-27  light switch slide, light hinge
    28     slide cabinet
    29-30  left and right hinge cabinet doors
    31     microwave door
    32-38  kettle: position x, y, z and orientation quaternion
    39-58  the object velocities (20: the kettle's free joint has 6)
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from gymnasium import spaces, utils

from sb3_fog.envs.kitchen.joint_type_fix import patch_joint_type_comparison
from sb3_fog.envs.kitchen.rendering import KITCHEN_VIEW, KitchenRenderer, KitchenView
from sb3_fog.envs.kitchen.tasks import KITCHEN_TASKS, achieved_tasks
from sb3_fog.envs.mujoco_env import WrappedMujocoEnv
from sb3_fog.extras import require

if TYPE_CHECKING:
    from gymnasium_robotics.envs.franka_kitchen.franka_env import FrankaRobot
    from gymnasium_robotics.envs.franka_kitchen.kitchen_env import KitchenEnv

#: The gripper site whose position is the true state.
END_EFFECTOR_SITE = "end_effector"


class KitchenStateEnv(WrappedMujocoEnv):
    """Franka Kitchen with a flat 59-dim observation, all seven tasks tracked and no termination.

    The action is gymnasium-robotics' (9 joint velocities in ``[-1, 1]``); see the module docstring for
    the observation and ``info``. :meth:`set_state` takes all 30 joint positions and 29 velocities.

    Example::

        >>> env = KitchenStateEnv()
        >>> obs, info = env.reset(seed=0)
        >>> obs.shape, env.action_space.shape, sorted(info)
        ((59,), (9,), ['eef_position', 'qpos', 'tasks_achieved', 'true_state'])
        >>> obs, reward, terminated, truncated, info = env.step(np.zeros(9))
        >>> terminated, reward == info["task_reward_base"], round(env.dt, 2)
        (False, True, 0.16)
        >>> env.close()

    :param action_repeat: base-env steps per step, with the same action.
    :param robot_noise_ratio: scale of the base env's uniform noise on the robot's observations.
    :param object_noise_ratio: scale of its noise on the objects' observations.
    :param render_mode: ``None`` or ``"rgb_array"`` (``render()`` returns a frame from ``view``).
    :param view: the camera of ``render()`` (and of the pixel env's observations).
    :param width: frame width of ``render()``.
    :param height: frame height of ``render()``.
    :param coarse_arm: draw the arm's collision meshes in frames
        (:func:`~sb3_fog.envs.kitchen.rendering.use_collision_meshes_for_arm`).
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 6}

    def __init__(
        self,
        action_repeat: int = 2,
        robot_noise_ratio: float = 0.01,
        object_noise_ratio: float = 0.0005,
        render_mode: str | None = None,
        view: KitchenView = KITCHEN_VIEW,
        width: int = 64,
        height: int = 64,
        coarse_arm: bool = True,
    ) -> None:
        utils.EzPickle.__init__(
            self, action_repeat, robot_noise_ratio, object_noise_ratio, render_mode, view, width, height, coarse_arm
        )
        self.view, self.coarse_arm = view, bool(coarse_arm)
        self._noise = {"robot_noise_ratio": robot_noise_ratio, "object_noise_ratio": object_noise_ratio}
        super().__init__(action_repeat, render_mode, width, height)
        self._eef_site = self.base.model.site(END_EFFECTOR_SITE).id

    def current_info(self) -> dict[str, Any]:
        """``info`` of the current state (without ``task_reward_base``), e.g. after :meth:`set_state`."""
        self._sync_kinematics()
        return self._info()

    # --- WrappedMujocoEnv's hooks --------------------------------------------------------------------
    def _build_base(self) -> KitchenEnv:
        patch_joint_type_comparison()
        # gymnasium-robotics imports mujoco: only now, after WrappedMujocoEnv chose the GL backend.
        kitchen_env = require("gymnasium_robotics.envs.franka_kitchen.kitchen_env", "The kitchen envs")

        return kitchen_env.KitchenEnv(
            tasks_to_complete=list(KITCHEN_TASKS),
            terminate_on_tasks_completed=False,
            remove_task_when_completed=False,
            **self._noise,
        )

    @property
    def _physics(self) -> FrankaRobot:
        return self.base.robot_env  # the base env is a GoalEnv around it: 0.08 s per step

    def _make_renderer(self) -> KitchenRenderer:
        return KitchenRenderer(self.base.model, self.view, self.width, self.height, self.coarse_arm)

    def _state_space(self) -> spaces.Space:
        return self.base.observation_space["observation"]

    def _state_observation(self, base_observation: dict[str, Any]) -> np.ndarray:
        return np.asarray(base_observation["observation"], dtype=np.float64)

    def _info(self) -> dict[str, Any]:
        data = self.base.data
        eef = data.site_xpos[self._eef_site].astype(np.float64)  # a copy
        return {
            "tasks_achieved": achieved_tasks(data.qpos),
            "eef_position": eef,
            "true_state": eef.copy(),
            "qpos": data.qpos.copy(),
        }


class KitchenPixelEnv(KitchenStateEnv):
    """Franka Kitchen seen through a fixed camera: the last 3 64x64 RGB frames stacked, ``uint8``
    ``(64, 64, 9)``, oldest first (at reset the first frame fills the stack). Dynamics, actions and
    ``info`` are :class:`KitchenStateEnv`'s.

    Example::

        >>> env = KitchenPixelEnv()
        >>> obs, info = env.reset(seed=0)
        >>> obs.shape, obs.dtype.name, info["true_state"].shape
        ((64, 64, 9), 'uint8', (3,))
        >>> env.close()

    :param frame_stack: frames per observation.
    :param kwargs: as for :class:`KitchenStateEnv` (``width`` and ``height`` set the frame size).
    """

    def __init__(self, frame_stack: int = 3, **kwargs: Any) -> None:
        self.frame_stack = frame_stack
        super().__init__(**kwargs)
        utils.EzPickle.__init__(self, frame_stack, **kwargs)


__all__ = ["END_EFFECTOR_SITE", "KitchenPixelEnv", "KitchenStateEnv"]
