"""Collect the ``metrics.json`` of finished runs into a markdown table (mean +- std over seeds) and a bar figure,
and their periodic evaluations (``eval/evaluations.jsonl``) into learning curves.

Because one evaluation of a run can swing its flip share by tens of points, the report also gives, for
the headline metrics, a summary that one evaluation cannot swing: each run's final evaluation and the
mean of its last three periodic evaluations, and over seeds their mean ± std and a 95% bootstrap
confidence interval of the mean (``scipy.stats.bootstrap``); the same numbers go to ``summary.json``.

Runs are grouped by experiment, env, method and setting, and by the rest of their config: two runs
are pooled only when they differ in nothing but the seed (and how they were watched: progress bar,
checkpoints, evaluation frequency). The ``config`` column is a short hash of that rest, so groups
that share a label but not a config show up as separate rows.

Runs trained for different budgets can be compared at equal env steps (``at_steps``, ``sb3-fog report
--at-steps``): each run is read as it stood then, from its periodic evaluations alone.
"""

from __future__ import annotations

import hashlib
import json
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from sb3_fog.experiments.config import ConfigError
from sb3_fog.experiments.runner import EVALUATIONS_FILE
from sb3_fog.extras import require


class ReportError(ValueError):
    """Runs or arguments a report cannot be made of (the command line prints it as one line)."""


#: Metrics in the table and the figure, with their column titles; the shares are shown in %.
MAIN_METRICS: dict[str, str] = {
    "state_coverage": "state coverage",
    "flip_percentage": "flips (%)",
    "upside_down_percentage": "upside down (%)",
    "region_share": "region share (%)",
    "region_state_share": "region state share (%)",
    "safe_state_coverage": "safe state coverage",
    "task_coverage": "task coverage",
    "mean_score": "mean score",
}
#: Metrics stored as shares in [0, 1] and shown in %.
PERCENT_SHARES = ("region_share", "region_state_share")
#: Metrics summarised robustly (final and last-three means, bootstrap interval) when runs have them.
HEADLINE_METRICS = ("flip_percentage", "upside_down_percentage", "region_state_share", "region_share", "state_coverage")
#: How many of the last periodic evaluations of a run the robust summary averages.
LAST_EVALUATIONS = 3

#: Config keys that do not change what a run learns: runs that differ only here are pooled.
_WATCH_KEYS = ("seed", "description", "progress_bar", "verbose", "torch_threads", "checkpoint_every", "keep_checkpoints")
_WATCH_EVAL_KEYS = ("every", "video_every", "video_skills")


@dataclass
class RunGroup:
    """Runs of one experiment, env, method and setting that differ only in their seed."""

    experiment: str
    env: str
    method: str
    setting: str
    fingerprint: str
    profile: str | None
    reports: list[dict[str, Any]] = field(default_factory=list)

    @property
    def seeds(self) -> list[int]:
        return sorted(int(report["seed"]) for report in self.reports)

    @property
    def label(self) -> str:
        return f"{self.method}" if self.setting == "default" else f"{self.method}/{self.setting}"

    def values(self, metric: str) -> np.ndarray:
        """The metric of each run that has it (the shares in %)."""
        scale = _scale(metric)
        return np.array([report["metrics"][metric] * scale for report in self.reports if metric in report["metrics"]])


def _scale(metric: str) -> float:
    return 100.0 if metric in PERCENT_SHARES else 1.0


def _folders(root: str | Path | Sequence[str | Path]) -> list[str | Path]:
    """One folder or several, as a list."""
    return [root] if isinstance(root, (str, Path)) else list(root)


def collect_reports(root: str | Path | Sequence[str | Path]) -> tuple[list[dict[str, Any]], list[Path]]:
    """Every training ``metrics.json`` under ``root`` (a folder, or several), and the other
    ``metrics.json`` files it skipped (``sb3-fog eval`` writes some without a config)."""
    reports, skipped = [], []
    for path in (path for folder in _folders(root) for path in sorted(Path(folder).rglob("metrics.json"))):
        try:
            report = json.loads(path.read_text(encoding="utf-8"))
        except json.JSONDecodeError:
            skipped.append(path)
            continue
        if isinstance(report, dict) and {"metrics", "config", "seed"} <= set(report):
            report["_path"] = str(path)
            reports.append(report)
        else:
            skipped.append(path)
    return reports, skipped


