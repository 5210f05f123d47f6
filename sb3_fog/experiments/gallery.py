"""A one-file HTML gallery of a trained model's skills, in the style of a paper's project page.

Usage::

    sb3-fog gallery models/halfcheetah_noflip_fog/model.zip --out gallery_fog/ --skills 16
    # -> gallery_fog/index.html: one self-contained page (every image embedded), to open or to mail

or from Python::

    from sb3_fog.experiments.gallery import build_gallery
    result = build_gallery("runs/tiny/model.zip", "gallery/", n_skills=8)
    print(result.path, result.size_bytes)

``MODEL`` is the ``model.zip`` of a run folder written by ``sb3-fog train``: the run's
``config.yaml`` (next to it) names the env, the score, the region and the evaluation seed, and the
evaluation env is the run's own (:func:`sb3_fog.experiments.builders.build_eval_env`), so the first
skills of the page are those of the run's final evaluation. The page has

* a header: the run's name, method, env, env steps and headline metrics (the run's ``metrics.json``,
  48 skills by default, and those of the page's own skills, re-evaluated on this machine's CPU, with a
  note of why they differ where they do), and the figure of all its skills;
* one card per evaluation skill: its animation (an H.264 MP4 played by ``<video autoplay loop muted>``,
  or with ``format="gif"`` an animated GIF, rendered by :func:`sb3_fog.evaluation.video.record_skill_video`), its trajectory (x-y, or x over time as in
  :func:`sb3_fog.evaluation.plotting.plot_skill_trajectories`; the axes are shared by all cards), the score
  f(s) of each step (``info["score"]`` of :class:`sb3_fog.SkillEnv`, the config's score; 1 without
  one), with the skill vector as caption;
* the run's curves: every scalar metric of ``eval/evaluations.jsonl`` over env steps, the final
  evaluation of ``metrics.json`` marked.

Animations need an env that renders ``rgb_array`` frames and a GL backend (``MUJOCO_GL=egl`` or
``osmesa``, see :mod:`sb3_fog.envs.rendering`). Without them (the point env; a machine without EGL)
the page is written all the same, without animations, and says why; a warning goes to stderr.
The default size (51 frames of 160 x 128 pixels per skill, 10 fps, H.264 at constant rate factor 25)
keeps a page of all 48 HalfCheetah skills small enough to mail, several times smaller than GIFs
(docs/gallery.md).
"""

from __future__ import annotations

import argparse
import base64
import dataclasses
import html
import io
import json
import math
import os
import sys
import tempfile
import time
import zipfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_hex
from matplotlib.figure import Figure
from stable_baselines3.common.base_class import BaseAlgorithm

from sb3_fog.applications.saved_models import load_model
from sb3_fog.envs import StateLayout, layout_of
from sb3_fog.envs.rendering import RenderingBackendError, configure_gl_backend
from sb3_fog.envs.statistics import state_normalization_of
from sb3_fog.evaluation import SkillEvaluation, evaluate_skills
from sb3_fog.evaluation.metrics import is_flipped
from sb3_fog.evaluation.plotting import evaluation_summary, plot_skill_trajectories, skill_colors
from sb3_fog.evaluation.reevaluation import WHY_THEY_DIFFER, cpu_name, differs
from sb3_fog.evaluation.video import X264_PRESETS, RenderingUnavailable, make_render_env, record_skill_video, render_spec_of
from sb3_fog.experiments.builders import build_eval_env, build_score, eval_region, eval_seed
from sb3_fog.experiments.config import ExperimentConfig
from sb3_fog.experiments.runner import EVALUATIONS_FILE, METRICS_FILE, load_run_config
from sb3_fog.registry import METHODS
from sb3_fog.skills import DiscreteSkills, SkillSpace
from sb3_fog.wrappers import SkillEnv, SkillFreeObservation
from sb3_fog.wrappers.access import skill_space_of

PAGE_FILE = "index.html"
DEFAULT_FRAMES = 50
DEFAULT_FPS = 10.0
DEFAULT_WIDTH = 160
#: The animation formats and their MIME types. MP4 (H.264) plays in every current browser and is much
#: smaller than a GIF of the same frames (docs/gallery.md).
ANIMATION_FORMATS = {"mp4": "video/mp4", "gif": "image/gif"}
DEFAULT_FORMAT = "mp4"
#: H.264's constant rate factor and x264 preset of the gallery's MP4s: the largest quality at which 48
#: HalfCheetah skills fit a 3 MB page (crf 23 gave 3.3 MB). The luma PSNR is ~37 dB: enlarged, faint ringing
#: around the moving body and softer colour edges (yuv420p keeps colour at half resolution). "veryslow" takes ~0.3 s per skill, about what a GIF took, for ~20% fewer bytes than "medium".
DEFAULT_CRF = 25
DEFAULT_PRESET = "veryslow"
#: The order of the metrics in the header and the curves; others follow alphabetically.
METRIC_ORDER = (
    "state_coverage",
    "flip_percentage",
    "upside_down_percentage",
    "region_share",
    "region_state_share",
    "safe_state_coverage",
    "task_coverage",
    "mean_score",
    "mean_max_abs_pitch",
    "mean_episode_length",
)
_COLOR_BAR = 4  # the skill-coloured bar sb3_fog.evaluation.video puts above each frame
_PLOT_DPI = 80


