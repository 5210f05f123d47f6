"""Gymnasium's HalfCheetah without MuJoCo 4's "settotalmass is deprecated" message, and the same model;
and both state bodies (HalfCheetah, Ant) safe to render before training (triton first).

Gymnasium's ``half_cheetah.xml`` asks the compiler to scale the body masses to 14 kg
(``settotalmass="14"``); MuJoCo 4 still does it but prints a deprecation warning at every env
creation. :func:`load_model` compiles the XML without that attribute and then applies what the
compiler did, ``mj_setTotalmass`` and ``mj_setConst``, as MuJoCo's message advises: every array of
the compiled model equals the one compiled with the attribute (``tests/test_envs.py`` checks the
model and a rollout against Gymnasium's ``HalfCheetah-v5``).
"""

from __future__ import annotations

import re
from pathlib import Path

import mujoco
from gymnasium.envs.mujoco.ant_v5 import AntEnv as GymnasiumAntEnv
from gymnasium.envs.mujoco.half_cheetah_v5 import HalfCheetahEnv as GymnasiumHalfCheetahEnv

from sb3_fog.envs.rendering import TritonBeforeRendering

_TOTAL_MASS = re.compile(r'\s+settotalmass="([^"]+)"')


def load_model(path: str | Path) -> mujoco.MjModel:
    """Compile an MJCF file; a ``settotalmass`` in it is applied after compilation instead of by the compiler.

    Files that name other files (meshes, textures, includes) are compiled from their path as they are:
    compiled from a string, their relative paths would not resolve.
    """
    text = Path(path).read_text()
    match = _TOTAL_MASS.search(text)
    if match is None or "file=" in text:
        return mujoco.MjModel.from_xml_path(str(path))
    model = mujoco.MjModel.from_xml_string(_TOTAL_MASS.sub("", text, count=1))
    mujoco.mj_setTotalmass(model, float(match.group(1)))
    mujoco.mj_setConst(model, mujoco.MjData(model))
    return model


class HalfCheetahEnv(TritonBeforeRendering, GymnasiumHalfCheetahEnv):
    """Gymnasium's ``HalfCheetahEnv`` (v5), its model compiled by :func:`load_model`, triton loaded
    before its first frame (:class:`~sb3_fog.envs.rendering.TritonBeforeRendering`); otherwise unchanged."""

    def _initialize_simulation(self) -> tuple[mujoco.MjModel, mujoco.MjData]:
        model = load_model(self.fullpath)
        # as Gymnasium does: only grow the offscreen framebuffer to the render size
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, self.width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, self.height)
        return model, mujoco.MjData(model)


class AntEnv(TritonBeforeRendering, GymnasiumAntEnv):
    """Gymnasium's ``AntEnv`` (v5) with triton loaded before its first frame
    (:class:`~sb3_fog.envs.rendering.TritonBeforeRendering`); otherwise unchanged (its XML sets no total mass)."""
