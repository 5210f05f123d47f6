"""Copy the small result files of finished runs out of a runs folder, e.g. into a repository.

A run folder holds a model, checkpoints with replay buffers and TensorBoard logs (hundreds of MB);
what a report needs is three small files per run: ``config.yaml``, ``metrics.json`` and
``eval/evaluations.jsonl``. :func:`export_results` copies those of every finished run under a
folder to the same relative paths under another, so ``sb3-fog report`` on the copy gives the same
table and learning curves, and copying the files back lets a sweep skip those runs.
"""

from __future__ import annotations

import filecmp
import shutil
from dataclasses import dataclass, field
from pathlib import Path

from sb3_fog.experiments.report import collect_reports
from sb3_fog.experiments.runner import CONFIG_FILE, EVALUATIONS_FILE, METRICS_FILE

RESULT_FILES = (CONFIG_FILE, METRICS_FILE, EVALUATIONS_FILE)
#: What ``with_model`` adds: the final model (a few MB at 2 x 256) and its skills figure.
MODEL_FILES = ("model.zip", "skills.png")


class ExportError(RuntimeError):
    """The export would lose or mix up results: a destination file differs from the run's (and
    overwriting was not asked for), or the destination lies inside the runs folder."""


@dataclass
class ExportedRun:
    """One run's export: its path relative to the source folder and what happened to each file."""

    run: Path
    copied: list[str] = field(default_factory=list)
    unchanged: list[str] = field(default_factory=list)
    missing: list[str] = field(default_factory=list)


def export_results(
    root: str | Path, dest: str | Path, overwrite: bool = False, with_model: bool = False
) -> list[ExportedRun]:
    """Copy ``config.yaml``, ``metrics.json`` and ``eval/evaluations.jsonl`` of every finished run under
    ``root`` (a training ``metrics.json`` marks one) to the same relative path under ``dest``.

    Every file is checked before any is copied, so a conflict leaves ``dest`` as it was.

    :param root: a folder of run folders (a sweep's ``--out``), or one run folder.
    :param dest: where the copies go (created if missing); must not be inside ``root``.
    :param overwrite: replace destination files that differ from the run's; otherwise such a file
        stops the export (results already kept are not replaced silently).
    :param with_model: copy the final ``model.zip`` and ``skills.png`` too (e.g. a model to commit,
        which ``sb3-fog eval`` and ``sb3-fog gallery`` read with the run's config beside it).
    :return: one entry per finished run, in path order; ``missing`` lists files the run lacks (a run
        with no periodic evaluation has no ``evaluations.jsonl``).
    :raises FileNotFoundError: no finished run under ``root``.
    :raises ExportError: ``dest`` is ``root`` or inside it (the copies would be found as runs), or a
        destination file differs and ``overwrite`` is false.
    """
    root, dest = Path(root).resolve(), Path(dest).resolve()
    if dest == root or root in dest.parents:
        raise ExportError(f"the destination {dest} is inside the runs folder {root}")
    reports, _ = collect_reports(root)
    if not reports:
        raise FileNotFoundError(f"no finished run under {root} (a finished run has a training {METRICS_FILE})")

    plan: list[tuple[ExportedRun, list[tuple[Path, Path]]]] = []
    conflicts = []
    for report in reports:
        run_dir = Path(report["_path"]).parent
        exported = ExportedRun(run=run_dir.relative_to(root))
        copies = []
        for name in RESULT_FILES + (MODEL_FILES if with_model else ()):
            source, target = run_dir / name, dest / exported.run / name
            if not source.is_file():
                exported.missing.append(name)
            elif target.is_file() and filecmp.cmp(source, target, shallow=False):
                exported.unchanged.append(name)
            else:
                if target.exists() and not overwrite:
                    conflicts.append(target)
                copies.append((source, target))
                exported.copied.append(name)
        plan.append((exported, copies))
    if conflicts:
        listed = "\n  ".join(str(path) for path in conflicts)
        raise ExportError(f"{len(conflicts)} destination files differ from the runs' (overwrite to replace them):\n  {listed}")

    for _, copies in plan:
        for source, target in copies:
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, target)
    return [exported for exported, _ in plan]