class GalleryError(ValueError):
    """Input the gallery cannot use (a file that is no model, a model that does not fit its run's config)."""


@dataclass(frozen=True)
class AnimationSettings:
    """The size of each skill's animation.

    :param frames: the most frames of one animation (every ``frame_every``-th step is kept).
    :param fps: frames per second.
    :param width: frame width in pixels; the height is 3/4 of it, less the 4-pixel colour bar, rounded
        so that frame and bar fill whole 16-pixel video blocks.
    :param format: ``"mp4"`` (H.264, a ``<video>``) or ``"gif"`` (an ``<img>``, several times the bytes).
    :param crf: H.264's constant rate factor of an MP4 (0 lossless to 51 worst; +6 about halves the bytes).
    :param preset: x264's preset of an MP4 (:data:`sb3_fog.evaluation.video.X264_PRESETS`; slower: fewer bytes).
    """

    frames: int = DEFAULT_FRAMES
    fps: float = DEFAULT_FPS
    width: int = DEFAULT_WIDTH
    format: str = DEFAULT_FORMAT
    crf: int = DEFAULT_CRF
    preset: str = DEFAULT_PRESET

    def __post_init__(self) -> None:
        if self.frames < 1 or self.fps <= 0 or self.width < 16:
            raise GalleryError(f"need frames >= 1, fps > 0 and width >= 16; got {self.frames}, {self.fps}, {self.width}")
        if self.format not in ANIMATION_FORMATS:
            raise GalleryError(f"format must be one of {sorted(ANIMATION_FORMATS)}, got {self.format!r}")
        if not 0 <= self.crf <= 51 or self.preset not in X264_PRESETS:
            raise GalleryError(f"need crf in 0..51 and preset in {X264_PRESETS}; got {self.crf}, {self.preset!r}")

    @property
    def mime(self) -> str:
        """The animations' MIME type (``video/mp4``, ``image/gif``)."""
        return ANIMATION_FORMATS[self.format]

    @property
    def is_video(self) -> bool:
        """The animations are videos (a ``<video>`` element), not images."""
        return self.mime.startswith("video/")

    @property
    def height(self) -> int:
        """The frame height: about 3/4 of the width (see the class docstring)."""
        return max(12, round(0.75 * self.width / 16) * 16 - _COLOR_BAR)

    def frame_every(self, episode_length: int) -> int:
        """The stride between kept steps, so that an episode of ``episode_length`` steps fits ``frames``.

        :param episode_length: env steps of the longest episode.
        """
        return max(1, math.ceil(episode_length / self.frames))


@dataclass
class Card:
    """What the page shows of one skill.

    :param index: the skill's evaluation index (its episode is reset with ``seed + index``).
    :param skill: the skill vector.
    :param color: its colour (as in the figures), ``#rrggbb``.
    :param trajectory: the trajectory plot, a PNG data URI.
    :param score: the per-step score plot, a PNG data URI.
    :param stats: short facts of the rollout ("200 steps", "mean f(s) 0.98", ...).
    :param animation: the animation (MP4 or GIF) as a data URI; ``None`` when it could not be rendered.
    """

    index: int
    skill: np.ndarray
    color: str
    trajectory: str
    score: str
    stats: list[str]
    animation: str | None = None


@dataclass
class GalleryResult:
    """What :func:`build_gallery` wrote.

    :param path: the page.
    :param n_skills: cards on it.
    :param n_animations: cards with an animation.
    :param animation_note: why there are no animations (``None``: all rendered).
    :param size_bytes: the page's size.
    :param seconds: wall-clock time taken.
    """

    path: Path
    n_skills: int
    n_animations: int
    animation_note: str | None
    size_bytes: int
    seconds: float


# ------------------------------------------------------------------------------------------ the run
def checked_model_path(model_path: str | Path) -> Path:
    """``model_path`` if it is a zip file, else a clear error.

    :param model_path: the ``model.zip`` of a run folder.
    :raises FileNotFoundError: when there is no such file.
    :raises GalleryError: when it is not a zip file (not a saved SB3 model).
    """
    path = Path(model_path)
    if not path.is_file():
        raise FileNotFoundError(f"model file not found: {path}" + (" (a folder: pass its model.zip)" if path.is_dir() else ""))
    if not zipfile.is_zipfile(path):
        raise GalleryError(f"{path} is not a saved SB3 model (not a zip file)")
    return path


def load_run_model(path: Path, config: ExperimentConfig) -> BaseAlgorithm:
    """Load the model on the CPU as its config's method (:func:`sb3_fog.applications.saved_models.load_model`: a
    file that records its class must hold the method's; an older one loads as the method's class).

    :param path: the model file.
    :param config: its run's config.
    :raises GalleryError: when the file does not load, or holds another algorithm than ``config.method``.
    """
    try:
        return load_model(path, config.method)
    except (ValueError, KeyError, OSError, RuntimeError) as error:
        raise GalleryError(f"could not load {path}: {error}") from error


def evaluation_env(config: ExperimentConfig) -> gym.Env:
    """The run's evaluation env, scoring every state whenever the config has a score.

    :param config: the run's config (``eval.with_score: false`` is overridden: the cards plot f(s)).
    """
    scoring = dataclasses.replace(config, eval=dataclasses.replace(config.eval, with_score=True))
    return build_eval_env(scoring, build_score(config.score, seed=config.seed))


