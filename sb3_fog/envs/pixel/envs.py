"""Pixel versions of Gymnasium's HalfCheetah, Ant and Humanoid, and the Puppet humanoid.

Each env wraps one of Gymnasium's MuJoCo envs (``HalfCheetahEnv``, ``AntEnv``, ``HumanoidEnv`` of
v5) built from its own model with a colour-gradient floor and a tracking camera
(:mod:`sb3_fog.envs.pixel.models`), and observes 64x64 RGB frames from that camera:

- observation: the last 3 frames stacked along channels, ``uint8`` of shape ``(64, 64, 9)``, oldest
  first (the last 3 channels are the current frame); at reset the first frame fills the stack;
- action repeat 2: one step runs the base env's ``step`` twice with the same action and sums its
  rewards (the reward is the base env's task reward, also in ``info["task_reward_base"]``);
- no early termination (the humanoid and the ant have ``terminate_when_unhealthy=False``);
- the true state in ``info``: ``x_position``, ``y_position``, ``z_position`` (torso height),
  ``pitch`` (cheetah only), ``qpos`` (a copy) and ``true_state``, a float vector with a fixed layout
  per env (``state_keys``) for metrics.

The base env's own ``frame_skip`` (5 by default) stays; pass ``frame_skip=...`` to change it.
"""

from __future__ import annotations

import os
import tempfile
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from gymnasium import utils

from sb3_fog.envs.frame_stack import FrameStack
from sb3_fog.envs.mujoco_env import WrappedMujocoEnv
from sb3_fog.envs.pixel.floors import CHEETAH_FLOOR, HUMANOID_FLOOR, QUADRUPED_FLOOR, Floor
from sb3_fog.envs.pixel.models import (
    ANCHOR_BODY,
    CAMERA,
    HEAD_SITE,
    PuppetString,
    TrackingCamera,
    paint_floor,
    pixel_model_xml,
)
from sb3_fog.envs.rendering import CameraRenderer

if TYPE_CHECKING:
    import mujoco
    from gymnasium.envs.mujoco.mujoco_env import MujocoEnv


class PixelMujocoEnv(WrappedMujocoEnv):
    """Base class: a Gymnasium MuJoCo env observed through stacked frames of a tracking camera.

    Subclasses say which model (``asset``), base env (:meth:`_make_base`), floor, camera and state
    keys to use. Action repeat, frame stacking, ``render()`` and the rest are
    :class:`~sb3_fog.envs.mujoco_env.WrappedMujocoEnv`'s.

    :param floor: the floor (default: the env's ``default_floor``).
    :param camera: the tracking camera (default: the env's ``default_camera``).
    :param action_repeat: base-env steps per step, with the same action.
    :param frame_stack: frames per observation.
    :param width: frame width in pixels.
    :param height: frame height in pixels.
    :param render_mode: ``None`` or ``"rgb_array"`` (``render()`` then returns the current frame).
    :param base_kwargs: passed to the base env (e.g. ``frame_skip``, ``reset_noise_scale``).
    """

    #: Gymnasium's model file.
    asset: ClassVar[str]
    default_floor: ClassVar[Floor]
    default_camera: ClassVar[TrackingCamera]
    #: The layout of ``info["true_state"]``.
    state_keys: ClassVar[tuple[str, ...]] = ("x_position", "y_position", "z_position")
    #: Arguments of the base env that this env fixes (no early termination, cheap state observations).
    base_defaults: ClassVar[dict[str, Any]] = {}
    # The camera tracks the centre of mass (mj_comPos places it) and the puppet's string is a tendon
    # (mj_tendon draws it where the bodies are).
    kinematics_stages = ("mj_kinematics", "mj_comPos", "mj_tendon", "mj_camlight")

    def __init__(
        self,
        floor: Floor | None = None,
        camera: TrackingCamera | None = None,
        action_repeat: int = 2,
        frame_stack: int = 3,
        width: int = 64,
        height: int = 64,
        render_mode: str | None = None,
        **base_kwargs: Any,
    ) -> None:
        utils.EzPickle.__init__(self, floor, camera, action_repeat, frame_stack, width, height, render_mode, **base_kwargs)
        if not hasattr(type(self), "asset"):
            raise TypeError(f"{type(self).__name__} is a base class: use one of its subclasses (e.g. PixelCheetahEnv)")
        self.floor = floor if floor is not None else self.default_floor
        self.camera = camera if camera is not None else self.default_camera
        self.frame_stack = frame_stack
        self._base_kwargs = {**self.base_defaults, **base_kwargs}
        super().__init__(action_repeat, render_mode, width, height)
        self._renderer = self._make_renderer()  # now, so that a missing GL backend shows at once
        self._torso = self.base.model.body(self.camera.body).id

    # --- what subclasses provide -------------------------------------------------------------------
    def _make_base(self, xml_file: str, **kwargs: Any) -> MujocoEnv:
        """Build the Gymnasium env from the edited model file."""
        raise NotImplementedError(f"{type(self).__name__} must say which Gymnasium env to build")

    def _puppet(self) -> PuppetString | None:
        """The string to hang the robot from (only the puppet has one)."""
        return None

    def _named_state(self) -> dict[str, float]:
        """The true state's named parts for ``info`` (the kinematics are up to date when called)."""
        qpos = self.base.data.qpos
        return {
            "x_position": float(qpos[0]),
            "y_position": float(qpos[1]),
            "z_position": float(self.base.data.xpos[self._torso, 2]),
        }

    # --- the env -----------------------------------------------------------------------------------
    def _build_base(self) -> MujocoEnv:
        xml = pixel_model_xml(self.asset, self.floor, self.camera, self._puppet())
        # Gymnasium's MujocoEnv loads its model from a file; the file is only read while it is built.
        handle, path = tempfile.mkstemp(prefix="sb3_fog_", suffix=".xml")
        try:
            with os.fdopen(handle, "w") as file:
                file.write(xml)
            base = self._make_base(path, **self._base_kwargs)
        finally:
            os.unlink(path)
        paint_floor(base.model, self.floor)  # before a renderer uploads the texture
        return base

    def _make_renderer(self) -> CameraRenderer:
        return CameraRenderer(self.base.model, CAMERA, width=self.width, height=self.height)

    def _info(self) -> dict[str, Any]:
        named = self._named_state()
        return {
            **named,
            "qpos": self.base.data.qpos.copy(),
            "true_state": np.array([named[key] for key in self.state_keys], dtype=np.float64),
        }


