"""The CPU-sized pixel check: do skills spread from pixels at all? METRA and FoG vs a random policy.

Reads two finished runs of ``configs/pixel_cheetah_avoid_right.yaml --profile cpu_small`` (32 x 32
frames, narrow CNNs; FoG with the stand-in frame score "avoid the right area"), evaluates a random
policy in the same evaluation env (the run's config: 48 skills, the run's evaluation seed), and writes
the three evaluations' metrics (state coverage of the true x, the share of states and cells on the
safe, left side) with the runs' periodic evaluations and wall time to ``--out`` (JSON), and their
skills side by side to a figure beside it.

    sb3-fog train configs/pixel_cheetah_avoid_right.yaml --profile cpu_small --out runs/pixel_cpu/fog-seed0
    sb3-fog train configs/pixel_cheetah_avoid_right.yaml --profile cpu_small --set method=metra --out runs/pixel_cpu/metra-seed0
    python benchmarks/pixel_cpu_check.py runs/pixel_cpu/metra-seed0 runs/pixel_cpu/fog-seed0

This is a check of the pipeline's learning at ~10% of the paper's epochs and a fraction of its
networks, not a reproduction.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import torch as th
from machine import cpu_model
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from sb3_fog.envs import LAYOUTS
from sb3_fog.evaluation import SkillEvaluation
from sb3_fog.experiments.runner import EVALUATIONS_FILE, METRICS_FILE, evaluate_run_folder, load_run_config
from sb3_fog.plotting import evaluation_summary, plot_skill_trajectories

RESULTS = Path(__file__).parent / "results" / "pixel_cpu_check.json"
#: What the JSON keeps of each evaluation.
KEPT = ("state_coverage", "region_share", "region_state_share", "safe_state_coverage", "mean_score", "flip_percentage")



def evaluate_run(run: Path) -> tuple[str, SkillEvaluation, dict[str, Any]]:
    """Evaluate a finished run's model as its config says; also return what the run recorded."""
    config, _, evaluation = evaluate_run_folder(run)
    recorded = json.loads((run / METRICS_FILE).read_text(encoding="utf-8"))
    lines = (run / EVALUATIONS_FILE).read_text(encoding="utf-8").splitlines() if (run / EVALUATIONS_FILE).is_file() else []
    periodic = [json.loads(line) for line in lines if line.strip()]
    facts = {
        "run": str(run),
        "method": config.method,
        "seed": config.seed,
        "env_steps": recorded["total_timesteps"],
        "wall_clock_min": recorded["wall_clock_s"] / 60.0,
        "recorded_final": {key: recorded["metrics"].get(key) for key in KEPT},
        "periodic": [{"timesteps": row["timesteps"], **{key: row.get(key) for key in KEPT}} for row in periodic],
    }
    return config.method.upper() if config.method == "metra" else "FoG", evaluation, facts


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", nargs="+", type=Path, help="finished run folders (METRA, FoG)")
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args()
    th.set_num_threads(1)
    # uniform random actions in the first run's evaluation env (same skills, seeds, frames)
    panels: list[tuple[str, SkillEvaluation]] = [("random", evaluate_run_folder(args.runs[0], random_actions=True)[2])]
    report: dict[str, Any] = {"cpu": cpu_model(), "torch_threads": 1, "runs": {}, "final": {}}
    report["final"]["random"] = {key: panels[0][1].metrics().get(key) for key in KEPT}
    for run in args.runs:
        label, evaluation, facts = evaluate_run(run)
        panels.append((label, evaluation))
        report["runs"][label] = facts
        report["final"][label] = {key: evaluation.metrics().get(key) for key in KEPT}
    config = load_run_config(args.runs[0])
    report["setting"] = {
        "env": config.env.id,
        "env_kwargs": config.env.kwargs,
        "score": config.score.name if config.score else None,
        "epochs": config.epochs,
        "algo_kwargs": config.algo_kwargs,
        "eval": {"n_skills": config.eval.n_skills, "region": config.eval.region},
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(report, indent=2, default=str) + "\n", encoding="utf-8")
    figure = Figure(figsize=(5.5 * len(panels), 5.0))
    FigureCanvasAgg(figure)
    for index, (label, evaluation) in enumerate(panels):
        axis = figure.add_subplot(1, len(panels), index + 1)
        plot_skill_trajectories(evaluation, LAYOUTS[config.env.id], axis=axis,
                                title=f"{label}\n{evaluation_summary(evaluation)}")
    figure.tight_layout()
    figure.savefig(args.out.with_suffix(".png"), dpi=80)
    for label, metrics in report["final"].items():
        print(f"{label:>7}: " + ", ".join(f"{key} {value:.3g}" for key, value in metrics.items() if value is not None))
    print(f"wrote {args.out} and {args.out.with_suffix('.png')}")


if __name__ == "__main__":
    main()