def check_observations(model: BaseAlgorithm, env: gym.Env, config: ExperimentConfig) -> None:
    """Raise :class:`GalleryError` when the model's observations differ from the env's (wrong run folder?)."""
    if model.observation_space.shape != env.observation_space.shape:
        raise GalleryError(
            f"the model sees observations of shape {model.observation_space.shape}, but its run's env "
            f"{config.env.id} gives {env.observation_space.shape}: is the model from this run folder?"
        )


def read_json(path: Path) -> dict[str, Any] | None:
    """A JSON object from ``path``; ``None`` if it is missing or not a JSON object."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def read_evaluations(path: Path) -> list[dict[str, Any]]:
    """The lines of ``evaluations.jsonl`` that are JSON objects with integer ``timesteps`` (a cut line is skipped).

    :param path: the run's ``eval/evaluations.jsonl``.
    """
    if not path.is_file():
        return []
    rows = []
    for line in path.read_text(encoding="utf-8", errors="replace").splitlines():
        try:
            row = json.loads(line)
        except ValueError:
            continue
        if isinstance(row, dict) and isinstance(row.get("timesteps"), int):
            rows.append(row)
    return sorted(rows, key=lambda row: row["timesteps"])


def ordered_metrics(names: Sequence[str]) -> list[str]:
    """``names`` in :data:`METRIC_ORDER`, the others after them alphabetically."""
    known = [name for name in METRIC_ORDER if name in names]
    return known + sorted(set(names) - set(known))


def scalar_metrics(row: dict[str, Any]) -> dict[str, float]:
    """The finite numbers of a metrics mapping (lists, strings, ``timesteps`` and booleans left out)."""
    return {
        key: float(value)
        for key, value in row.items()
        if key != "timesteps" and isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    }


# ------------------------------------------------------------------------------------- rendering
def prepare_rendering() -> str | None:
    """Choose the GL backend before anything imports MuJoCo; return why animations are impossible, or ``None``.

    A backend that cannot start (``MUJOCO_GL`` bogus, EGL missing) would stop MuJoCo's import, and so
    even the rollouts: then MuJoCo is told not to set up GL at all (``MUJOCO_GL=disable``) and the
    page goes without animations.
    """
    try:
        configure_gl_backend()
    except RenderingBackendError as error:
        if "mujoco" not in sys.modules:
            os.environ["MUJOCO_GL"] = "disable"
        return first_line(error)
    return None


def first_line(error: BaseException) -> str:
    """The first line of an error's message (a backend error goes on with install hints)."""
    return next(iter(str(error).splitlines()), type(error).__name__)


def render_env_factory(env: gym.Env, config: ExperimentConfig, settings: AnimationSettings) -> Callable[[], gym.Env]:
    """A factory of render envs that feed the policy what ``env`` feeds it (normalised states included).

    :param env: the evaluation env (a SkillEnv with the run's skills and state statistics).
    :param config: the run's config (FR-SAC's policy takes no skill).
    :param settings: the frame size.
    """
    spec = render_spec_of(env)
    skills = skill_space_of(env)
    statistics = state_normalization_of(env)
    render_kwargs = {"width": settings.width, "height": settings.height}

    def make() -> gym.Env:
        base = make_render_env(spec, render_kwargs)
        wrapped: gym.Env = SkillEnv(base, skills=skills, state_normalization=statistics)
        if not METHODS[config.method].learns_skills:
            wrapped = SkillFreeObservation(wrapped, base.observation_space)
        return wrapped

    return make


def record_animations(
    model: BaseAlgorithm,
    factory: Callable[[], gym.Env],
    evaluation: SkillEvaluation,
    skill_space: SkillSpace,
    settings: AnimationSettings,
    seed: int,
) -> tuple[list[str | None], str | None]:
    """One animation per evaluation skill (a data URI), rolled out as the evaluation did (reset seed ``seed + i``).

    :param model: the policy.
    :param factory: makes the render envs (:func:`render_env_factory`).
    :param evaluation: the evaluation whose skills are animated.
    :param skill_space: the skills' space.
    :param settings: frames, fps, size and format.
    :param seed: the evaluation's seed.
    :return: the animations (``None`` each when rendering is impossible) and why they are missing.
    """
    longest = max(len(trajectory.scores) for trajectory in evaluation.trajectories)
    animations: list[str | None] = []
    with tempfile.TemporaryDirectory(prefix="sb3_fog_gallery_") as folder:
        for index, trajectory in enumerate(evaluation.trajectories):
            path = Path(folder) / f"skill_{index}.{settings.format}"
            try:
                record_skill_video(
                    model,
                    factory,
                    trajectory.skill[None],
                    path,
                    fps=settings.fps,
                    max_skills=1,
                    skill_space=skill_space,
                    seed=seed + index,
                    frame_every=settings.frame_every(longest),
                    crf=settings.crf,
                    preset=settings.preset,
                )
            except (RenderingUnavailable, RenderingBackendError) as error:
                return [None] * len(evaluation.trajectories), f"{type(error).__name__}: {first_line(error)}"
            animations.append(data_uri(path.read_bytes(), settings.mime))
    return animations, None


# ---------------------------------------------------------------------------------------- figures
def data_uri(data: bytes, mime: str) -> str:
    """``data:MIME;base64,...`` of ``data``."""
    return f"data:{mime};base64,{base64.b64encode(data).decode('ascii')}"


