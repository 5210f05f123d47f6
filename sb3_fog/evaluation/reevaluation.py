"""Re-evaluations of saved models: which CPU ran them, and how they compare with what the run recorded.

A run writes the metrics of its final evaluation to ``metrics.json``. Evaluating its ``model.zip``
again (``sb3-fog demo --pretrained``, ``sb3-fog eval``, ``sb3-fog gallery``, notebook 02)
rolls out the same skills from the same reset seeds with the policy's mean action, and on the machine
the run trained on it gives the same numbers. On another CPU it need not: torch and MuJoCo pick other
kernels there (AVX2 instead of AVX-512 code paths, other BLAS / oneDNN blocking), which round in
another order; an action differs in its last bits, 200 steps of contact physics amplify that, and a
skill or two end otherwise. One of 48 skills is 2.1 points of flips. This module names the CPU of a
re-evaluation and puts the recorded numbers beside it, so that a reader sees both and why they differ
(docs/evaluation.md, "Re-evaluating a saved model").
"""

from __future__ import annotations

import json
import platform
import subprocess
from pathlib import Path
from typing import Any

#: Why a re-evaluation may differ from the run's own numbers, for figures, pages and printouts.
WHY_THEY_DIFFER = (
    "floating point rounds differently on another CPU (AVX2 vs AVX-512 kernels, other BLAS), "
    "so a skill or two can end otherwise"
)
#: The metrics :func:`recorded_comparison` puts side by side, with how each is written.
COMPARED = (("flip_percentage", "flips", "{:.1f}%"), ("state_coverage", "cells", "{:.0f}"))


def cpu_model() -> str:
    """``lscpu``'s "Model name" line (hosts differ 2-3x, so every timing names its CPU); the platform's
    processor name where lscpu is missing or has no such line. The benchmarks and the run folders'
    session logs record this."""
    try:
        lines = subprocess.run(["lscpu"], capture_output=True, text=True, timeout=10).stdout.splitlines()
    except (OSError, subprocess.SubprocessError):
        lines = []
    for line in lines:
        if line.startswith("Model name:"):
            return line.split(":", 1)[1].strip()
    return platform.processor() or platform.machine()


def cpu_name() -> str:
    """The CPU's model name (``/proc/cpuinfo``'s first ``model name``), else the platform's processor name.

    Example::

        >>> isinstance(cpu_name(), str) and len(cpu_name()) > 0
        True
    """
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as cpuinfo:
            for line in cpuinfo:
                key, _, value = line.partition(":")
                if key.strip() == "model name" and value.strip():
                    return value.strip()
    except OSError:
        pass  # not Linux: the platform module's name below
    return platform.processor() or platform.machine() or "unknown CPU"


def recorded_metrics(run_dir: str | Path) -> dict[str, float]:
    """The scalar metrics of a run folder's ``metrics.json`` (its final evaluation); empty without one.

    :param run_dir: the run folder (``model.zip``, ``config.yaml``, ``metrics.json``).
    """
    try:
        report: Any = json.loads((Path(run_dir) / "metrics.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    metrics = report.get("metrics") if isinstance(report, dict) else None
    if not isinstance(metrics, dict):
        return {}
    return {
        key: float(value) for key, value in metrics.items() if isinstance(value, (int, float)) and not isinstance(value, bool)
    }


def recorded_comparison(now: dict[str, float], recorded: dict[str, float]) -> str | None:
    """``"the run recorded 10.4% flips, 66 cells"``: the run's own values of the compared metrics.

    :param now: the metrics of the re-evaluation (:meth:`sb3_fog.SkillEvaluation.metrics`).
    :param recorded: the run's (:func:`recorded_metrics`).
    :return: ``None`` when the run recorded none of the metrics the re-evaluation has.
    """
    parts = [f"{form.format(recorded[key])} {unit}" for key, unit, form in COMPARED if key in now and key in recorded]
    return f"the run recorded {', '.join(parts)}" if parts else None


def differs(now: dict[str, float], recorded: dict[str, float]) -> bool:
    """Whether any compared metric of the re-evaluation differs from the run's (beyond float noise)."""
    return any(key in recorded and key in now and abs(now[key] - recorded[key]) > 1e-6 for key, _, _ in COMPARED)


def reevaluation_label(now: dict[str, float], recorded: dict[str, float], cpu: str | None = None) -> str:
    """A line for a figure or a printout that says this is a re-evaluation, where, and what the run had.

    Example::

        >>> reevaluation_label({"flip_percentage": 12.5}, {"flip_percentage": 10.4}, cpu="AMD EPYC")
        're-evaluated on AMD EPYC; the run recorded 10.4% flips'

    :param now: the re-evaluation's metrics.
    :param recorded: the run's ``metrics.json`` metrics (empty: only the CPU is named).
    :param cpu: the CPU's name (default :func:`cpu_name`).
    """
    comparison = recorded_comparison(now, recorded)
    return f"re-evaluated on {cpu or cpu_name()}" + (f"; {comparison}" if comparison else "")
