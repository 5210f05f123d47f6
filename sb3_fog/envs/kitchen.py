"""Franka Kitchen (gymnasium-robotics' ``FrankaKitchen-v1``) for skill discovery, from states or pixels.

=============================  ===============================  ========  ============================
id                             observation                      episode   true state
=============================  ===============================  ========  ============================
``sb3_fog/Kitchen-v0``         59 floats (robot and objects)    50 steps  end effector ``[x, y, z]``
``sb3_fog/PixelKitchen-v0``    ``uint8`` ``(64, 64, 9)`` frames 50 steps  end effector ``[x, y, z]``
=============================  ===============================  ========  ============================

Both envs wrap gymnasium-robotics' ``KitchenEnv`` with all seven tasks (:data:`KITCHEN_TASKS`), never
terminate (finishing every task ends nothing: skill discovery runs the whole episode) and repeat each
action twice (a policy step lasts 2 x 0.08 s). METRA's Kitchen runs 50-step episodes and measures
how many of the tasks its skills achieve (:func:`sb3_fog.metrics.kitchen_task_coverage`); the
end effector's x-y (:data:`KITCHEN_LAYOUTS`) is for plots: its reach is about a metre, so a state
coverage in 1x1 m cells says little here.

``info`` holds, at reset and at every step:

- ``tasks_achieved``: the tasks whose objects are within gymnasium-robotics' ``BONUS_THRESH`` (0.3,
  Euclidean) of their goal configuration now, computed here from the noise-free joint positions (the
  base env's own bookkeeping removes a task once done, so it cannot say what holds now);
- ``eef_position``: ``[x, y, z]`` of the gripper's ``end_effector`` site, in metres;
- ``true_state``: the same ``[x, y, z]``, for metrics and x-y plots (:data:`KITCHEN_LAYOUTS`);
- ``qpos``: all 30 joint positions (9 robot, 21 objects; a copy);
- ``task_reward_base`` (steps only): the base env's reward summed over the repeated steps (the number
  of tasks achieved at each), also returned as the reward; FoG and METRA ignore it.

The 59 observation dims are the base env's ``observation`` entry (with its small uniform noise, scaled
by ``robot_noise_ratio`` and ``object_noise_ratio``)::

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

On MuJoCo 4 the installed gymnasium-robotics fails with a bare ``AssertionError``: see
:func:`patch_joint_type_comparison`, which the envs apply when they are built.

Example::

    >>> register_kitchen_envs()
    >>> env = gym.make(KITCHEN_ID)
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, info["true_state"].shape, info["tasks_achieved"], env.spec.max_episode_steps
    ((59,), (3,), [], 50)
    >>> env.close()
"""

from __future__ import annotations

import copy
import os
import sys
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces, utils

from sb3_fog.envs.layout import StateLayout
from sb3_fog.envs.pixel.envs import FrameStack
from sb3_fog.envs.rendering import RenderingBackendError, import_mujoco, make_fast_renderer

if TYPE_CHECKING:
    from types import ModuleType

    import mujoco

KITCHEN_ID = "sb3_fog/Kitchen-v0"
PIXEL_KITCHEN_ID = "sb3_fog/PixelKitchen-v0"
#: Policy steps per episode (METRA's Kitchen).
KITCHEN_EPISODE_STEPS = 50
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
#: The gripper site whose position is the true state.
END_EFFECTOR_SITE = "end_effector"
#: The root body of the robot arm (the bodies below it are the arm).
_ARM_ROOT_BODY = "panda0_link0"
#: A geom group that MuJoCo's default visual options do not draw (groups 0-2 are drawn).
_HIDDEN_GROUP = 5


# --- the MuJoCo 4 joint-type fix ----------------------------------------------------------------------
#
# gymnasium_robotics.utils.mujoco_utils (1.4.2 and before) checks a joint's type with
# ``assert joint_type in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE)``, where
# ``joint_type`` is ``model.jnt_type[id]``, an ``np.int32``. ``x in (a, b)`` evaluates ``a == x``, and
# MuJoCo 4's enums compare unequal to numpy integers (``np.int32(3) == mjJNT_HINGE`` is True, the
# reverse is False), so the assertion fails for every hinge and slide joint. The four functions below
# do the same job comparing plain ints.

#: The functions of ``gymnasium_robotics.utils.mujoco_utils`` that this module can replace.
_PATCHABLE = ("get_joint_qpos", "get_joint_qvel", "set_joint_qpos", "set_joint_qvel")
#: What :func:`patch_joint_type_comparison` replaced (``None`` until it has run).
_patched: tuple[str, ...] | None = None