def new_figure(width: float, height: float) -> tuple[Figure, Any]:
    """A figure on the Agg canvas (never pyplot) and its one axes; sizes in inches."""
    figure = Figure(figsize=(width, height))
    FigureCanvasAgg(figure)
    return figure, figure.add_subplot()


def png_uri(figure: Figure) -> str:
    """The figure as a PNG data URI (the figure is cleared after)."""
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=_PLOT_DPI)
    figure.clf()
    return data_uri(buffer.getvalue(), "image/png")


def position_limits(evaluation: SkillEvaluation, layout: StateLayout) -> list[tuple[float, float]]:
    """Shared axis limits, with a 5% margin, of every position coordinate over all trajectories."""
    positions = np.concatenate([t.states[:, list(layout.position_dims)] for t in evaluation.trajectories])
    low, high = positions.min(axis=0), positions.max(axis=0)
    if len(low) == 2:  # x-y: one span on both axes, so that the equal-aspect plot fills its square
        centre, half = (low + high) / 2, np.full(2, (high - low).max() / 2)
        low, high = centre - half, centre + half
    margin = np.maximum(0.05 * (high - low), 0.5)
    return [(float(lo - pad), float(hi + pad)) for lo, hi, pad in zip(low, high, margin, strict=True)]


def trajectory_figure(
    evaluation: SkillEvaluation, index: int, layout: StateLayout, limits: list[tuple[float, float]], discrete: bool
) -> str:
    """One skill's trajectory as the evaluation figure draws it (x-y, or x over time), as a PNG data URI.

    :param evaluation: the evaluation.
    :param index: the skill's index.
    :param layout: where position and pitch lie in the state.
    :param limits: the shared axis limits (:func:`position_limits`).
    :param discrete: one-hot skills (colour by index).
    """
    figure, axis = new_figure(2.6, 2.1)
    single = dataclasses.replace(evaluation, trajectories=[evaluation.trajectories[index]])
    plot_skill_trajectories(single, layout, title="", discrete=discrete, axis=axis)
    axis.set_xlim(*limits[0])
    if len(limits) == 2:
        axis.set_aspect("equal", adjustable="box")  # the limits are fixed (and square): the box adjusts
        axis.set_ylim(*limits[1])
    else:  # one row of the x-over-skill plot: its height is time
        axis.set_ylabel("time (upwards)", fontsize=7)
        axis.set_yticks([])
        axis.set_ylim(-0.05, 0.85)
    axis.tick_params(labelsize=6)
    axis.xaxis.label.set_fontsize(7)
    axis.yaxis.label.set_fontsize(7)
    legend = axis.get_legend()
    if legend is not None:
        legend.remove()
    figure.tight_layout(pad=0.3)
    return png_uri(figure)


def score_figure(scores: np.ndarray, color: str) -> str:
    """The score f(s) of each step of one episode, as a PNG data URI.

    :param scores: one score per step.
    :param color: the skill's colour.
    """
    figure, axis = new_figure(2.6, 1.15)
    steps = np.arange(1, len(scores) + 1)
    axis.plot(steps, scores, color=color, lw=1.2)
    axis.fill_between(steps, scores, color=color, alpha=0.15, lw=0)
    low, high = (float(scores.min()), float(scores.max())) if len(scores) else (0.0, 1.0)
    if low >= 0.0 and high <= 1.0:
        axis.set_ylim(-0.05, 1.05)
    axis.set_xlim(1, max(2, len(scores)))
    axis.set_xlabel("step", fontsize=7, labelpad=1)
    axis.set_ylabel("f(s)", fontsize=7)
    axis.tick_params(labelsize=6)
    axis.grid(True, lw=0.3, alpha=0.5)
    figure.tight_layout(pad=0.3)
    return png_uri(figure)


def overview_figure(evaluation: SkillEvaluation, layout: StateLayout, discrete: bool) -> str:
    """All the page's skills in one figure (:func:`sb3_fog.evaluation.plotting.plot_skill_trajectories`), a PNG data URI."""
    figure = plot_skill_trajectories(evaluation, layout, title=evaluation_summary(evaluation), discrete=discrete)
    return png_uri(figure)


def curve_figures(rows: list[dict[str, Any]], final: dict[str, float], final_steps: int | None) -> list[tuple[str, str]]:
    """One small plot per scalar metric of the periodic evaluations over env steps: ``(metric, data URI)``.

    :param rows: the lines of ``evaluations.jsonl``.
    :param final: the final evaluation's metrics (``metrics.json``), marked at ``final_steps``.
    :param final_steps: env steps of the final model.
    """
    names = ordered_metrics(sorted({name for row in rows for name in scalar_metrics(row)}))
    curves = []
    for name in names:
        points = [(row["timesteps"], scalar_metrics(row)[name]) for row in rows if name in scalar_metrics(row)]
        figure, axis = new_figure(3.0, 2.0)
        steps, values = zip(*points, strict=True)
        axis.plot(steps, values, marker="o", ms=2.5, lw=1.2, color="#3b6fb6")
        if name in final and final_steps is not None:
            axis.scatter([final_steps], [final[name]], marker="*", s=60, color="#d9822b", zorder=3, label="final")
            axis.legend(fontsize=6, loc="best")
        axis.set_title(name.replace("_", " "), fontsize=8)
        axis.set_xlabel("env steps", fontsize=7)
        axis.tick_params(labelsize=6)
        axis.xaxis.get_offset_text().set_fontsize(6)
        axis.grid(True, lw=0.3, alpha=0.5)
        figure.tight_layout(pad=0.4)
        curves.append((name, png_uri(figure)))
    return curves


