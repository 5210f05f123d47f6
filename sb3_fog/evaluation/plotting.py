"""Figures of evaluation skills: where each of the (48) evaluation trajectories went.

* 2-D positions (Ant, the point env): an x-y plot of the trajectories;
* 1-D positions (HalfCheetah): METRA's "x over skill" plot: x on the horizontal axis, one row per
  evaluation rollout (sorted by skill), each trajectory drawn from the bottom of its row at the
  first step to the top at the last, so that going back and forth stays visible. Steps where the
  torso is upside down (``cos(pitch) < 0``, when the layout has a pitch) are marked in black.

Colours follow the skill: continuous skills by the direction angle of their first two dimensions
(``hsv``, so that neighbouring directions look alike), discrete skills by their index (a qualitative
colormap). :func:`skill_colors` gives the same colours to the videos of :mod:`sb3_fog.evaluation.video`.

The figures are built on matplotlib's Agg canvas directly, never through ``pyplot``: no window
opens, and the backend of a user's interactive session is left alone.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from sb3_fog.envs import StateLayout
from sb3_fog.evaluation.metrics import is_flipped
from sb3_fog.evaluation.rollouts import SkillEvaluation


def is_one_hot(skills: np.ndarray) -> bool:
    """Whether every row of ``skills`` (shape ``(n, D)``, ``D >= 2``) is a one-hot vector (discrete skills)."""
    skills = np.asarray(skills)
    if skills.ndim != 2 or skills.shape[1] < 2 or len(skills) == 0:
        return False
    return bool(np.all((skills == 0) | (skills == 1)) and np.all(skills.sum(axis=1) == 1))


def skill_order(skills: np.ndarray, discrete: bool | None = None) -> np.ndarray:
    """Indices that sort skills by colour: by index (discrete) or direction angle (continuous)."""
    skills = np.asarray(skills, dtype=np.float64)
    discrete = is_one_hot(skills) if discrete is None else discrete
    if discrete:
        return np.argsort(np.argmax(skills, axis=1), kind="stable")
    return np.argsort(_angles(skills), kind="stable")


def _angles(skills: np.ndarray) -> np.ndarray:
    """Direction angle in ``[-pi, pi]`` of each skill's first two dims (a 1-D skill: its sign)."""
    second = skills[:, 1] if skills.shape[1] > 1 else np.zeros(len(skills))
    return np.arctan2(second, skills[:, 0])


def skill_colors(skills: np.ndarray, discrete: bool | None = None) -> np.ndarray:
    """RGBA colours, shape ``(n, 4)``, of the skills ``(n, D)``.

    Example::

        >>> colors = skill_colors(np.eye(3, dtype=np.float32))
        >>> colors.shape, bool((colors[0] != colors[1]).any())
        ((3, 4), True)

    :param skills: the skill vectors.
    :param discrete: one-hot skills; ``None`` infers it (every row a one-hot).
    """
    skills = np.asarray(skills, dtype=np.float64)
    if skills.ndim != 2:
        raise ValueError(f"skills must have shape (n, D), got {skills.shape}")
    discrete = is_one_hot(skills) if discrete is None else discrete
    if discrete:
        indices = np.argmax(skills, axis=1)
        # tab10 has the most distinct colours; tab20 (paired shades) only when 10 are not enough.
        cmap = matplotlib.colormaps["tab10" if skills.shape[1] <= 10 else "tab20"]
        return np.asarray(cmap(indices % cmap.N))
    return np.asarray(matplotlib.colormaps["hsv"]((_angles(skills) + np.pi) / (2 * np.pi)))


def evaluation_summary(evaluation: SkillEvaluation) -> str:
    """A one-line summary of an evaluation: skills, coverage, flips and region share (when known)."""
    parts = [f"{len(evaluation.trajectories)} skills, coverage {evaluation.state_coverage} cells"]
    if evaluation.flip_percentage is not None:
        parts.append(f"flipped {evaluation.flip_percentage:.1f}%")
    if evaluation.region_share is not None:
        parts.append(f"in region {evaluation.region_share:.0%}")
    return ", ".join(parts)


