"""A short demo on the embedded point environment: METRA vs FoG ("stay north") vs random actions.

Run ``sb3-fog demo`` (or ``./run.sh demo``; ``python -m sb3_fog.applications.demo`` is the same). It trains METRA
and FoG with a "stay in the north half" score on ``sb3_fog/PointNav-v0``, evaluates 48 deterministic
skills of each and of a random policy, prints state coverage and the share of coverage in the north,
and writes a figure of the skills' trajectories to ``demo_skills.png``.

``sb3-fog demo --pretrained`` trains nothing: it evaluates the trained HalfCheetah models
committed under ``models/`` (METRA and FoG, "do not flip over") as their runs' configs say, prints
their flips and coverage, and draws their skills side by side (``halfcheetah_skills.png``). That is a
re-evaluation: each line and panel names the CPU it ran on and what the run recorded in its
``metrics.json``, which another CPU need not give again (:mod:`sb3_fog.evaluation.reevaluation`).
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch as th

from sb3_fog.envs import LAYOUTS, POINT_ID
from sb3_fog.evaluation import SkillEvaluation, evaluate_skills
from sb3_fog.evaluation.plotting import plot_skill_trajectories
from sb3_fog.evaluation.reevaluation import cpu_name, recorded_metrics, reevaluation_label
from sb3_fog.fog import FoG
from sb3_fog.metra import METRA
from sb3_fog.scores import point_north
from sb3_fog.wrappers import FoGWrapper

METHODS = ("random", "metra", "fog")
#: The committed trained models (a run folder each: model.zip, config.yaml, metrics.json, eval/).
MODELS_DIR = Path(__file__).resolve().parents[2] / "models"
#: The models ``--pretrained`` shows, in the order of the figure's panels.
PRETRAINED = ("halfcheetah_noflip_metra", "halfcheetah_noflip_fog")


def north(cells: np.ndarray) -> np.ndarray:
    return cells[:, 1] > 0.0


@dataclass
class PointRun:
    method: str
    seed: int
    timesteps: int
    seconds: float
    evaluation: SkillEvaluation


def train_point(method: str, seed: int, timesteps: int, net_width: int = 256) -> PointRun:
    """Train ``method`` ("random", "metra" or "fog") on the point env and evaluate 48 skills.

    METRA's schedule (8 trajectories, then 50 gradient steps) and hyperparameters, except smaller
    networks (``net_width`` x 2 instead of 1024 x 2) and ``learning_starts`` of 2,000 transitions,
    to fit a CPU budget.
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    th.manual_seed(seed)
    score = point_north(alpha=0.0) if method == "fog" else None
    env = FoGWrapper(gym.make(POINT_ID), skill_dim=2, score=score, seed=seed)
    start = time.perf_counter()
    model = None
    if method != "random":
        algorithm = FoG if method == "fog" else METRA
        model = algorithm(
            "MlpPolicy",
            env,
            learning_starts=2_000,
            policy_kwargs={"net_arch": [net_width, net_width]},
            phi_net_arch=(net_width, net_width),
            seed=seed,
            device="cpu",
        )
        model.learn(timesteps)
    seconds = time.perf_counter() - start
    evaluation = evaluate_skills(model, env, n_skills=48, region=north, seed=1000 + seed)
    return PointRun(method, seed, timesteps, seconds, evaluation)