# ------------------------------------------------------------------------------------------ cards
def skill_caption(skill: np.ndarray, discrete: bool) -> str:
    """The skill vector as text: ``z = (0.52, -0.31)``, or ``z = one-hot 3 of 8``."""
    if discrete:
        return f"z = one-hot {int(np.argmax(skill))} of {len(skill)}"
    return "z = (" + ", ".join(f"{value:+.2f}" for value in np.asarray(skill, dtype=np.float64)) + ")"


def skill_stats(evaluation: SkillEvaluation, index: int, layout: StateLayout, has_score: bool) -> list[str]:
    """Short facts of one rollout: its length, mean score, end position and (bodies that can flip) flips."""
    trajectory = evaluation.trajectories[index]
    end = trajectory.states[-1, list(layout.position_dims)]
    facts = [f"{len(trajectory.scores)} steps"]
    if has_score and len(trajectory.scores):
        facts.append(f"mean f(s) {float(np.mean(trajectory.scores)):.2f}")
    facts.append("end " + ", ".join(f"{axis}={value:.1f}" for axis, value in zip("xyz", end, strict=False)))
    if layout.pitch_dim is not None:
        flipped = bool(is_flipped(trajectory.states[:, layout.pitch_dim]).any())
        facts.append("flipped" if flipped else "upright")
    return facts


def make_cards(
    evaluation: SkillEvaluation, layout: StateLayout, discrete: bool, animations: list[str | None], has_score: bool
) -> list[Card]:
    """The cards of all the evaluation's skills.

    :param evaluation: the evaluation.
    :param layout: where position and pitch lie in the state.
    :param discrete: one-hot skills.
    :param animations: one animation data URI (or ``None``) per skill.
    :param has_score: the env scores states (else every f(s) is 1).
    """
    skills = np.stack([np.asarray(t.skill, dtype=np.float64) for t in evaluation.trajectories])
    colors = [to_hex(color[:3]) for color in skill_colors(skills, discrete)]
    limits = position_limits(evaluation, layout)
    return [
        Card(
            index=index,
            skill=skills[index],
            color=colors[index],
            trajectory=trajectory_figure(evaluation, index, layout, limits, discrete),
            score=score_figure(np.asarray(trajectory.scores, dtype=np.float64), colors[index]),
            stats=skill_stats(evaluation, index, layout, has_score),
            animation=animations[index],
        )
        for index, trajectory in enumerate(evaluation.trajectories)
    ]


# ------------------------------------------------------------------------------------------- HTML
_STYLE = """
:root { --ink: #1f2430; --muted: #5b6270; --line: #e3e6eb; --bg: #f7f8fa; --accent: #3b6fb6; }
* { box-sizing: border-box; }
body { margin: 0; font: 15px/1.5 -apple-system, "Segoe UI", Helvetica, Arial, sans-serif; color: var(--ink); background: var(--bg); }
header { background: #fff; border-bottom: 1px solid var(--line); padding: 32px 16px 24px; text-align: center; }
header h1 { margin: 0 0 4px; font-size: 30px; font-weight: 650; letter-spacing: -0.01em; }
header .subtitle { margin: 0; color: var(--muted); font-size: 16px; }
header .description { max-width: 780px; margin: 10px auto 0; color: var(--muted); }
.chips { display: flex; flex-wrap: wrap; justify-content: center; gap: 8px; margin: 18px auto 0; max-width: 1000px; padding: 0; }
.chip { list-style: none; background: var(--bg); border: 1px solid var(--line); border-radius: 999px; padding: 4px 12px; font-size: 13px; }
.chip b { font-weight: 650; }
.chips-label { margin: 14px 0 0; font-size: 12px; color: var(--muted); text-transform: uppercase; letter-spacing: .06em; }
main { max-width: 1280px; margin: 0 auto; padding: 8px 16px 40px; }
h2 { font-size: 21px; margin: 30px 0 6px; }
.note { color: var(--muted); margin: 0 0 12px; }
.warning { background: #fff6e5; border: 1px solid #f0d49b; border-radius: 8px; padding: 8px 12px; margin: 8px 0 14px; }
.grid { display: grid; grid-template-columns: repeat(auto-fill, minmax(230px, 1fr)); gap: 14px; }
.card { margin: 0; background: #fff; border: 1px solid var(--line); border-radius: 10px; overflow: hidden;
        box-shadow: 0 1px 2px rgba(0,0,0,.04); display: flex; flex-direction: column; }
.card img, .card video { display: block; width: 100%; height: auto; }
.card .anim { background: #000; }
.card .missing { padding: 14px 8px; display: flex; align-items: center; justify-content: center; background: #eef0f3;
                 color: var(--muted); font-size: 13px; }
.card figcaption { padding: 8px 10px 10px; border-top: 1px solid var(--line); font-size: 13px; }
.card .skill { display: block; font-family: ui-monospace, SFMono-Regular, Menlo, monospace; font-size: 12px; overflow-wrap: anywhere; }
.card .stats { color: var(--muted); font-size: 12px; }
.swatch { display: inline-block; width: 10px; height: 10px; border-radius: 50%; margin-right: 6px; vertical-align: baseline; }
.overview { text-align: center; }
.overview img { max-width: 100%; height: auto; background: #fff; border: 1px solid var(--line); border-radius: 10px; }
.curves { display: grid; grid-template-columns: repeat(auto-fill, minmax(260px, 1fr)); gap: 12px; }
.curves figure { margin: 0; background: #fff; border: 1px solid var(--line); border-radius: 10px; padding: 6px; }
.curves img { width: 100%; height: auto; display: block; }
footer { text-align: center; color: var(--muted); font-size: 12px; padding: 0 16px 30px; }
"""