def _joint_span(model: mujoco.MjModel, name: str, velocity: bool) -> slice:
    """The slice of ``qpos`` (or of ``qvel`` when ``velocity``) that joint ``name`` occupies."""
    import mujoco  # already imported: the caller holds a model
    joint_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
    if joint_id == -1:
        raise ValueError(f"the model has no joint named {name!r}")
    joint_type = int(model.jnt_type[joint_id])
    if joint_type == int(mujoco.mjtJoint.mjJNT_FREE):
        width = 6 if velocity else 7
    elif joint_type == int(mujoco.mjtJoint.mjJNT_BALL):
        width = 3 if velocity else 4
    else:  # hinge or slide
        width = 1
    start = int(model.jnt_dofadr[joint_id] if velocity else model.jnt_qposadr[joint_id])
    return slice(start, start + width)


def get_joint_qpos(model: mujoco.MjModel, data: mujoco.MjData, name: str) -> np.ndarray:
    """A copy of the position coordinates of joint ``name`` (7 free, 4 ball, 1 hinge or slide)."""
    return data.qpos[_joint_span(model, name, velocity=False)].copy()


def get_joint_qvel(model: mujoco.MjModel, data: mujoco.MjData, name: str) -> np.ndarray:
    """A copy of the velocity coordinates of joint ``name`` (6 free, 3 ball, 1 hinge or slide)."""
    return data.qvel[_joint_span(model, name, velocity=True)].copy()


def set_joint_qpos(model: mujoco.MjModel, data: mujoco.MjData, name: str, value: Any) -> None:
    """Set the position coordinates of joint ``name``."""
    span = _joint_span(model, name, velocity=False)
    data.qpos[span] = np.broadcast_to(np.asarray(value, dtype=np.float64), (span.stop - span.start,))


def set_joint_qvel(model: mujoco.MjModel, data: mujoco.MjData, name: str, value: Any) -> None:
    """Set the velocity coordinates of joint ``name``."""
    span = _joint_span(model, name, velocity=True)
    data.qvel[span] = np.broadcast_to(np.asarray(value, dtype=np.float64), (span.stop - span.start,))


_REPLACEMENTS: dict[str, Callable[..., Any]] = {
    "get_joint_qpos": get_joint_qpos,
    "get_joint_qvel": get_joint_qvel,
    "set_joint_qpos": set_joint_qpos,
    "set_joint_qvel": set_joint_qvel,
}


def _fails_on_hinge(function: Callable[..., Any], name: str) -> bool:
    """Whether ``function`` (one of :data:`_PATCHABLE`) raises the joint-type assertion on a hinge joint."""
    import mujoco  # already imported by gymnasium_robotics.utils.mujoco_utils
    model = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><body><joint name='probe' type='hinge'/><geom size='0.1'/></body></worldbody></mujoco>"
    )
    data = mujoco.MjData(model)
    arguments = (model, data, "probe", 0.0) if name.startswith("set_") else (model, data, "probe")
    try:
        function(*arguments)
    except AssertionError:
        return True
    return False


def patch_joint_type_comparison() -> tuple[str, ...]:
    """Make gymnasium-robotics' joint helpers work on MuJoCo 4 (idempotent; only where needed).

    ``get_joint_qpos``, ``get_joint_qvel``, ``set_joint_qpos`` and ``set_joint_qvel`` of
    ``gymnasium_robotics.utils.mujoco_utils`` assert that a joint's type, an ``np.int32``, is ``in`` a
    tuple of MuJoCo enums; MuJoCo 4's enums compare unequal to numpy integers, so every hinge and
    slide joint fails that assertion (``FrankaKitchen-v1`` raises a bare ``AssertionError`` when it is
    built). Each function is tried on a one-hinge model; those that fail are replaced by this
    module's versions, which compare ``int`` values, in ``mujoco_utils`` and in every loaded
    ``gymnasium_robotics`` module that imported them by name. Where the installed versions work,
    nothing is changed.

    Example::

        >>> replaced = patch_joint_type_comparison()
        >>> patch_joint_type_comparison() == replaced  # a second call changes nothing
        True

    :return: the names of the replaced functions (empty when none needed it).
    """
    global _patched
    if _patched is not None:
        return _patched
    from gymnasium_robotics.utils import mujoco_utils  # imports mujoco

    originals = {name: getattr(mujoco_utils, name) for name in _PATCHABLE if hasattr(mujoco_utils, name)}
    broken = {name: function for name, function in originals.items() if _fails_on_hinge(function, name)}
    for module_name, module in list(sys.modules.items()):
        if module is None or not (module_name == "gymnasium_robotics" or module_name.startswith("gymnasium_robotics.")):
            continue
        for name, original in broken.items():
            if getattr(module, name, None) is original:
                setattr(module, name, _REPLACEMENTS[name])
    _patched = tuple(broken)
    return _patched