def fingerprint(config: dict[str, Any]) -> str:
    """A short hash of what a run learns from: the config without seed and watching keys."""
    learned = {key: value for key, value in config.items() if key not in _WATCH_KEYS and key != "setting"}
    learned["eval"] = {key: value for key, value in (config.get("eval") or {}).items() if key not in _WATCH_EVAL_KEYS}
    return hashlib.sha1(json.dumps(learned, sort_keys=True, default=str).encode()).hexdigest()[:8]


def group_reports(reports: list[dict[str, Any]]) -> list[RunGroup]:
    """Group reports by (experiment, env, method, setting, fingerprint), in a stable order."""
    groups: dict[tuple[str, ...], RunGroup] = {}
    for report in reports:
        config = report["config"]
        key = (config["name"], config["env"]["id"], config["method"], config.get("setting", "default"), fingerprint(config))
        if key not in groups:
            groups[key] = RunGroup(*key, profile=report.get("run", {}).get("profile"))
        groups[key].reports.append(report)
    for group in groups.values():
        paths: dict[int, str] = {}
        for report in group.reports:
            seed = int(report["seed"])
            if seed in paths:
                raise ReportError(
                    f"two runs of {group.label} ({group.experiment}, config {group.fingerprint}) have seed {seed}: "
                    f"{Path(paths[seed]).parent} and {Path(report['_path']).parent}; report folders that hold each run once"
                )
            paths[seed] = report["_path"]
    return [groups[key] for key in sorted(groups)]


def reports_at_steps(reports: list[dict[str, Any]], steps: int) -> tuple[list[dict[str, Any]], list[Path]]:
    """Each run as it stood at ``steps`` env steps, read from its periodic evaluations alone: its
    evaluation at ``steps`` stands for the final one, the later ones are dropped, and the budget keys
    (``epochs``, ``total_timesteps``) no longer tell runs apart, so a 2,000-epoch run cut at 1,000
    epochs pools with 1,000-epoch runs of the same config. Runs without an evaluation at exactly
    ``steps`` are returned aside (their folders). Valid because nothing a run does before ``steps``
    depends on its total budget (SB3's SAC has no budget-dependent schedule unless a learning-rate
    schedule is given; the reports do not check that).

    :raises ReportError: ``steps`` is not positive.
    """
    if steps <= 0:
        raise ReportError(f"at_steps must be a positive number of env steps, got {steps}")
    kept, missing = [], []
    for report in reports:
        rows = [row for row in _evaluation_rows(report) if int(row["timesteps"]) <= steps]
        at = [row for row in rows if int(row["timesteps"]) == steps]
        if not at:
            missing.append(Path(report["_path"]).parent)
            continue
        metrics = {
            key: value
            for key, value in at[-1].items()
            if key != "timesteps" and isinstance(value, (int, float)) and not isinstance(value, bool)
        }
        kept.append(
            {
                **report,
                "metrics": metrics,
                "total_timesteps": steps,
                "wall_clock_s": None,
                "config": {**report["config"], "epochs": None, "total_timesteps": None},
                "_rows": rows,
            }
        )
    return kept, missing


def _mean_std(values: np.ndarray) -> str:
    if len(values) == 0:
        return ""
    if len(values) == 1:
        return f"{values[0]:.4g}"
    return f"{values.mean():.4g} ± {values.std():.2g}"