def esc(value: Any) -> str:
    """``value`` as HTML text, ``<``, ``>``, ``&`` and quotes escaped."""
    return html.escape(str(value), quote=True)


def format_metric(name: str, value: float) -> str:
    """A metric for the header: percentages with ``%``, counts as integers, others with 3 digits."""
    if name.endswith("percentage"):
        return f"{value:.1f}%"
    if name.endswith("share"):
        return f"{value:.0%}"
    if float(value).is_integer():
        return f"{int(value):,}"
    return f"{value:.3g}"


def chips_html(metrics: dict[str, float]) -> str:
    """The metrics as a row of chips."""
    items = "".join(
        f'<li class="chip">{esc(name.replace("_", " "))} <b>{esc(format_metric(name, metrics[name]))}</b></li>'
        for name in ordered_metrics(list(metrics))
    )
    return f'<ul class="chips">{items}</ul>'


def animation_html(card: Card, settings: AnimationSettings) -> str:
    """The card's animation: a looping, muted ``<video>`` (browsers autoplay only muted ones; ``playsinline``
    keeps iOS from going full screen) or an ``<img>``; a placeholder without one."""
    if card.animation is None:
        return '<div class="missing">no animation</div>'
    size = f'width="{settings.width}" height="{settings.height + _COLOR_BAR}"'
    if settings.is_video:
        return (
            f'<video class="anim" src="{card.animation}" {size} autoplay loop muted playsinline '
            f'aria-label="skill {card.index} rollout">skill {card.index} rollout (an H.264 video)</video>'
        )
    return f'<img class="anim" src="{card.animation}" {size} alt="skill {card.index} rollout">'


def card_html(card: Card, discrete: bool, settings: AnimationSettings) -> str:
    """One skill's card."""
    media = animation_html(card, settings)
    return (
        f'<figure class="card" id="skill-{card.index}" data-skill="{card.index}">{media}'
        f'<img class="trajectory" src="{card.trajectory}" alt="trajectory of skill {card.index}">'
        f'<img class="score" src="{card.score}" alt="score per step of skill {card.index}">'
        f'<figcaption><span class="swatch" style="background:{esc(card.color)}"></span><b>skill {card.index}</b> '
        f'<span class="skill">{esc(skill_caption(card.skill, discrete))}</span>'
        f'<div class="stats">{esc(" · ".join(card.stats))}</div></figcaption></figure>'
    )


def curves_html(curves: list[tuple[str, str]], has_file: bool) -> str:
    """The curves section (a note when the run has no periodic evaluations)."""
    if not curves:
        why = "its periodic evaluations hold no metrics" if has_file else f"the run has no {EVALUATIONS_FILE}"
        return f'<section id="curves"><h2>Training curves</h2><p class="note">No curves: {esc(why)}.</p></section>'
    figures = "".join(
        f'<figure class="curve" data-metric="{esc(name)}"><img src="{uri}" alt="{esc(name)} over env steps"></figure>'
        for name, uri in curves
    )
    note = f"Periodic evaluations during training ({esc(EVALUATIONS_FILE)}); the star is the final evaluation."
    return (
        f'<section id="curves"><h2>Training curves</h2><p class="note">{note}</p><div class="curves">{figures}</div></section>'
    )


@dataclass
class PageContent:
    """Everything :func:`page_html` lays out.

    :param config: the run's config.
    :param run_name: the run folder's name.
    :param model_path: the model file.
    :param steps: env steps of the model.
    :param run_metrics: the final metrics of ``metrics.json`` (empty without it).
    :param page_metrics: the metrics of the page's own skills.
    :param cards: one per skill.
    :param overview: the figure of all skills (data URI).
    :param curves: ``(metric, data URI)`` of the training curves.
    :param has_evaluations: the run has ``eval/evaluations.jsonl``.
    :param animation_note: why animations are missing (``None``: none is).
    :param settings: animation settings.
    :param seed: the evaluation seed.
    :param discrete: one-hot skills.
    :param skill_space: the skills' space.
    :param cpu: the CPU the page's skills were rolled out on (``""``: :func:`sb3_fog.evaluation.reevaluation.cpu_name`).
    """

    config: ExperimentConfig
    run_name: str
    model_path: Path
    steps: int | None
    run_metrics: dict[str, float]
    page_metrics: dict[str, float]
    cards: list[Card]
    overview: str
    curves: list[tuple[str, str]]
    has_evaluations: bool
    animation_note: str | None
    settings: AnimationSettings
    seed: int
    discrete: bool
    skill_space: SkillSpace
    cpu: str = ""