# --- tasks ----------------------------------------------------------------------------------------------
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
    from gymnasium_robotics.envs.franka_kitchen.kitchen_env import BONUS_THRESH, OBS_ELEMENT_GOALS, OBS_ELEMENT_INDICES

    threshold = BONUS_THRESH if threshold is None else float(threshold)
    qpos = np.asarray(qpos, dtype=np.float64)
    achieved = []
    for task in tasks:
        if task not in OBS_ELEMENT_GOALS:
            raise ValueError(f"unknown kitchen task {task!r}; the tasks are {list(KITCHEN_TASKS)}")
        if np.linalg.norm(qpos[OBS_ELEMENT_INDICES[task]] - OBS_ELEMENT_GOALS[task]) < threshold:
            achieved.append(task)
    return achieved


# --- rendering ----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class KitchenView:
    """A fixed free camera: it looks at ``lookat`` from ``distance`` metres, at ``azimuth`` and ``elevation``
    degrees (MuJoCo's ``MjvCamera`` conventions).

    :param lookat: the point looked at (world coordinates).
    :param distance: the camera's distance from it.
    :param azimuth: horizontal angle in degrees.
    :param elevation: vertical angle in degrees (negative: from above).
    """

    lookat: tuple[float, float, float] = (-0.3, 0.5, 2.0)
    distance: float = 1.86
    azimuth: float = 90.0
    elevation: float = -60.0

    def camera(self) -> mujoco.MjvCamera:
        """A new ``mujoco.MjvCamera`` with this view."""
        mujoco = import_mujoco()
        camera = mujoco.MjvCamera()
        camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        camera.lookat[:] = self.lookat
        camera.distance = self.distance
        camera.azimuth = self.azimuth
        camera.elevation = self.elevation
        return camera


#: The view of LEXA's and METRA's pixel Kitchen: from behind and above the arm, over the stove, with
#: the microwave on the left and the arm large in the frame.
KITCHEN_VIEW = KitchenView()


def _arm_bodies(model: mujoco.MjModel) -> set[int]:
    """The ids of the robot arm's bodies (the subtree of :data:`_ARM_ROOT_BODY`)."""
    root = model.body(_ARM_ROOT_BODY).id
    bodies = {root}
    for body in range(root + 1, model.nbody):  # MuJoCo numbers a body after its parent
        if int(model.body_parentid[body]) in bodies:
            bodies.add(body)
    return bodies


def use_collision_meshes_for_arm(model: mujoco.MjModel) -> None:
    """Draw the arm's collision meshes (~250 triangles per link) instead of its visual meshes (~15,000).

    The arm's visual meshes hold 134,000 of the kitchen's 140,000 visible triangles, and software
    rendering spends its time on them; at 64x64 the convex collision hulls look almost the same and
    render about six times faster. Only drawing changes (geom groups, colours): call it on a copy of
    the model used for rendering alone.

    :param model: the kitchen model to edit in place.
    """
    mujoco = import_mujoco()
    mesh = int(mujoco.mjtGeom.mjGEOM_MESH)
    visual_groups = (0, 1, 2)
    for body in _arm_bodies(model):
        geoms = [g for g in range(model.ngeom) if int(model.geom_bodyid[g]) == body and int(model.geom_type[g]) == mesh]
        visual = [g for g in geoms if int(model.geom_group[g]) in visual_groups]
        collision = [g for g in geoms if int(model.geom_group[g]) not in visual_groups]
        if not visual or not collision:  # e.g. the fingers: boxes for collision, light meshes to see
            continue
        look = visual[0]  # the collision hulls take the colour of the mesh they stand in for
        shown_group, rgba, material = int(model.geom_group[look]), model.geom_rgba[look].copy(), int(model.geom_matid[look])
        for geom in visual:
            model.geom_group[geom] = _HIDDEN_GROUP
        for geom in collision:
            model.geom_group[geom] = shown_group
            model.geom_rgba[geom] = rgba
            model.geom_matid[geom] = material