def plot_runs(runs: list[PointRun], path: str) -> None:
    """One panel per run: the 48 skills' x-y trajectories, coloured by skill direction."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(4 * len(runs), 4))
    FigureCanvasAgg(figure)
    for index, run in enumerate(runs):
        axis = figure.add_subplot(1, len(runs), index + 1)
        title = f"{run.method}: coverage {run.evaluation.state_coverage}, north {run.evaluation.region_share:.0%}"
        plot_skill_trajectories(run.evaluation, LAYOUTS[POINT_ID], title=title, axis=axis)
        axis.axhline(0.0, color="grey", lw=0.8, ls="--")
    figure.tight_layout()
    figure.savefig(path, dpi=80)


def evaluate_pretrained(name: str, models_dir: Path = MODELS_DIR) -> tuple[str, SkillEvaluation]:
    """Evaluate one committed model as its run's config says (48 skills, the run's seed); return
    a label (method, seed, steps) and the evaluation."""
    # Imported here: the point demo needs none of the experiment machinery.
    from sb3_fog.experiments.runner import evaluate_run_folder

    run = models_dir / name
    if not (run / "model.zip").is_file():
        raise FileNotFoundError(
            f"{run / 'model.zip'} not found: the trained models live in the repository's models/ folder "
            "(a clone of sb3_fog has them; a wheel does not)"
        )
    config, model, evaluation = evaluate_run_folder(run)
    return f"{type(model).__name__}, seed {config.seed}, {model.num_timesteps:,} steps", evaluation


def show_pretrained(out: str, models_dir: Path = MODELS_DIR) -> list[tuple[str, SkillEvaluation]]:
    """Evaluate the committed HalfCheetah models, print their metrics and draw them side by side."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from sb3_fog.envs import HALFCHEETAH_ID
    from sb3_fog.evaluation.plotting import evaluation_summary

    results = [evaluate_pretrained(name, models_dir) for name in PRETRAINED]
    cpu = cpu_name()
    figure = Figure(figsize=(6.0 * len(results), 5.4))
    FigureCanvasAgg(figure)
    for index, (name, (label, evaluation)) in enumerate(zip(PRETRAINED, results, strict=True)):
        # A re-evaluation: on a CPU other than the run's its numbers may differ (sb3_fog.evaluation.reevaluation).
        again = reevaluation_label(evaluation.metrics(), recorded_metrics(models_dir / name), cpu)
        print(
            f"{label}: flips {evaluation.flip_percentage:5.1f}% of {len(evaluation.trajectories)} skills, "
            f"state coverage {evaluation.state_coverage} cells, mean score {evaluation.mean_score:.2f} ({again})"
        )
        axis = figure.add_subplot(1, len(results), index + 1)
        title = f"{label}\n{evaluation_summary(evaluation)}\n{again}"
        plot_skill_trajectories(evaluation, LAYOUTS[HALFCHEETAH_ID], title=title, axis=axis)
    figure.tight_layout()
    figure.savefig(out, dpi=80)
    print(f"skills plotted to {out}")
    return results


def main(argv: list[str] | None = None, prog: str = "sb3-fog demo") -> None:
    """Entry point of ``sb3-fog demo`` (and ``python -m sb3_fog.applications.demo``).

    :param argv: the arguments (default: ``sys.argv[1:]``).
    :param prog: the command's name in its usage and messages.
    """
    parser = argparse.ArgumentParser(prog=prog, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--timesteps", type=int, default=12_000, help="env steps per method")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--out",
        default=None,
        help="where to write the figure (default demo_skills.png, or halfcheetah_skills.png with --pretrained)",
    )
    parser.add_argument(
        "--pretrained",
        action="store_true",
        help="train nothing: evaluate the committed HalfCheetah models (METRA, FoG) under models/",
    )
    args = parser.parse_args(argv)
    th.set_num_threads(1)  # small MLPs: 1 thread is much faster than 2 on small CPUs
    if args.pretrained:
        show_pretrained(args.out or "halfcheetah_skills.png")
        return
    args.out = args.out or "demo_skills.png"
    runs = []
    for method in METHODS:
        run = train_point(method, args.seed, args.timesteps)
        runs.append(run)
        print(
            f"{method:>6}: state coverage {run.evaluation.state_coverage:4d} cells, "
            f"share in the north {run.evaluation.region_share:6.1%}, {run.seconds:6.1f} s"
        )
    plot_runs(runs, args.out)
    print(f"skills plotted to {args.out}")


if __name__ == "__main__":
    main(prog="python -m sb3_fog.applications.demo")