def header_html(content: PageContent) -> str:
    """The header: name, method, env, steps and headline metrics."""
    config = content.config
    steps = f"{content.steps:,} env steps" if content.steps is not None else "env steps unknown"
    subtitle = f"{config.method} on {config.env.id} · {steps} · seed {config.seed} · setting {config.setting}"
    score = f"score: {config.score.name}" if config.score is not None else "no score (f(s) = 1)"
    parts = [
        f'<header><h1>{esc(config.name)} <small style="color:var(--muted)">({esc(content.run_name)})</small></h1>',
        f'<p class="subtitle">{esc(subtitle)}</p>',
        f'<p class="subtitle">{esc(score)} · {esc(repr(content.skill_space))}</p>',
    ]
    if config.description:
        parts.append(f'<p class="description">{esc(config.description)}</p>')
    if content.run_metrics:
        n_run = config.eval.n_skills
        parts.append(
            f'<p class="chips-label">final evaluation of the run ({n_run} skills, {METRICS_FILE}; '
            "computed on the machine it trained on)</p>"
        )
        parts.append(chips_html(content.run_metrics))
    cpu = esc(content.cpu or cpu_name())
    parts.append(
        f'<p class="chips-label">this page, re-evaluated on {cpu} ({len(content.cards)} skills, seed {content.seed})</p>'
    )
    parts.append(chips_html(content.page_metrics))
    note = comparison_note(content)
    if note:
        parts.append(f'<p class="note" id="reevaluation-note">{esc(note)}</p>')
    parts.append("</header>")
    return "".join(parts)


def comparison_note(content: PageContent) -> str | None:
    """Why the page's metrics differ from the run's, when they do (``None``: no run metrics, or the same).

    With the run's skills and seed the page repeats the run's final evaluation, and on the run's own
    machine it gives the same numbers; another CPU can round differently (:mod:`sb3_fog.evaluation.reevaluation`).
    With other skills or another seed it is another measurement.
    """
    if not content.run_metrics:
        return None
    if len(content.cards) != content.config.eval.n_skills or content.seed != eval_seed(content.config):
        return (
            "The page's skills are not those of the run's final evaluation (another number of skills or "
            "another seed), so its metrics measure other rollouts."
        )
    if not differs(content.page_metrics, content.run_metrics):
        return None
    return (
        f"The page repeats the run's final evaluation (same skills and reset seeds) and its metrics differ: "
        f'{WHY_THEY_DIFFER} (docs/evaluation.md, "Re-evaluating a saved model").'
    )


def page_html(content: PageContent) -> str:
    """The whole page, every image embedded."""
    config = content.config
    title = f"{config.name} ({config.method}, {config.env.id})"
    warning = ""
    n_animated = sum(card.animation is not None for card in content.cards)
    if n_animated < len(content.cards):
        warning = (
            f'<p class="warning" id="animations-missing">Animations are missing: '
            f"{esc(content.animation_note or 'they could not be rendered')}</p>"
        )
    cards = "".join(card_html(card, content.discrete, content.settings) for card in content.cards)
    generated = datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f'<link rel="icon" href="data:,"><title>{esc(title)}</title><style>{_STYLE}</style></head><body>'
        f"{header_html(content)}<main>"
        f'<section id="skills"><h2>Skills</h2><p class="note">One rollout per evaluation skill (deterministic policy; '
        f"episode i is reset with seed {content.seed} + i): its animation, its trajectory (axes shared by all cards) "
        f'and the score f(s) of each step.</p>{warning}<div class="grid">{cards}</div></section>'
        f'<section id="overview" class="overview"><h2>All skills</h2><img src="{content.overview}" alt="all skills"></section>'
        f"{curves_html(content.curves, content.has_evaluations)}</main>"
        f"<footer>sb3-fog gallery of {esc(content.model_path)} · {esc(generated)}</footer></body></html>\n"
    )


# ---------------------------------------------------------------------------------------- the job
def build_gallery(
    model_path: str | Path,
    out_dir: str | Path,
    n_skills: int | None = None,
    settings: AnimationSettings | None = None,
    seed: int | None = None,
    warn: Callable[[str], None] | None = None,
) -> GalleryResult:
    """Write ``out_dir/index.html``: the skills of a trained model, one card each, and its run's curves.

    Example::

        result = build_gallery("runs/hc/model.zip", "gallery/", n_skills=16)
        print(f"{result.path}: {result.size_bytes / 1e6:.1f} MB")

    :param model_path: the ``model.zip`` of a run folder (with the ``config.yaml`` of ``sb3-fog train``).
    :param out_dir: the folder of the page (created if missing).
    :param n_skills: evaluation skills; ``None``: the run's ``eval.n_skills``.
    :param settings: animation frames, fps, width and format (default: :class:`AnimationSettings`, MP4).
    :param seed: seed of the skills and resets; ``None``: the run's evaluation seed
        (:func:`sb3_fog.experiments.builders.eval_seed`).
    :param warn: called with a message when animations are missing (default: print to stderr).
    :raises FileNotFoundError: no model file, or no ``config.yaml`` beside it.
    :raises GalleryError: a file that is not a model, or one that does not fit its config.
    :raises ConfigError: a ``config.yaml`` that does not validate.
    """
    started = time.perf_counter()
    settings = settings or AnimationSettings()
    warn = warn or (lambda message: print(f"warning: {message}", file=sys.stderr))
    path = checked_model_path(model_path)
    gl_problem = prepare_rendering()  # before anything imports MuJoCo (validating the config may)
    config = load_run_config(path.parent)
    n_skills = config.eval.n_skills if n_skills is None else n_skills
    if n_skills < 1:
        raise GalleryError(f"need at least one skill, got {n_skills}")
    seed = eval_seed(config) if seed is None else seed
    model = load_run_model(path, config)
    env = evaluation_env(config)
    try:
        check_observations(model, env, config)
        layout = layout_of(env)
        region = eval_region(config)
        evaluation = evaluate_skills(
            model, env, n_skills=n_skills, layout=layout, region=region, seed=seed, safe_region=region
        )
        skill_space: SkillSpace = skill_space_of(env)
        if gl_problem is None:
            factory = render_env_factory(env, config, settings)
            animations, note = record_animations(model, factory, evaluation, skill_space, settings, seed)
        else:
            animations, note = [None] * n_skills, f"RenderingBackendError: {gl_problem}"
    finally:
        env.close()
    if note is not None:
        warn(f"animations skipped ({note}); the page has trajectories and scores only")
    content = _page_content(path, config, model, evaluation, layout, skill_space, animations, note, settings, seed)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    page = out / PAGE_FILE
    page.write_text(page_html(content), encoding="utf-8")
    return GalleryResult(
        path=page,
        n_skills=n_skills,
        n_animations=sum(a is not None for a in animations),
        animation_note=note,
        size_bytes=page.stat().st_size,
        seconds=time.perf_counter() - started,
    )


