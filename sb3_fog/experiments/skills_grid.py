"""One figure of the skills of every finished run of a report: a row per method (and setting), a column
per seed, and a first row of uniform random actions from the same reset seeds.

Each panel re-evaluates the run's ``model.zip`` as its final evaluation did (its skills, region and
reset seed: :func:`sb3_fog.experiments.runner.evaluate_run_folder`), so methods trained with the same
seed are compared on the same starts. On 2-D positions every panel shares the same axes and the
evaluation's region is shaded where it is a half-plane (north, south, east, west). On the CPU the run
trained on, the panels are the run's own final skills; on another CPU a skill or two may end
otherwise (:mod:`sb3_fog.evaluation.reevaluation`).

    sb3-fog report runs/pixel_point_north --skills     # writes skills.png beside report.md
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from sb3_fog.evaluation.plotting import evaluation_summary, plot_skill_trajectories
from sb3_fog.experiments.env_section import state_layout
from sb3_fog.experiments.runner import evaluate_run_folder

#: One panel: the seed, the run folder, its config and the re-evaluation.
Panel = tuple[int, Path, Any, Any]
#: Shaded half-planes of the named regions: (axis, side) with side +1 for the positive half.
_HALF_PLANES = {"north": ("y", 1), "south": ("y", -1), "east": ("x", 1), "west": ("x", -1)}


def _panel_title(label: str, seed: int, evaluation: Any) -> str:
    return f"{label}, seed {seed}\n{evaluation_summary(evaluation)}"


def _shade(axis: Any, region: str | None, limits: tuple[float, float, float, float]) -> None:
    if region not in _HALF_PLANES:
        return
    along, side = _HALF_PLANES[region]
    low, high = (limits[2], limits[3]) if along == "y" else (limits[0], limits[1])
    span = (0.0, high) if side > 0 else (low, 0.0)
    shade = axis.axhspan if along == "y" else axis.axvspan
    shade(*span, color="tab:green", alpha=0.08, zorder=0, lw=0)


def skills_grid(groups: list[Any], path: str | Path, random_row: bool = True) -> Path | None:
    """Draw the skills of every run of ``groups`` (:class:`sb3_fog.experiments.report.RunGroup`) that
    kept its ``model.zip``: rows = groups (after a random-actions row), columns = seeds.

    :param groups: the report's groups of finished runs.
    :param path: the PNG to write.
    :param random_row: also draw uniform random actions in the first group's env, per seed.
    :return: the path, or ``None`` when no run kept its model.
    """
    rows: list[tuple[str, list[Panel]]] = []
    missing: set[int] = set()  # seeds of runs that kept no model (their panel says so)
    for group in groups:
        panels = []
        for report in sorted(group.reports, key=lambda report: int(report["seed"])):
            folder = Path(report["_path"]).parent
            if (folder / "model.zip").is_file():
                config, _, evaluation = evaluate_run_folder(folder)
                panels.append((int(report["seed"]), folder, config, evaluation))
            else:
                missing.add(int(report["seed"]))
        rows.append((group.label, panels))
    if not any(panels for _, panels in rows):
        return None
    if random_row:
        seen: dict[int, Panel] = {}
        for _, panels in rows:
            for seed, folder, _, _ in panels:
                if seed not in seen:
                    config, _, evaluation = evaluate_run_folder(folder, random_actions=True)
                    seen[seed] = (seed, folder, config, evaluation)
        rows.insert(0, ("random actions", [seen[seed] for seed in sorted(seen)]))
    seeds = sorted({seed for _, panels in rows for seed, *_ in panels} | missing)
    layout = state_layout(next(panels for _, panels in rows if panels)[0][2].env)
    two_d = len(layout.position_dims) == 2
    limits = _shared_limits(rows, layout) if two_d else None
    figure = Figure(figsize=(3.6 * len(seeds), 3.6 * len(rows)))
    FigureCanvasAgg(figure)
    for row, (label, panels) in enumerate(rows):
        by_seed = {seed: (config, evaluation) for seed, _, config, evaluation in panels}
        for column, seed in enumerate(seeds):
            axis = figure.add_subplot(len(rows), len(seeds), row * len(seeds) + column + 1)
            if seed not in by_seed:
                axis.set_axis_off()
                axis.text(0.5, 0.5, f"{label}, seed {seed}:\nno model.zip", ha="center", va="center", transform=axis.transAxes)
                continue
            config, evaluation = by_seed[seed]
            plot_skill_trajectories(evaluation, layout, title=_panel_title(label, seed, evaluation), axis=axis)
            if limits is not None:
                axis.set_xlim(limits[0], limits[1])
                axis.set_ylim(limits[2], limits[3])
                axis.set_aspect("equal", adjustable="box")
                _shade(axis, config.eval.region, limits)
    figure.tight_layout()
    figure.savefig(path, dpi=80, format="png")
    return Path(path)


def _shared_limits(rows: list[tuple[str, list[Panel]]], layout: Any) -> tuple[float, float, float, float]:
    """Square limits around every trajectory of every panel, with a 10% margin."""
    points = np.concatenate(
        [
            trajectory.states[:, list(layout.position_dims)]
            for _, panels in rows
            for *_, evaluation in panels
            for trajectory in evaluation.trajectories
        ]
    )
    low, high = points.min(axis=0), points.max(axis=0)
    half = 0.55 * float(max(high - low)) + 1e-6
    centre = (low + high) / 2.0
    return (centre[0] - half, centre[0] + half, centre[1] - half, centre[1] + half)