def markdown_table(groups: list[RunGroup]) -> str:
    """The table: one row per group, a column per metric any group has."""
    metrics = [metric for metric in MAIN_METRICS if any(len(group.values(metric)) for group in groups)]
    header = [
        "experiment",
        "env",
        "method",
        "setting",
        "profile",
        "config",
        "seeds",
        *(MAIN_METRICS[m] for m in metrics),
        "env steps",
        "wall-clock (min)",
    ]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * 6 + "---|" + "---:|" * (len(metrics) + 2)]
    for group in groups:
        steps = np.array([report["total_timesteps"] for report in group.reports], dtype=float)
        clocks = [report.get("wall_clock_s") for report in group.reports]
        minutes = f"{np.mean([clock or 0.0 for clock in clocks]) / 60.0:.3g}" if any(clock is not None for clock in clocks) else "-"
        cells = [
            group.experiment,
            f"`{group.env}`",
            group.method,
            group.setting,
            group.profile or "-",
            group.fingerprint,
            ", ".join(map(str, group.seeds)),
            *(_mean_std(group.values(metric)) for metric in metrics),
            f"{steps.mean():,.0f}",
            minutes,
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def bar_figure(groups: list[RunGroup], path: str | Path) -> Path | None:
    """One panel per main metric (mean with the std as error bar, the seeds as dots); ``None`` if no metric."""
    metrics = [metric for metric in MAIN_METRICS if metric != "mean_score" and any(len(g.values(metric)) for g in groups)]
    if not metrics:
        return None
    figure = Figure(figsize=(max(4.0, 0.6 * len(groups) + 2.0) * len(metrics), 4.0))
    FigureCanvasAgg(figure)
    labels = [f"{group.experiment}\n{group.label}" for group in groups]
    for index, metric in enumerate(metrics):
        axis = figure.add_subplot(1, len(metrics), index + 1)
        for position, group in enumerate(groups):
            values = group.values(metric)
            if len(values) == 0:
                continue
            axis.bar(
                position,
                values.mean(),
                yerr=values.std() if len(values) > 1 else None,
                capsize=3,
                color=f"C{position % 10}",
                alpha=0.7,
            )
            axis.scatter(np.full(len(values), position), values, color="black", s=8, zorder=3)
        axis.set_xticks(range(len(groups)), labels, rotation=45, ha="right", fontsize=7)
        axis.set_title(MAIN_METRICS[metric], fontsize=9)
    figure.tight_layout()
    figure.savefig(path, dpi=90, format="png")
    return Path(path)


Curves = dict[str, list[dict[int, np.ndarray]]]


def _evaluation_rows(report: dict[str, Any]) -> list[dict[str, Any]]:
    if "_rows" in report:  # a run cut at some env steps (reports_at_steps)
        return report["_rows"]
    path = Path(report["_path"]).parent / EVALUATIONS_FILE
    if not path.is_file():
        return []
    return [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines() if line.strip()]


def evaluation_curves(groups: list[RunGroup]) -> Curves:
    """Per main metric, per group: env steps -> the metric of each seed's periodic evaluation at that
    step (the shares in %); only metrics some group has. Each run's file is read once.

    Only steps that every run of a group evaluated are kept, so each point pools the same seeds.
    """
    rows = [[_evaluation_rows(report) for report in group.reports] for group in groups]
    curves: Curves = {}
    for metric in MAIN_METRICS:
        scale = _scale(metric)
        per_group = []
        for group_rows in rows:
            per_run = [{int(row["timesteps"]): float(row[metric]) * scale for row in run if metric in row} for run in group_rows]
            common = set.intersection(*(set(run) for run in per_run)) if per_run else set()
            per_group.append({step: np.array([run[step] for run in per_run]) for step in sorted(common)})
        if any(per_group):
            curves[metric] = per_group
    return curves


def curves_table(groups: list[RunGroup], curves: Curves) -> str:
    """Mean ± std over seeds of the main metrics at each periodic evaluation, one row per group and step."""
    if not curves:
        return ""
    metrics = list(curves)
    lines = ["| experiment | method | setting | config | env steps | " + " | ".join(MAIN_METRICS[m] for m in metrics) + " |",
             "|---|---|---|---|---:|" + "---:|" * len(metrics)]
    for number, group in enumerate(groups):
        mine = {metric: curves[metric][number] for metric in metrics}
        for step in sorted(set().union(*(curve.keys() for curve in mine.values()))):
            cells = [_mean_std(mine[m][step]) if step in mine[m] else "" for m in metrics]
            lines.append(f"| {group.experiment} | {group.method} | {group.setting} | {group.fingerprint} | {step:,} | "
                         + " | ".join(cells) + " |")
    return "\n".join(lines)


@dataclass
class Comparison:
    """A set of groups drawn on one figure: e.g. FoG vs METRA, or FoG beside its alpha ablation."""

    title: str
    members: list[int]  # indices into the report's groups

    @property
    def slug(self) -> str:
        return re.sub(r"[^a-z0-9]+", "_", self.title.lower()).strip("_")


def _setting_family(setting: str) -> str:
    """``alpha0.5`` -> ``alpha``, ``b0.1`` -> ``b``; settings without a number are one family, ``variants``."""
    match = re.fullmatch(r"([A-Za-z_]+?)_?[-+]?\d[\d.]*", setting)
    return match.group(1) if match else "variants"


def default_comparisons(groups: list[RunGroup]) -> list[Comparison]:
    """The comparisons a reader asks for, per experiment: FoG vs METRA; all methods at their default
    setting (the baselines); and each method beside each family of its settings (``alpha0.5``,
    ``alpha0.8`` -> the alpha ablation), with the method's default setting as the reference."""
    comparisons: list[Comparison] = []
    for experiment in dict.fromkeys(group.experiment for group in groups):
        mine = [number for number, group in enumerate(groups) if group.experiment == experiment]
        before = len(comparisons)
        defaults = {groups[n].method: n for n in mine if groups[n].setting == "default"}
        if "fog" in defaults and "metra" in defaults:
            comparisons.append(Comparison(f"{experiment}: FoG vs METRA", [defaults["fog"], defaults["metra"]]))
        if len(defaults) > 2 or (len(defaults) == 2 and set(defaults) != {"fog", "metra"}):
            comparisons.append(Comparison(f"{experiment}: methods", list(defaults.values())))
        families: dict[tuple[str, str], list[int]] = {}
        for number in mine:
            group = groups[number]
            if group.setting != "default":
                families.setdefault((group.method, _setting_family(group.setting)), []).append(number)
        for (method, family), members in families.items():
            reference = [defaults[method]] if method in defaults else []
            title = f"{experiment}: {method} {family}" + (" ablation" if family != "variants" else "")
            comparisons.append(Comparison(title, reference + members))
        if len(comparisons) == before:
            comparisons.append(Comparison(experiment, mine))  # a lone group, or methods without a default
    return comparisons


def parse_comparison(text: str, groups: list[RunGroup]) -> Comparison:
    """``"TITLE=label,label,..."`` (labels as the report's tables write them: ``fog``, ``fog/alpha0.5``) ->
    a :class:`Comparison`; a label that matches no group is an error that lists the labels there are."""
    title, sep, labels = text.partition("=")
    if not sep or not title.strip() or not labels.strip():
        raise ConfigError("", f"--compare {text!r}: write TITLE=label,label (e.g. 'alpha=fog,fog/alpha0.5')")
    members = []
    for label in (item.strip() for item in labels.split(",")):
        matches = [n for n, group in enumerate(groups) if label in (group.label, f"{group.experiment}:{group.label}")]
        if not matches:
            known = sorted({f"{group.experiment}:{group.label}" for group in groups})
            raise ConfigError("", f"--compare {text!r}: no runs labelled {label!r}; labels here: {', '.join(known)}")
        members += [n for n in matches if n not in members]
    return Comparison(title.strip(), members)


def curves_figure(groups: list[RunGroup], curves: Curves, path: str | Path, title: str | None = None) -> Path | None:
    """One panel per main metric: each group's mean over seeds against env steps, ± std shaded; the
    legend sits below the panels, not over the curves."""
    if not curves or not any(any(per_group) for per_group in curves.values()):
        return None
    legend_rows = (len(groups) - 1) // 4 + 1
    height = 3.6 + 0.22 * legend_rows  # inches: the panels, then the legend's rows below them
    figure = Figure(figsize=(max(4.5 * len(curves), 6.0), height))
    FigureCanvasAgg(figure)
    for index, (metric, per_group) in enumerate(curves.items()):
        axis = figure.add_subplot(1, len(curves), index + 1)
        for number, (group, curve) in enumerate(zip(groups, per_group)):
            if not curve:
                continue
            steps = np.array(sorted(curve))
            mean = np.array([curve[step].mean() for step in steps])
            std = np.array([curve[step].std() for step in steps])
            axis.plot(steps, mean, color=f"C{number % 10}", label=f"{group.label} ({len(group.reports)} seeds)")
            axis.fill_between(steps, mean - std, mean + std, color=f"C{number % 10}", alpha=0.2)
        axis.set_xlabel("env steps")
        axis.set_title(MAIN_METRICS[metric], fontsize=9)
    handles, labels = figure.axes[0].get_legend_handles_labels()
    figure.legend(handles, labels, loc="lower center", ncol=min(len(labels), 4), fontsize=8, frameon=False)
    if title:
        figure.suptitle(title, fontsize=10)
    figure.tight_layout(rect=(0, (0.22 * legend_rows + 0.05) / height, 1, 1))
    figure.savefig(path, dpi=90, format="png")
    return Path(path)


def comparison_curves(curves: Curves, comparison: Comparison) -> Curves:
    """The curves of a comparison's groups only (metrics none of them has are left out)."""
    picked = {metric: [per_group[n] for n in comparison.members] for metric, per_group in curves.items()}
    return {metric: per_group for metric, per_group in picked.items() if any(per_group)}


def last_evaluations_mean(rows: list[dict[str, Any]], metric: str, count: int = LAST_EVALUATIONS) -> float | None:
    """The mean of ``metric`` over a run's last ``count`` periodic evaluations (by env steps), in the
    report's units; ``None`` when the run has fewer than ``count`` evaluations with it."""
    values = [float(row[metric]) for row in sorted(rows, key=lambda row: row["timesteps"]) if metric in row]
    if len(values) < count:
        return None
    return float(np.mean(values[-count:])) * _scale(metric)


def bootstrap_interval(
    values: np.ndarray | list[float], confidence: float = 0.95, n_resamples: int = 10_000, seed: int = 0
) -> tuple[float, float] | None:
    """A percentile-bootstrap confidence interval of the mean over seeds (``scipy.stats.bootstrap``).

    ``None`` for fewer than two values. Identical values give a zero-width interval (there is nothing
    to resample). With 3-5 seeds the interval is rough: it can only be as wide as the seeds' spread.
    Two or more values need scipy (the ``report`` extra).

    Example::

        >>> low, high = bootstrap_interval([1.0, 2.0, 3.0, 4.0])
        >>> 1.0 <= low < 2.5 < high <= 4.0
        True
    """
    data = np.asarray(values, dtype=np.float64)
    if len(data) < 2:
        return None
    if np.all(data == data[0]):
        return float(data[0]), float(data[0])
    stats = require("scipy.stats", "Bootstrap intervals of reports")
    result = stats.bootstrap(
        (data,), np.mean, confidence_level=confidence, n_resamples=n_resamples, method="percentile", rng=np.random.default_rng(seed)
    )
    return float(result.confidence_interval.low), float(result.confidence_interval.high)


def robust_summary(groups: list[RunGroup]) -> list[dict[str, Any]]:
    """Per group and headline metric: each seed's final value and last-three mean, and over seeds
    their mean, std (ddof = 0) and 95% bootstrap interval of the mean."""
    summary = []
    for group in groups:
        rows = {int(report["seed"]): _evaluation_rows(report) for report in group.reports}
        finals = {int(report["seed"]): report["metrics"] for report in group.reports}
        for metric in HEADLINE_METRICS:
            final = {seed: float(metrics[metric]) * _scale(metric) for seed, metrics in finals.items() if metric in metrics}
            if not final:
                continue
            last = {seed: last_evaluations_mean(rows[seed], metric) for seed in final}
            entry: dict[str, Any] = {
                "experiment": group.experiment,
                "env": group.env,
                "method": group.method,
                "setting": group.setting,
                "config": group.fingerprint,
                "metric": metric,
                "seeds": sorted(final),
                "final": {str(seed): final[seed] for seed in sorted(final)},
                "last_three": {str(seed): last[seed] for seed in sorted(last)},
            }
            for name, per_seed in (("final", final), ("last_three", last)):
                values = np.array([value for value in per_seed.values() if value is not None])
                complete = len(values) == len(per_seed)
                entry[f"{name}_mean"] = float(values.mean()) if complete else None
                entry[f"{name}_std"] = float(values.std()) if complete else None
                entry[f"{name}_ci95"] = bootstrap_interval(values) if complete else None
            summary.append(entry)
    return summary


def robust_table(summary: list[dict[str, Any]]) -> str:
    """The robust summary as markdown: one row per group and headline metric."""
    if not summary:
        return ""

    def cell(entry: dict[str, Any], name: str) -> str:
        if entry[f"{name}_mean"] is None:
            return "(a run has < 3 evaluations)" if name == "last_three" else ""
        text = f"{entry[f'{name}_mean']:.3g} ± {entry[f'{name}_std']:.2g}"
        interval = entry[f"{name}_ci95"]
        return text + (f" [{interval[0]:.3g}, {interval[1]:.3g}]" if interval is not None else "")

    lines = [
        "| experiment | method | setting | config | metric | seeds | final: mean ± std [95% CI] "
        "| last-3 mean: mean ± std [95% CI] | last-3 mean per seed |",
        "|---|---|---|---|---|---|---:|---:|---|",
    ]
    for entry in summary:
        per_seed = ", ".join(f"{value:.3g}" if value is not None else "-" for value in entry["last_three"].values())
        lines.append(
            f"| {entry['experiment']} | {entry['method']} | {entry['setting']} | {entry['config']} | {MAIN_METRICS[entry['metric']]} "
            f"| {', '.join(map(str, entry['seeds']))} | {cell(entry, 'final')} | {cell(entry, 'last_three')} | {per_seed} |"
        )
    return "\n".join(lines)


def write_report(
    root: str | Path | Sequence[str | Path],
    out: str | Path | None = None,
    compare: list[str] | None = None,
    at_steps: int | None = None,
    skills: bool = False,
) -> tuple[str, Path, Path | None]:
    """Collect the runs under ``root`` and write the markdown report and its figure.

    :param root: a folder of run folders (a sweep's output, or ``runs/``), or several.
    :param out: the markdown file (default ``root/report.md``; needed with several folders); the
        figure goes beside it as ``.png``.
    :param compare: the learning-curve figures to draw, each ``"TITLE=label,label"`` (see
        :func:`parse_comparison`); default :func:`default_comparisons`. One figure per comparison,
        ``<stem>_curves_<title>.png`` beside the markdown file.
    :param at_steps: compare the runs as they stood at this many env steps (:func:`reports_at_steps`):
        for runs of different budgets, e.g. an ablation at 1,000 epochs beside 2,000-epoch runs.
    :param skills: also draw every run's final skills, re-evaluated from its ``model.zip``, in one grid
        (:func:`sb3_fog.experiments.skills_grid.skills_grid`), ``<stem>_skills.png``; not with ``at_steps``.
    :return: the markdown text, its path and the figure's path (``None`` without metrics to plot).
    :raises FileNotFoundError: no training ``metrics.json`` under ``root`` (or none evaluated at ``at_steps``).
    :raises ReportError: several folders and no ``out``; two runs of one group with the same seed.
    """
    roots = _folders(root)
    if not roots:
        raise ReportError("no folder to report")
    if len(roots) > 1 and out is None:
        raise ReportError("several folders: say where the report goes (out / --out)")
    if skills and at_steps is not None:
        raise ReportError("the skills figure shows the final models; it cannot be drawn at_steps (--at-steps)")
    reports, skipped = collect_reports(roots)
    if not reports:
        raise FileNotFoundError(
            f"no training metrics.json under {', '.join(map(str, roots))} (finished runs of sb3-fog train or sweep write one)"
        )
    not_evaluated: list[Path] = []
    if at_steps is not None:
        reports, not_evaluated = reports_at_steps(reports, at_steps)
        if not reports:
            raise FileNotFoundError(f"no run under {', '.join(map(str, roots))} has a periodic evaluation at {at_steps:,} env steps")
    groups = group_reports(reports)
    comparisons = [parse_comparison(text, groups) for text in compare] if compare else default_comparisons(groups)
    markdown_path = Path(out) if out is not None else Path(roots[0]) / "report.md"
    markdown_path.parent.mkdir(parents=True, exist_ok=True)
    figure_path = bar_figure(groups, markdown_path.with_suffix(".png"))
    text = [
        f"# Results under {', '.join(f'`{folder}`' for folder in roots)}" + (f", at {at_steps:,} env steps" if at_steps else ""),
        "",
        *(
            [
                f"Every run as it stood at {at_steps:,} env steps: its periodic evaluation there stands for the final "
                "one, the last-three mean uses the evaluations up to it, and runs trained longer are cut there (their "
                "later and final evaluations are not read; no wall-clock).",
                "",
            ]
            if at_steps
            else []
        ),
        f"{len(reports)} finished runs in {len(groups)} groups (experiment, env, method, setting; `config` hashes the "
        "rest of the config, so rows differ in more than the seed). Cells: mean ± std over seeds (numpy's std, "
        "ddof = 0); one seed: its value. " + ("Each run's evaluation at that step." if at_steps else "Final evaluation of each run."),
        "",
        markdown_table(groups),
    ]
    if figure_path is not None:
        text += ["", f"![main metrics]({figure_path.name})"]
    summary = robust_summary(groups)
    if summary:
        text += [
            "",
            "## Headline metrics, robust to one evaluation",
            "",
            f"Per run: the final evaluation and the mean of its last {LAST_EVALUATIONS} periodic evaluations. Over seeds: "
            "mean ± std (ddof = 0) and a 95% percentile-bootstrap interval of the mean (scipy.stats.bootstrap, "
            "10,000 resamples; rough with few seeds). Also in `summary.json`.",
            "",
            robust_table(summary),
        ]
        (markdown_path.parent / "summary.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    curves = evaluation_curves(groups)
    if curves:
        text += ["", "## During training", "", "Periodic evaluations (`eval/evaluations.jsonl`), mean ± std over the seeds "
                 "that all evaluated at that step.", "", curves_table(groups, curves)]
        for comparison in comparisons:
            name = f"{markdown_path.stem}_curves_{comparison.slug}.png"
            members = [groups[n] for n in comparison.members]
            drawn = curves_figure(members, comparison_curves(curves, comparison), markdown_path.with_name(name), comparison.title)
            if drawn is not None:
                text += ["", f"### {comparison.title}", "", f"![{comparison.title}]({drawn.name})"]
    if skills:
        from sb3_fog.experiments.skills_grid import skills_grid  # loads and evaluates models: only when asked

        drawn = skills_grid(groups, markdown_path.with_name(f"{markdown_path.stem}_skills.png"))
        text += ["", "## Skills", ""]
        if drawn is None:
            text += ["No run kept its model.zip: no skills figure."]
        else:
            text += ["Each run's final skills, re-evaluated from its model.zip (the skills and reset seeds of its final "
                     "evaluation); first row: random actions from the same starts.", "", f"![skills]({drawn.name})"]
    if not_evaluated:
        text += ["", f"Left out (no periodic evaluation at {at_steps:,} env steps): " + ", ".join(f"`{path}`" for path in not_evaluated)]
    if skipped:
        text += ["", f"Skipped {len(skipped)} metrics.json without a training config (e.g. from `sb3-fog eval`)."]
    markdown = "\n".join(text) + "\n"
    markdown_path.write_text(markdown, encoding="utf-8")
    return markdown, markdown_path, figure_path