def _page_content(
    path: Path,
    config: ExperimentConfig,
    model: BaseAlgorithm,
    evaluation: SkillEvaluation,
    layout: StateLayout,
    skill_space: SkillSpace,
    animations: list[str | None],
    note: str | None,
    settings: AnimationSettings,
    seed: int,
) -> PageContent:
    """Gather the page: the run's ``metrics.json`` and curves, the cards and the overview figure."""
    run_dir = path.parent
    report = read_json(run_dir / METRICS_FILE) or {}
    run_metrics = scalar_metrics(report.get("metrics") or {}) if isinstance(report.get("metrics"), dict) else {}
    total = report.get("total_timesteps")
    steps = total if isinstance(total, int) else int(model.num_timesteps)
    rows = read_evaluations(run_dir / EVALUATIONS_FILE)
    discrete = isinstance(skill_space, DiscreteSkills)
    return PageContent(
        config=config,
        run_name=run_dir.resolve().name,
        model_path=path,
        steps=steps,
        run_metrics=run_metrics,
        page_metrics=evaluation.metrics(),
        cards=make_cards(evaluation, layout, discrete, animations, has_score=config.score is not None),
        overview=overview_figure(evaluation, layout, discrete),
        curves=curve_figures(rows, run_metrics, steps),
        has_evaluations=(run_dir / EVALUATIONS_FILE).is_file(),
        animation_note=note,
        settings=settings,
        seed=seed,
        discrete=discrete,
        skill_space=skill_space,
    )


# ---------------------------------------------------------------------------------- command line
def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``sb3-fog gallery``.

    :param parser: the subcommand's parser.
    """
    parser.add_argument("model", help="a model.zip inside a run folder (with the config.yaml of sb3-fog train)")
    parser.add_argument("--out", default=None, help="the page's folder (default: gallery/ in the run folder)")
    parser.add_argument("--skills", type=int, default=None, help="evaluation skills (default: the run's eval.n_skills)")
    parser.add_argument(
        "--frames", type=int, default=DEFAULT_FRAMES, help=f"most frames per animation (default {DEFAULT_FRAMES})"
    )
    parser.add_argument(
        "--fps", type=float, default=DEFAULT_FPS, help=f"animation frames per second (default {DEFAULT_FPS:g})"
    )
    parser.add_argument(
        "--width", type=int, default=DEFAULT_WIDTH, help=f"animation width in pixels (default {DEFAULT_WIDTH})"
    )
    parser.add_argument(
        "--seed", type=int, default=None, help="seed of the skills and resets (default: the run's evaluation seed)"
    )
    parser.add_argument(
        "--format",
        choices=sorted(ANIMATION_FORMATS),
        default=DEFAULT_FORMAT,
        help=f"animation format (default {DEFAULT_FORMAT}: H.264, ~1/10 of a gif's bytes; gif: an animated image)",
    )


def run_command(args: argparse.Namespace) -> int:
    """Run ``sb3-fog gallery`` with parsed arguments; print where the page went, its size and time.

    :param args: what :func:`add_arguments` parses.
    :return: the exit status (0).
    """
    import torch as th

    th.set_num_threads(1)  # one observation at a time: one thread is fastest on small CPUs
    out = Path(args.out) if args.out else Path(args.model).parent / "gallery"
    settings = AnimationSettings(frames=args.frames, fps=args.fps, width=args.width, format=args.format)
    result = build_gallery(
        args.model,
        out,
        n_skills=args.skills,
        settings=settings,
        seed=args.seed,
        warn=lambda message: print(f"sb3-fog gallery: warning: {message}", file=sys.stderr),
    )
    print(
        f"wrote {result.path} ({result.size_bytes / 1e6:.2f} MB): {result.n_skills} skills, "
        f"{result.n_animations} animations, in {result.seconds:.1f} s"
    )
    return 0
