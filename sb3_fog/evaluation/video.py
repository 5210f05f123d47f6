"""Videos of skills: a few evaluation skills rolled out side by side in one mp4 or gif.

Each skill gets its own render env, and all of them step in lockstep: frame ``t`` of the video is
a grid of frame ``t`` of every skill (up to 2 columns: 4 skills make a 2 x 2 grid), so the skills
can be compared at a glance and only one frame per skill is held in memory. A skill whose episode
ends early holds its last frame. A bar above each tile has the skill's colour in
:func:`sb3_fog.evaluation.plotting.plot_skill_trajectories`; with ``labels`` each tile also carries a text
in its corner (``sb3-fog eval`` writes ``skill i``, the rollout's index in its ``metrics.json``). Episode ``i`` is reset with seed ``seed + i``
as in :func:`sb3_fog.evaluate_skills`, so with the same seed and skills (the first ``k``
evaluation skills) the video shows the first ``k`` evaluated rollouts.

MuJoCo renders headless through EGL (``MUJOCO_GL=egl`` unless already set). Shadows, reflections
and multisampling are switched off: they multiply the render time on a CPU and are not needed to
see what a skill does.

The file type follows the suffix: ``.mp4`` (H.264 through the ffmpeg binary of the ``imageio-ffmpeg``
package: yuv420p, the index at the front, so that every current browser plays it as it loads) or
``.gif`` (imageio's pillow plugin). An mp4 is much smaller than a GIF of the same frames
(docs/gallery.md).
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.envs.registration import EnvSpec, load_env_creator
from gymnasium.wrappers import TimeLimit

from sb3_fog.envs.rendering import backend_failure, configure_gl_backend, load_triton_before_gl, make_env
from sb3_fog.envs.statistics import StateStatistics
from sb3_fog.evaluation.plotting import skill_colors
from sb3_fog.evaluation.rollouts import Predictor
from sb3_fog.extras import require
from sb3_fog.skills import DiscreteSkills, SkillSpace
from sb3_fog.wrappers import SkillEnv
from sb3_fog.wrappers.access import is_skill_env, pass_task_reward, set_skill, skill_space_of

EnvSource = str | EnvSpec | Callable[[], gym.Env]

DEFAULT_RENDER_KWARGS: dict[str, Any] = {"width": 160, "height": 120}
VIDEO_SUFFIXES = (".mp4", ".gif")
#: H.264's constant rate factor of an ``.mp4`` (0: lossless, 51: worst; +6 about halves the file).
#: 20 (imageio's quality 6) is near transparent.
DEFAULT_CRF = 20
#: x264's speed / size trade-off of an ``.mp4``: "veryslow" writes ~20% fewer bytes at the same
#: quality for more encoding time; "medium", x264's default, keeps long videos quick to write.
DEFAULT_PRESET = "medium"
X264_PRESETS = ("ultrafast", "superfast", "veryfast", "faster", "fast", "medium", "slow", "slower", "veryslow")
_COLOR_BAR = 4  # pixels of the skill-coloured bar above each tile
_MAX_COLUMNS = 2


class RenderingUnavailable(RuntimeError):
    """The environment cannot render ``rgb_array`` frames (e.g. ``sb3_fog/PointNav-v0``)."""


def registered_spec(env_id: str) -> EnvSpec:
    """The :class:`EnvSpec` of a registered id, or a ``ValueError`` that lists the ``sb3_fog/`` ids."""
    try:
        return gym.spec(env_id)
    except gym.error.Error as error:
        known = sorted(name for name in gym.registry if name.startswith("sb3_fog/"))
        raise ValueError(f"unknown env id {env_id!r} ({error}); sb3_fog registers {known}") from error


def render_spec_of(env: gym.Env) -> EnvSpec:
    """The spec that rebuilds ``env``'s base environment with its time limit, without its wrappers.

    The callback uses it to make render envs that match the evaluation env (e.g. one made with
    ``gym.make(id, max_episode_steps=20)`` and wrapped in :class:`sb3_fog.SkillEnv`).
    """
    spec = env.unwrapped.spec
    if spec is None:
        raise RenderingUnavailable(
            f"{env.unwrapped} was not made with gym.make, so it cannot be rebuilt for rendering; "
            "pass the video env explicitly (an env id or a factory)"
        )
    max_steps = spec.max_episode_steps
    layer: gym.Env = env
    while isinstance(layer, gym.Wrapper):
        if isinstance(layer, TimeLimit):
            max_steps = layer._max_episode_steps
            break
        layer = layer.env
    return dataclasses.replace(spec, max_episode_steps=max_steps, additional_wrappers=())


def _render_modes(spec: EnvSpec) -> list[str]:
    creator = load_env_creator(spec.entry_point) if isinstance(spec.entry_point, str) else spec.entry_point
    return list(getattr(creator, "metadata", {}).get("render_modes", []))


def _prepare_gl() -> None:
    configure_gl_backend()  # a bogus or missing backend: RenderingBackendError, not an OpenGL traceback
    load_triton_before_gl()


def make_render_env(source: EnvSource, render_kwargs: dict[str, Any] | None = None) -> gym.Env:
    """An env that renders ``rgb_array`` frames.

    :param source: a registered id or an :class:`EnvSpec` (made with ``render_mode="rgb_array"``
        and ``render_kwargs``), or a factory that returns an env already in ``rgb_array`` mode.
    :param render_kwargs: extra ``gym.make`` arguments for ids and specs (default: 160 x 120 frames,
        the ``width`` and ``height`` of MuJoCo envs).
    :raises RenderingUnavailable: when the env has no ``rgb_array`` render mode.
    """
    os.environ.setdefault("MUJOCO_GL", "egl")  # before MuJoCo makes its first GL context
    if callable(source) and not isinstance(source, EnvSpec):
        _prepare_gl()
        env = source()
        if env.render_mode != "rgb_array":
            raise RenderingUnavailable(f"the env factory made an env with render_mode={env.render_mode!r}, not 'rgb_array'")
        return env
    spec = registered_spec(source) if isinstance(source, str) else source
    modes = _render_modes(spec)
    if "rgb_array" not in modes:
        # checked before any GL set-up: an env that cannot render says so even where GL is missing
        raise RenderingUnavailable(f"{spec.id} cannot render rgb_array frames (its render modes: {modes})")
    _prepare_gl()
    kwargs = DEFAULT_RENDER_KWARGS if render_kwargs is None else render_kwargs
    # The env checker would render one extra frame per env: a known env needs no checking here.
    return make_env(spec, render_mode="rgb_array", disable_env_checker=True, **kwargs)


def _speed_up_mujoco(env: gym.Env) -> None:
    """Switch off multisampling (before the first render) and shadows / reflections (after)."""
    model = getattr(env.unwrapped, "model", None)
    if model is not None and hasattr(model, "vis"):
        model.vis.quality.offsamples = 0


def _strip_scene_effects(env: gym.Env) -> None:
    renderer = getattr(env.unwrapped, "mujoco_renderer", None)
    viewer = getattr(renderer, "viewer", None)
    scene = getattr(viewer, "scn", None)
    if scene is None:
        return
    import mujoco

    for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION):
        scene.flags[flag] = 0


def _first_frame(env: gym.Env) -> np.ndarray:
    """The first frame, where a MuJoCo env's GL context is made: a GL error becomes RenderingBackendError."""
    try:
        return _frame(env)
    except RenderingUnavailable:
        raise
    except Exception as error:  # FatalError, NullFunctionError, AttributeError: whatever the backend raises
        if getattr(env.unwrapped, "mujoco_renderer", None) is None:
            raise
        name = env.spec.id if env.spec is not None else type(env.unwrapped).__name__
        raise backend_failure(error, f"rendering {name}") from error