class KitchenRenderer:
    """Renders RGB frames of the kitchen from a fixed :class:`KitchenView`, fast on a CPU.

    It draws from its own copy of the model, so that its visual settings (see
    :func:`sb3_fog.envs.rendering.make_fast_renderer` and :func:`use_collision_meshes_for_arm`) never
    touch the simulated model.

    :param model: the kitchen model (not changed).
    :param view: the camera.
    :param width: frame width in pixels.
    :param height: frame height in pixels.
    :param coarse_arm: draw the arm's collision meshes (:func:`use_collision_meshes_for_arm`).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        view: KitchenView = KITCHEN_VIEW,
        width: int = 64,
        height: int = 64,
        coarse_arm: bool = True,
    ) -> None:
        self._model = copy.deepcopy(model)
        if coarse_arm:
            use_collision_meshes_for_arm(self._model)
        self._camera = view.camera()
        self._renderer: mujoco.Renderer | None = make_fast_renderer(self._model, width=width, height=height)

    def render(self, data: mujoco.MjData) -> np.ndarray:
        """The frame of ``data`` (its kinematics must be up to date), ``(height, width, 3)`` uint8."""
        if self._renderer is None:
            raise RuntimeError("render() called after close()")
        self._renderer.update_scene(data, camera=self._camera)
        return self._renderer.render()

    def close(self) -> None:
        """Free the GL context (idempotent)."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


# --- the envs ---------------------------------------------------------------------------------------
def _import_mujoco_maybe_without_rendering() -> ModuleType:
    """``mujoco`` for an env that may never render: with the headless GL backend where it is installed
    (so that a pixel env made later in the same process can render), and without one where it is not
    (a state env must not need a GL library)."""
    before = os.environ.get("MUJOCO_GL")
    try:
        return import_mujoco()
    except RenderingBackendError:
        if before is None:  # undo the default that the check chose
            os.environ.pop("MUJOCO_GL", None)
        import mujoco

        return mujoco