class PixelCheetahEnv(PixelMujocoEnv):
    """Gymnasium's HalfCheetah seen from the side over a floor that runs from green-blue (x < 0) to
    yellow-orange (x > 0). ``info["true_state"]`` is ``[x, z, pitch]`` (like ``sb3_fog/HalfCheetah-v0``'s
    first three state dims); ``pitch`` is the unlimited root hinge angle ``qpos[2]``.

    Example::

        >>> env = PixelCheetahEnv()
        >>> obs, info = env.reset(seed=0)
        >>> obs.shape, obs.dtype.name, sorted(info)
        ((64, 64, 9), 'uint8', ['pitch', 'qpos', 'true_state', 'x_position', 'y_position', 'z_position'])
        >>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        >>> reward == info["task_reward_base"], env.dt
        (True, 0.1)
        >>> env.close()
    """

    asset = "half_cheetah.xml"
    default_floor = CHEETAH_FLOOR
    default_camera = TrackingCamera(distance=3.0, elevation=25.0)
    state_keys = ("x_position", "z_position", "pitch")

    def _make_base(self, xml_file: str, **kwargs: Any) -> MujocoEnv:
        from sb3_fog.envs.total_mass import HalfCheetahEnv

        return HalfCheetahEnv(xml_file=xml_file, **kwargs)

    def _named_state(self) -> dict[str, float]:
        qpos = self.base.data.qpos
        return {
            "x_position": float(qpos[0]),
            "y_position": 0.0,
            "z_position": float(self.base.data.xpos[self._torso, 2]),
            "pitch": float(qpos[2]),
        }


class PixelQuadrupedEnv(PixelMujocoEnv):
    """Gymnasium's Ant seen from behind and above over a 2-D gradient floor whose bottom-left quadrant
    (x < 0, y < 0) turns pink-purple. ``info["true_state"]`` is ``[x, y, z]``.

    Example::

        >>> env = PixelQuadrupedEnv()
        >>> obs, info = env.reset(seed=0)
        >>> obs.shape, env.action_space.shape, info["true_state"].shape  # x, y, z
        ((64, 64, 9), (8,), (3,))
        >>> env.close()
    """

    asset = "ant.xml"
    default_floor = QUADRUPED_FLOOR
    default_camera = TrackingCamera(distance=4.0, elevation=40.0)
    base_defaults = {"terminate_when_unhealthy": False, "include_cfrc_ext_in_observation": False}

    def _make_base(self, xml_file: str, **kwargs: Any) -> MujocoEnv:
        from gymnasium.envs.mujoco.ant_v5 import AntEnv

        return AntEnv(xml_file=xml_file, **kwargs)


