"""The MuJoCo 4 fix for gymnasium-robotics' joint helpers, without which ``FrankaKitchen-v1`` cannot be built.

gymnasium_robotics.utils.mujoco_utils (1.4.2 and before) checks a joint's type with
``assert joint_type in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE)``, where
``joint_type`` is ``model.jnt_type[id]``, an ``np.int32``. ``x in (a, b)`` evaluates ``a == x``, and
MuJoCo 4's enums compare unequal to numpy integers (``np.int32(3) == mjJNT_HINGE`` is True, the
reverse is False), so the assertion fails for every hinge and slide joint and the kitchen raises a
bare ``AssertionError`` when it is built. :func:`get_joint_qpos`, :func:`get_joint_qvel`,
:func:`set_joint_qpos` and :func:`set_joint_qvel` do the same job comparing plain ints;
:func:`patch_joint_type_comparison` puts them in gymnasium-robotics' place where its own fail.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from sb3_fog.extras import require

if TYPE_CHECKING:
    import mujoco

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
    nothing is changed. The kitchen envs call it before they build the base env.

    Example::

        >>> replaced = patch_joint_type_comparison()
        >>> patch_joint_type_comparison() == replaced  # a second call changes nothing
        True

    :return: the names of the replaced functions (empty when none needed it).
    """
    global _patched
    if _patched is not None:
        return _patched
    mujoco_utils = require("gymnasium_robotics.utils.mujoco_utils", "The kitchen envs")  # imports mujoco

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


__all__ = ["get_joint_qpos", "get_joint_qvel", "patch_joint_type_comparison", "set_joint_qpos", "set_joint_qvel"]