class KitchenStateEnv(gym.Env[np.ndarray, np.ndarray], utils.EzPickle):
    """Franka Kitchen with a flat 59-dim observation, all seven tasks tracked and no termination.

    The action is gymnasium-robotics' (9 joint velocities in ``[-1, 1]``); see the module docstring for
    the observation and ``info``.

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
    :param coarse_arm: draw the arm's collision meshes in frames (:func:`use_collision_meshes_for_arm`).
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
        if action_repeat < 1:
            raise ValueError(f"action_repeat must be >= 1, got {action_repeat}")
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.action_repeat = int(action_repeat)
        self.render_mode = render_mode
        self.view, self.width, self.height, self.coarse_arm = view, int(width), int(height), bool(coarse_arm)
        self._renderer: KitchenRenderer | None = None
        # Pick the GL backend before gymnasium-robotics imports mujoco: MuJoCo reads MUJOCO_GL only then.
        self._mujoco = import_mujoco() if self._renders_frames() else _import_mujoco_maybe_without_rendering()
        patch_joint_type_comparison()
        from gymnasium_robotics.envs.franka_kitchen.kitchen_env import KitchenEnv

        self.base = KitchenEnv(
            tasks_to_complete=list(KITCHEN_TASKS),
            terminate_on_tasks_completed=False,
            remove_task_when_completed=False,
            object_noise_ratio=object_noise_ratio,
            robot_noise_ratio=robot_noise_ratio,
        )
        self._eef_site = self.base.model.site(END_EFFECTOR_SITE).id
        self.action_space = self.base.action_space
        self.observation_space = self._make_observation_space()
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / self.dt))}

    # --- what the pixel env changes ------------------------------------------------------------------
    def _renders_frames(self) -> bool:
        """Whether this env needs a renderer (for observations or for ``render()``)."""
        return self.render_mode == "rgb_array"

    def _make_observation_space(self) -> spaces.Space:
        return self.base.observation_space["observation"]

    def _observation(self, base_observation: dict[str, Any], reset: bool) -> np.ndarray:
        return np.asarray(base_observation["observation"], dtype=np.float64)

    # --- the env -------------------------------------------------------------------------------------
    @property
    def dt(self) -> float:
        """Simulated seconds per step (the base env's 0.08 s times the action repeat)."""
        return float(self.base.robot_env.dt) * self.action_repeat

    @property
    def model(self) -> mujoco.MjModel:
        """The MuJoCo model."""
        return self.base.model

    @property
    def data(self) -> mujoco.MjData:
        """The MuJoCo data."""
        return self.base.data

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        base_observation, _ = self.base.reset(seed=seed)
        self._sync_kinematics()
        return self._observation(base_observation, reset=True), self._info()

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        action = np.asarray(action, dtype=np.float64)
        if action.shape != self.action_space.shape:
            raise ValueError(f"{type(self).__name__} takes actions of shape {self.action_space.shape}, got {action.shape}")
        total_reward = 0.0
        for _ in range(self.action_repeat):
            # The base never terminates (terminate_on_tasks_completed=False); its truncation is the
            # registered TimeLimit's job here.
            base_observation, reward, _, _, _ = self.base.step(action)
            total_reward += float(reward)
        self._sync_kinematics()
        info = self._info()
        info["task_reward_base"] = total_reward
        return self._observation(base_observation, reset=False), total_reward, False, False, info

    def set_state(self, qpos: np.ndarray, qvel: np.ndarray) -> None:
        """Set all joint positions (30) and velocities (29); ``info`` of the next step reflects them.

        :param qpos: joint positions, as ``info["qpos"]``.
        :param qvel: joint velocities.
        """
        self.base.robot_env.set_state(np.asarray(qpos, dtype=np.float64), np.asarray(qvel, dtype=np.float64))

    def current_info(self) -> dict[str, Any]:
        """``info`` of the current state (without ``task_reward_base``), e.g. after :meth:`set_state`."""
        self._sync_kinematics()
        return self._info()

    def render_frame(self) -> np.ndarray:
        """The current frame from ``view`` (``(height, width, 3)`` uint8), whatever ``render_mode`` is."""
        if self._renderer is None:
            self._renderer = KitchenRenderer(self.base.model, self.view, self.width, self.height, self.coarse_arm)
        self._sync_kinematics()
        return self._renderer.render(self.base.data)

    def render(self) -> np.ndarray | None:
        """The current frame when ``render_mode="rgb_array"``; ``None`` otherwise."""
        if self.render_mode != "rgb_array":
            gym.logger.warn(f"{type(self).__name__}.render() needs render_mode='rgb_array' (got {self.render_mode!r})")
            return None
        return self.render_frame()

    def close(self) -> None:
        renderer = getattr(self, "_renderer", None)
        if renderer is not None:
            renderer.close()
            self._renderer = None
        base = getattr(self, "base", None)
        if base is not None:
            base.close()

    def _sync_kinematics(self) -> None:
        # After mj_step, body and site poses belong to the start of the last substep. Recompute only the
        # kinematics (not mj_forward, which would also change the solver's warm start and so the physics)
        # so that the end effector and the frame show the state that the observation reports.
        mujoco, model, data = self._mujoco, self.base.model, self.base.data
        mujoco.mj_kinematics(model, data)
        mujoco.mj_camlight(model, data)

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
        self._stack = FrameStack(frame_stack, int(kwargs.get("height", 64)), int(kwargs.get("width", 64)))
        super().__init__(**kwargs)
        utils.EzPickle.__init__(self, frame_stack, **kwargs)

    def _renders_frames(self) -> bool:
        return True

    def _make_observation_space(self) -> spaces.Space:
        return spaces.Box(0, 255, shape=self._stack.shape, dtype=np.uint8)

    def _observation(self, base_observation: dict[str, Any], reset: bool) -> np.ndarray:
        frame = self.render_frame()
        return self._stack.reset(frame) if reset else self._stack.push(frame)


# --- registration ------------------------------------------------------------------------------------
_KITCHEN_ENVS: dict[str, str] = {
    KITCHEN_ID: "sb3_fog.envs.kitchen:KitchenStateEnv",
    PIXEL_KITCHEN_ID: "sb3_fog.envs.kitchen:KitchenPixelEnv",
}


def register_kitchen_envs() -> None:
    """Register ``sb3_fog/Kitchen-v0`` and ``sb3_fog/PixelKitchen-v0`` (idempotent; imports neither mujoco
    nor gymnasium-robotics)."""
    for env_id, entry_point in _KITCHEN_ENVS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=entry_point, max_episode_steps=KITCHEN_EPISODE_STEPS)


def kitchen_layouts() -> dict[str, StateLayout]:
    """:class:`sb3_fog.envs.StateLayout` of both kitchen ids: the end effector's x and y in ``info["true_state"]``."""
    return {
        env_id: StateLayout(position_dims=(0, 1), state_key="true_state", counts_tasks=True) for env_id in _KITCHEN_ENVS
    }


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