def plot_skill_trajectories(
    evaluation: SkillEvaluation,
    layout: StateLayout,
    path: str | Path | None = None,
    title: str | None = None,
    discrete: bool | None = None,
    axis: Any = None,
) -> Figure:
    """Plot the trajectories of an evaluation, coloured by skill (see the module docstring).

    Example::

        >>> import gymnasium as gym
        >>> from sb3_fog import FoGWrapper, evaluate_skills
        >>> from sb3_fog.envs import LAYOUTS
        >>> env = FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2)
        >>> figure = plot_skill_trajectories(evaluate_skills(None, env, n_skills=4), LAYOUTS["sb3_fog/PointNav-v0"])
        >>> len(figure.axes)
        1

    :param evaluation: the result of :func:`sb3_fog.evaluate_skills`.
    :param layout: where position (and pitch) lie in the raw state, e.g. ``sb3_fog.envs.LAYOUTS[env_id]``.
    :param path: where to save the figure as PNG (``None``: do not save).
    :param title: the axes' title; by default the coverage (and flips, region share) of the evaluation.
    :param discrete: colour by skill index (one-hot skills) or direction; ``None`` infers it.
    :param axis: draw into this matplotlib ``Axes`` (e.g. one panel of a comparison) instead of a new figure.
    :return: the figure (not shown; close it or let it be garbage collected).
    """
    if not evaluation.trajectories:
        raise ValueError("the evaluation has no trajectories to plot")
    n_dims = len(layout.position_dims)
    if n_dims not in (1, 2):
        raise ValueError(f"can plot 1-D or 2-D positions, the layout has {n_dims}: {layout.position_dims}")
    skills = np.stack([np.asarray(t.skill, dtype=np.float64) for t in evaluation.trajectories])
    colors = skill_colors(skills, discrete)
    if axis is None:
        figure = Figure(figsize=(5.0, 4.5) if n_dims == 2 else (6.0, 4.5))
        FigureCanvasAgg(figure)  # attach the Agg canvas: savefig and TensorBoard render through it
        axis = figure.add_subplot()
    else:
        figure = axis.figure
    if n_dims == 2:
        _plot_xy(axis, evaluation, layout, colors)
    else:
        _plot_x_over_skill(axis, evaluation, layout, colors, skill_order(skills, discrete))
    axis.set_title(title if title is not None else evaluation_summary(evaluation), fontsize=9)
    figure.tight_layout()
    if path is not None:
        figure.savefig(path, dpi=80, format="png")
    return figure


def _plot_xy(axis, evaluation: SkillEvaluation, layout: StateLayout, colors: np.ndarray) -> None:
    x_dim, y_dim = layout.position_dims
    for trajectory, color in zip(evaluation.trajectories, colors, strict=True):
        axis.plot(trajectory.states[:, x_dim], trajectory.states[:, y_dim], color=color, lw=1.2)
    starts = np.stack([t.states[0, [x_dim, y_dim]] for t in evaluation.trajectories])
    axis.scatter(starts[:, 0], starts[:, 1], color="black", s=8, zorder=3)  # the start states
    axis.set_xlabel("x")
    axis.set_ylabel("y")
    # Equal scales: a skill's direction in the plot is its direction on the plane.
    axis.set_aspect("equal", adjustable="datalim")
    axis.grid(True, lw=0.3, alpha=0.5)


def _plot_x_over_skill(axis, evaluation: SkillEvaluation, layout: StateLayout, colors: np.ndarray, order: np.ndarray) -> None:
    (x_dim,) = layout.position_dims
    any_flip = False
    for row, index in enumerate(order):
        trajectory = evaluation.trajectories[index]
        x = trajectory.states[:, x_dim]
        # Within its row, the height grows with time: back-and-forth motion does not overlap itself.
        height = row + 0.8 * np.linspace(0.0, 1.0, len(x))
        axis.plot(x, height, color=colors[index], lw=1.5)
        if layout.pitch_dim is not None:
            flipped = is_flipped(trajectory.states[:, layout.pitch_dim])
            if flipped.any():
                any_flip = True
                axis.scatter(x[flipped], height[flipped], color="black", s=3, zorder=3)
    if any_flip:
        axis.scatter([], [], color="black", s=6, label="upside down")
        axis.legend(loc="upper right", fontsize=8)
    axis.axvline(0.0, color="grey", lw=0.8, ls="--")
    axis.set_xlabel("x")
    axis.set_ylabel("rollout (sorted by skill); time runs upwards")
    axis.set_ylim(-0.2, len(order))
    axis.grid(True, axis="x", lw=0.3, alpha=0.5)