class PixelHumanoidEnv(PixelMujocoEnv):
    """Gymnasium's Humanoid seen from behind and above over a 2-D gradient floor.
    ``info["true_state"]`` is ``[x, y, z]`` (``z_position`` is the torso height). Under random actions
    it falls within a second; it is not reset then (no early termination).

    Example::

        >>> env = PixelHumanoidEnv()
        >>> obs, info = env.reset(seed=0)
        >>> obs.shape, env.action_space.shape, round(info["z_position"], 1), round(env.dt, 3)
        ((64, 64, 9), (17,), 1.4, 0.03)
        >>> env.close()
    """

    asset = "humanoid.xml"
    default_floor = HUMANOID_FLOOR
    default_camera = TrackingCamera(distance=4.0, elevation=30.0)
    # The base env's state observation is not used: skip its costlier parts.
    base_defaults = {
        "terminate_when_unhealthy": False,
        "include_cinert_in_observation": False,
        "include_cvel_in_observation": False,
        "include_qfrc_actuator_in_observation": False,
        "include_cfrc_ext_in_observation": False,
    }

    def _make_base(self, xml_file: str, **kwargs: Any) -> MujocoEnv:
        from gymnasium.envs.mujoco.humanoid_v5 import HumanoidEnv

        return HumanoidEnv(xml_file=xml_file, **kwargs)


class PuppetAnchor:
    """Keeps the puppet's anchor (a mocap body) straight above the string's end on the head.

    :param model: a model built with a :class:`~sb3_fog.envs.pixel.models.PuppetString`.
    :param height: the anchor's height above the floor.
    """

    def __init__(self, model: mujoco.MjModel, height: float) -> None:
        self._mocap = int(model.body(ANCHOR_BODY).mocapid[0])
        self._head = model.site(HEAD_SITE).id
        self.height = float(height)

    def follow(self, data: mujoco.MjData) -> None:
        """Move the anchor above the head (the head's position from the last kinematics)."""
        data.mocap_pos[self._mocap, :2] = data.site_xpos[self._head, :2]
        data.mocap_pos[self._mocap, 2] = self.height


class PixelPuppetEnv(PixelHumanoidEnv):
    """The humanoid on a string: the FoG paper's "Puppet" (its appendix "Modified Humanoid").

    A string ties the top of the head to an anchor above it; the anchor follows the head across the
    floor, so the string pulls straight up and never holds the humanoid back. It is slack while the
    humanoid stands on its legs and goes taut when the torso sinks below about 1.18 m (see
    :class:`~sb3_fog.envs.pixel.models.PuppetString`), so the humanoid stays upright under random actions,
    its feet reach the floor, and a push moves it along.

    Example::

        >>> env = PixelPuppetEnv()
        >>> _ = env.reset(seed=0)
        >>> heights = [env.step(env.action_space.sample())[4]["z_position"] for _ in range(50)]
        >>> min(heights) > 1.0  # random actions, and still on its feet (or hanging just above them)
        True
        >>> env.close()

    :param string: the string (anchor height and length).
    :param kwargs: as for :class:`PixelMujocoEnv`.
    """

    def __init__(self, string: PuppetString | None = None, **kwargs: Any) -> None:
        self.string = string if string is not None else PuppetString()
        super().__init__(**kwargs)
        utils.EzPickle.__init__(self, string, **kwargs)
        self._anchor = PuppetAnchor(self.base.model, self.string.anchor_height)

    def _puppet(self) -> PuppetString:
        return self.string

    def _before_base_step(self) -> None:
        self._anchor.follow(self.base.data)

    def _after_state_set(self) -> None:
        self._anchor.follow(self.base.data)


__all__ = [
    "FrameStack",
    "PixelCheetahEnv",
    "PixelHumanoidEnv",
    "PixelMujocoEnv",
    "PixelPuppetEnv",
    "PixelQuadrupedEnv",
    "PuppetAnchor",
]
