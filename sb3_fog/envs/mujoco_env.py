"""WrappedMujocoEnv: the base class of the kitchen and pixel envs, a MuJoCo env built around another one.

The Franka Kitchen envs (:mod:`sb3_fog.envs.kitchen`) and the pixel envs (:mod:`sb3_fog.envs.pixel`)
each hold a *base* env (gymnasium-robotics' ``KitchenEnv``, one of Gymnasium's ``MujocoEnv``) and
add the same things to it, all of them here:

- action repeat: a step runs the base env's ``step`` ``action_repeat`` times with the same action and
  sums its rewards (returned, and in ``info["task_reward_base"]``); it ends early only where the base
  env terminates (neither does with this package's settings);
- the observation: with ``frame_stack`` frames, the last ``frame_stack`` frames of
  :meth:`~WrappedMujocoEnv.render_frame` stacked along channels (:class:`~sb3_fog.envs.frame_stack.FrameStack`,
  at reset the first frame fills the stack); without, what the subclass reads from the base env's
  observation (:meth:`~WrappedMujocoEnv._state_observation`);
- ``dt``, ``model``, ``data``, ``set_state``, ``render()`` (``"rgb_array"`` only) and ``close()``;
- the kinematics recomputed after every step and reset, so that frames and ``info`` show the state
  that the observation reports.

A subclass sets what its hooks read, then calls ``WrappedMujocoEnv.__init__``; it builds the base env
(:meth:`~WrappedMujocoEnv._build_base`) and the renderer (:meth:`~WrappedMujocoEnv._make_renderer`)
and writes ``info`` (:meth:`~WrappedMujocoEnv._info`).
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any, ClassVar, Protocol

import gymnasium as gym
import numpy as np
from gymnasium import spaces, utils

from sb3_fog.envs.frame_stack import FrameStack
from sb3_fog.envs.rendering import RenderingBackendError, import_mujoco

if TYPE_CHECKING:
    from collections.abc import Callable
    from types import ModuleType

    import mujoco


class FrameRenderer(Protocol):
    """What renders an env's frames (:class:`~sb3_fog.envs.rendering.CameraRenderer`,
    :class:`~sb3_fog.envs.kitchen.KitchenRenderer`)."""

    def render(self, data: mujoco.MjData) -> np.ndarray: ...

    def close(self) -> None: ...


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


class WrappedMujocoEnv(gym.Env[np.ndarray, np.ndarray], utils.EzPickle):
    """Base class: a base MuJoCo env with action repeat, frames from a fixed renderer and the true
    state in ``info`` (see the module docstring).

    A subclass sets ``frame_stack`` (``None``, the default, for a state observation) and what its
    :meth:`_build_base` needs before it calls this ``__init__``, and provides :meth:`_build_base`,
    :meth:`_make_renderer` and :meth:`_info`; a state env also :meth:`_state_space` and
    :meth:`_state_observation`.

    :param action_repeat: base-env steps per step, with the same action.
    :param render_mode: ``None`` or ``"rgb_array"`` (``render()`` then returns the current frame).
    :param width: frame width in pixels.
    :param height: frame height in pixels.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 10}
    #: Frames per observation; ``None``: the observation is the subclass's :meth:`_state_observation`.
    frame_stack: int | None = None
    #: The MuJoCo functions that bring body, site and camera poses up to date after a step, in order.
    kinematics_stages: ClassVar[tuple[str, ...]] = ("mj_kinematics", "mj_camlight")

    def __init__(self, action_repeat: int, render_mode: str | None, width: int, height: int) -> None:
        if action_repeat < 1:
            raise ValueError(f"action_repeat must be >= 1, got {action_repeat}")
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.action_repeat = int(action_repeat)
        self.render_mode = render_mode
        self.width, self.height = int(width), int(height)
        self._renderer: FrameRenderer | None = None
        self._stack = FrameStack(self.frame_stack, self.height, self.width) if self.frame_stack is not None else None
        # Pick the GL backend before the base env imports mujoco: MuJoCo reads MUJOCO_GL only then.
        renders = self._stack is not None or render_mode == "rgb_array"
        self._mujoco = import_mujoco() if renders else _import_mujoco_maybe_without_rendering()
        self._kinematics: tuple[Callable[[mujoco.MjModel, mujoco.MjData], None], ...] = tuple(
            getattr(self._mujoco, stage) for stage in self.kinematics_stages
        )
        self.base = self._build_base()
        self.action_space = self.base.action_space
        self.observation_space = (
            spaces.Box(0, 255, shape=self._stack.shape, dtype=np.uint8) if self._stack is not None else self._state_space()
        )
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / self.dt))}

    # --- what subclasses provide -------------------------------------------------------------------
    def _build_base(self) -> Any:
        """Build the base env (``mujoco`` is imported, with the GL backend chosen, when this is called)."""
        raise NotImplementedError(f"{type(self).__name__} must say which base env to build")

    def _make_renderer(self) -> FrameRenderer:
        """The renderer of :meth:`render_frame` (made at the first frame unless the subclass makes it earlier)."""
        raise NotImplementedError(f"{type(self).__name__} must say how to render its frames")

    def _info(self) -> dict[str, Any]:
        """``info`` of the current state (the kinematics are up to date when called)."""
        raise NotImplementedError(f"{type(self).__name__} must say what its info holds")

    def _state_space(self) -> spaces.Space:
        """The observation space without ``frame_stack``."""
        raise NotImplementedError(f"{type(self).__name__} observes states: it must give their space")

    def _state_observation(self, base_observation: Any) -> np.ndarray:
        """The observation without ``frame_stack``, from the base env's last observation."""
        raise NotImplementedError(f"{type(self).__name__} observes states: it must say which")

    @property
    def _physics(self) -> Any:
        """The Gymnasium ``MujocoEnv`` that steps the simulation (its ``dt`` and ``set_state``): the base env."""
        return self.base

    def _before_base_step(self) -> None:
        """Called before each base-env step (the puppet moves its anchor here)."""

    def _after_state_set(self) -> None:
        """Called after reset and :meth:`set_state`."""

    # --- the env -----------------------------------------------------------------------------------
    @property
    def dt(self) -> float:
        """Simulated seconds per step (the base env's ``dt`` times the action repeat)."""
        return float(self._physics.dt) * self.action_repeat

    @property
    def model(self) -> mujoco.MjModel:
        """The MuJoCo model (the base env's)."""
        return self.base.model

    @property
    def data(self) -> mujoco.MjData:
        """The MuJoCo data (the base env's)."""
        return self.base.data

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        base_observation, _ = self.base.reset(seed=seed)
        self._after_state_set()
        self._sync_kinematics()
        return self._observation(base_observation, reset=True), self._info()

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        action = np.asarray(action, dtype=np.float64)
        if action.shape != self.action_space.shape:
            raise ValueError(f"{type(self).__name__} takes actions of shape {self.action_space.shape}, got {action.shape}")
        total_reward, terminated = 0.0, False
        for _ in range(self.action_repeat):
            self._before_base_step()
            # Truncation is the registered TimeLimit's job; the base envs never terminate with this
            # package's settings, only where a caller turned early termination back on.
            base_observation, reward, terminated, _, _ = self.base.step(action)
            total_reward += float(reward)
            if terminated:
                break
        self._sync_kinematics()
        observation = self._observation(base_observation, reset=False)
        info = self._info()
        info["task_reward_base"] = total_reward
        return observation, total_reward, bool(terminated), False, info

    def set_state(self, qpos: np.ndarray, qvel: np.ndarray) -> None:
        """Set joint positions and velocities (the next observation, and :meth:`render_frame` now, show it)."""
        self._physics.set_state(np.asarray(qpos, dtype=np.float64), np.asarray(qvel, dtype=np.float64))
        self._after_state_set()

    def render_frame(self) -> np.ndarray:
        """The current frame (``(height, width, 3)`` uint8), whatever ``render_mode`` is."""
        if self._renderer is None:
            self._renderer = self._make_renderer()
        self._sync_kinematics()
        return self._renderer.render(self.base.data)

    def render(self) -> np.ndarray | None:
        """The current frame when ``render_mode="rgb_array"``; ``None`` otherwise."""
        if self.render_mode != "rgb_array":
            gym.logger.warn(f"{type(self).__name__}.render() needs render_mode='rgb_array' (got {self.render_mode!r})")
            return None
        return self.render_frame()

    def close(self) -> None:
        """Free the renderer's GL context (a frame after this raises) and close the base env."""
        renderer = getattr(self, "_renderer", None)
        if renderer is not None:
            renderer.close()
        base = getattr(self, "base", None)
        if base is not None:
            base.close()

    def _observation(self, base_observation: Any, reset: bool) -> np.ndarray:
        if self._stack is None:
            return self._state_observation(base_observation)
        frame = self.render_frame()
        return self._stack.reset(frame) if reset else self._stack.push(frame)

    def _sync_kinematics(self) -> None:
        # After mj_step, positions are integrated but body and site poses still belong to the start of
        # the last substep. Recompute only the kinematics (not mj_forward, which would also change the
        # solver's warm start and so the physics) so that frames and info show the state that the
        # observation reports.
        model, data = self.base.model, self.base.data
        for stage in self._kinematics:
            stage(model, data)


__all__ = ["FrameRenderer", "WrappedMujocoEnv"]