def _frame(env: gym.Env) -> np.ndarray:
    frame = env.render()
    if not isinstance(frame, np.ndarray) or frame.ndim != 3 or frame.shape[2] not in (3, 4):
        raise RenderingUnavailable(f"render() returned {type(frame).__name__}, not an H x W x 3 rgb array")
    return np.ascontiguousarray(frame[:, :, :3], dtype=np.uint8)


def _label_tile(tile: np.ndarray, text: str) -> np.ndarray:
    """``tile`` with ``text`` in its top-left corner, white on a dark box (legible on any floor)."""
    from PIL import Image, ImageDraw

    image = Image.fromarray(tile)
    draw = ImageDraw.Draw(image)
    _, _, right, bottom = draw.textbbox((3, 2), text)
    draw.rectangle((0, 0, min(right + 3, tile.shape[1] - 1), bottom + 2), fill=(0, 0, 0))
    draw.text((3, 2), text, fill=(255, 255, 255))
    return np.asarray(image)


def _grid(tiles: list[np.ndarray], colors: np.ndarray, labels: Sequence[str] | None = None) -> np.ndarray:
    """Tiles (with a colour bar on top, and a label in the corner) in rows of up to 2, padded to
    multiples of 16 pixels."""
    if labels is not None:
        tiles = [_label_tile(tile, label) for tile, label in zip(tiles, labels, strict=True)]
    height, width = tiles[0].shape[:2]
    columns = min(_MAX_COLUMNS, len(tiles))
    rows = -(-len(tiles) // columns)
    tile_height = height + _COLOR_BAR
    # Video codecs work on 16 x 16 blocks: padding here keeps imageio from rescaling the frames.
    canvas = np.zeros((-(-rows * tile_height // 16) * 16, -(-columns * width // 16) * 16, 3), dtype=np.uint8)
    for index, (tile, color) in enumerate(zip(tiles, colors, strict=True)):
        top, left = (index // columns) * tile_height, (index % columns) * width
        canvas[top : top + _COLOR_BAR, left : left + width] = (np.asarray(color[:3]) * 255).astype(np.uint8)
        canvas[top + _COLOR_BAR : top + tile_height, left : left + width] = tile
    return canvas


def open_video_writer(path: Path, fps: float, crf: int = DEFAULT_CRF, preset: str = DEFAULT_PRESET) -> Any:
    """An imageio writer of ``path``'s type, to which frames are appended (``append_data``) and closed.

    :param path: an ``.mp4`` or ``.gif`` file.
    :param fps: frames per second.
    :param crf: H.264's constant rate factor of an ``.mp4`` (see :data:`DEFAULT_CRF`); a GIF ignores it.
    :param preset: x264's preset of an ``.mp4`` (one of :data:`X264_PRESETS`); a GIF ignores it.
    :raises sb3_fog.extras.MissingExtra: an ``.mp4`` without the ``imageio-ffmpeg`` package.
    :raises ValueError: a ``crf`` or ``preset`` x264 does not know.
    """
    import imageio.v2 as imageio

    if path.suffix == ".mp4":
        require("imageio_ffmpeg", "mp4 videos", alternative="or write a .gif")
        if not 0 <= crf <= 51 or preset not in X264_PRESETS:
            raise ValueError(f"need crf in 0..51 and preset in {X264_PRESETS}; got {crf}, {preset!r}")
        # yuv420p (the only format every browser decodes) and the index (moov) before the frames, so
        # that a browser plays the file as it arrives; quality=None, or imageio would add its own -crf.
        return imageio.get_writer(
            path,
            format="FFMPEG",
            mode="I",
            fps=fps,
            codec="libx264",
            quality=None,
            pixelformat="yuv420p",
            output_params=["-crf", str(crf), "-preset", preset, "-movflags", "+faststart"],
        )
    # GIF frame durations are in milliseconds (stored in 10 ms steps); loop=0 repeats forever.
    return imageio.get_writer(path, format="GIF", mode="I", duration=1000.0 / fps, loop=0)


def record_skill_video(
    model: Predictor | None,
    env_id_or_factory: EnvSource,
    skills: np.ndarray,
    path: str | Path,
    fps: float = 30,
    max_skills: int = 4,
    render_kwargs: dict[str, Any] | None = None,
    skill_space: SkillSpace | None = None,
    deterministic: bool = True,
    seed: int = 0,
    frame_every: int = 1,
    state_normalization: StateStatistics | None | str = "model",
    labels: Sequence[str] | None = None,
    crf: int = DEFAULT_CRF,
    preset: str = DEFAULT_PRESET,
) -> Path:
    """Roll out the first ``max_skills`` skills in lockstep and write them side by side to ``path``.

    Example (HalfCheetah renders; the point env does not and raises :class:`RenderingUnavailable`)::

        model = FoG.load("fog_halfcheetah.zip", device="cpu")
        skills = model.skill_space.evaluation_skills(4, np.random.default_rng(0))
        record_skill_video(model, "sb3_fog/HalfCheetah-v0", skills, "skills.mp4")

    :param model: anything with SB3's ``predict`` on ``[s, z]`` observations; ``None``: random actions.
    :param env_id_or_factory: a registered id or :class:`EnvSpec` (made with
        ``render_mode="rgb_array"`` and ``render_kwargs``), or a factory returning an env in
        ``rgb_array`` mode. A plain env is wrapped in :class:`sb3_fog.SkillEnv` with the skill
        space; an env that already is one is used as it is.
    :param skills: shape ``(n, D)``; the first ``max_skills`` are recorded.
    :param path: the ``.mp4`` or ``.gif`` file to write.
    :param fps: frames per second of the video.
    :param max_skills: the most skills in the video.
    :param render_kwargs: ``gym.make`` arguments for ids (default ``{"width": 160, "height": 120}``).
    :param skill_space: the skill space; by default ``model.skill_space`` (FoG / METRA models).
    :param deterministic: mean actions (as in evaluation).
    :param seed: episode ``i`` is reset with seed ``seed + i``.
    :param frame_every: keep every ``frame_every``-th frame (2 halves the file).
    :param state_normalization: the fixed statistics the policy's states are normalised with when a
        plain env is wrapped here: ``"model"`` (the default) takes the model's own
        (``model.state_normalization``, saved by FoG / METRA; none for other models), ``None`` means
        raw states. Without them a model trained on normalised states sees raw ones and does
        something else than in its evaluation.
    :param labels: a text per recorded skill, drawn in the corner of its tile (e.g. ``"skill 3"``, so
        that a tile can be told from the others and found in ``metrics.json``); ``None``: no text.
    :param crf: H.264's constant rate factor of an ``.mp4`` (0 lossless to 51 worst, :data:`DEFAULT_CRF`);
        the gallery's pages, meant to be mailed, use 25. A ``.gif`` ignores it.
    :param preset: x264's preset of an ``.mp4`` (:data:`DEFAULT_PRESET`; the gallery uses "veryslow").
    :return: the path written.
    :raises RenderingUnavailable: when the env cannot render ``rgb_array`` frames.
    :raises RenderingBackendError: when MuJoCo's GL backend (``MUJOCO_GL``) is bogus, missing or cannot start.
    """
    path = Path(path)
    if path.suffix not in VIDEO_SUFFIXES:
        raise ValueError(f"the video file must end in one of {VIDEO_SUFFIXES}, got {path.name!r}")
    if frame_every < 1 or max_skills < 1 or fps <= 0:
        raise ValueError(f"need frame_every >= 1, max_skills >= 1 and fps > 0; got {frame_every}, {max_skills}, {fps}")
    skill_space = skill_space if skill_space is not None else getattr(model, "skill_space", None)
    if skill_space is None:
        raise ValueError("the model has no skill_space (a stock SB3 model?): pass skill_space=")
    skills = np.atleast_2d(np.asarray(skills, dtype=np.float32))[:max_skills]
    if len(skills) == 0:
        raise ValueError("no skills to record")
    skills = np.stack([skill_space.validate(skill) for skill in skills])
    if labels is not None:
        labels = [str(label) for label in labels][: len(skills)]
        if len(labels) != len(skills):
            raise ValueError(f"need a label per recorded skill ({len(skills)}), got {len(labels)}")
    if isinstance(state_normalization, str):
        if state_normalization != "model":
            raise ValueError(f"state_normalization must be 'model', None or StateStatistics, got {state_normalization!r}")
        state_normalization = getattr(model, "state_normalization", None)

    envs: list[gym.Env] = []
    writer = None
    try:
        for _ in skills:
            envs.append(_skill_env(make_render_env(env_id_or_factory, render_kwargs), skill_space, state_normalization))
        observations = []
        for index, (env, skill) in enumerate(zip(envs, skills, strict=True)):
            set_skill(env, skill)
            _speed_up_mujoco(env)
            observations.append(env.reset(seed=seed + index)[0])
        # The first render creates each viewer; its scene flags can only be switched off after that.
        for env in envs:
            _first_frame(env)
            _strip_scene_effects(env)
        tiles = [_frame(env) for env in envs]
        colors = skill_colors(skills, discrete=isinstance(skill_space, DiscreteSkills))
        path.parent.mkdir(parents=True, exist_ok=True)
        writer = open_video_writer(path, fps, crf, preset)
        writer.append_data(_grid(tiles, colors, labels))
        running = [True] * len(envs)
        step = 0
        action_rng = np.random.default_rng(seed)
        while any(running):
            step += 1
            keep = step % frame_every == 0
            for index, env in enumerate(envs):
                if not running[index]:
                    continue
                if model is None:
                    action = action_rng.uniform(env.action_space.low, env.action_space.high).astype(env.action_space.dtype)
                else:
                    action, _ = model.predict(observations[index], deterministic=deterministic)
                observations[index], _, terminated, truncated, _ = env.step(action)
                running[index] = not (terminated or truncated)
                if keep or not running[index]:  # render only the frames that are written (or held)
                    tiles[index] = _frame(env)
            if keep or not any(running):
                writer.append_data(_grid(tiles, colors, labels))
    except BaseException:
        if writer is not None:  # leave no half-written video behind
            writer.close()
            writer = None
            path.unlink(missing_ok=True)
        raise
    finally:
        if writer is not None:
            writer.close()
        for env in envs:
            env.close()
    return path


def _skill_env(env: gym.Env, skill_space: SkillSpace, state_normalization: StateStatistics | None) -> gym.Env:
    if not is_skill_env(env):
        return SkillEnv(env, skills=skill_space, state_normalization=state_normalization)
    if skill_space_of(env) != skill_space:
        raise ValueError(f"the env's skills {skill_space_of(env)} differ from {skill_space}")
    pass_task_reward(env)  # a video needs no reward
    return env
