"""Does pixel METRA learn at all, and does it learn the same with bf16 CNNs? A CPU-sized check.

On ``sb3_fog/PixelPointNav-v0`` (the point env seen from above: 32 x 32 RGB frames of the square
[-25, 25]^2, the point a one-pixel Gaussian blob; 50-step episodes), trains pixel METRA with METRA's
schedule (8 trajectories, then 50 gradient steps; Adam 1e-4, lambda from 30, alpha from 0.01) and
its CNN layout (kernel 4, stride 2, ELU) scaled down for a CPU: ``--cnn-channels`` (default 8-16-32)
in the actor, each Q and phi, ``--width`` x 2 MLPs (default 128), minibatches of ``--batch-size``
(default 64; METRA: 256), training from 2,000 transitions. Variants: ``fp32``, ``bf16_cnns``
(``METRA(bf16_cnns=True)``: every CNN under bf16 autocast) and ``bf16_all`` (also the policy's MLPs:
``policy_kwargs={"bf16_matmuls": True}``); the bf16 ones need bf16 instructions or a GPU. Each
run's 48 deterministic evaluation skills (seed 1000 + seed) are scored on their true positions:
state coverage (distinct 1 x 1 cells), beside uniform random actions (``--eval-every``: also during
training). Writes
``benchmarks/results/pixel_learning_check.json`` (runs, per-variant mean and std over seeds, the
CPU model line, the load average) and, with ``--figure``, the skills of each run.

    python benchmarks/pixel_learning_check.py --seeds 0 --timesteps 160000 --eval-every 40000 --variants fp32 bf16_cnns bf16_all --figure
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch as th
from machine import cpu_model
from stable_baselines3.common.callbacks import BaseCallback

from sb3_fog import METRA, FoGWrapper, evaluate_skills
from sb3_fog.envs import LAYOUTS, PIXEL_POINT_ID
from sb3_fog.metra.policies import bf16_available, cpu_has_bf16
from sb3_fog.plotting import plot_skill_trajectories

RESULTS = Path(__file__).parent / "results" / "pixel_learning_check.json"
VARIANTS = {
    "fp32": {},
    "bf16_cnns": {"bf16_cnns": True},
    "bf16_all": {"bf16_cnns": True, "policy_kwargs_extra": {"bf16_matmuls": True}},
}



def make_env(seed: int) -> FoGWrapper:
    # the wrapper's own phi is not used (METRA trains its own): the smallest CNN
    return FoGWrapper(gym.make(PIXEL_POINT_ID), skill_dim=2, phi_cnn_channels=(8,), seed=seed)


class CoverageCurve(BaseCallback):
    """The state coverage of the 48 evaluation skills every ``every`` env steps (the same skills as the final one)."""

    def __init__(self, every: int, seed: int) -> None:
        super().__init__()
        self.every, self.seed, self.points = every, seed, []

    def _on_step(self) -> bool:
        if self.every and self.num_timesteps % self.every == 0:
            coverage = evaluate_skills(self.model, make_env(self.seed), n_skills=48, seed=1000 + self.seed).state_coverage
            self.points.append([self.num_timesteps, coverage])
        return True


def train(variant: str, seed: int, args: argparse.Namespace) -> tuple[METRA | None, float, list]:
    th.manual_seed(seed)
    np.random.seed(seed)
    if variant == "random":
        return None, 0.0, []
    channels = tuple(args.cnn_channels)
    extra = dict(VARIANTS[variant])
    policy_extra = extra.pop("policy_kwargs_extra", {})
    model = METRA(
        "MultiInputPolicy",
        make_env(seed),
        learning_starts=2_000,
        batch_size=args.batch_size,
        buffer_size=args.timesteps,
        policy_kwargs={"net_arch": [args.width, args.width], "features_extractor_kwargs": {"channels": channels}, **policy_extra},
        phi_net_arch=(args.width, args.width),
        phi_cnn_channels=channels,
        seed=seed,
        device="cpu",
        **extra,
    )
    curve = CoverageCurve(args.eval_every, seed)
    start = time.perf_counter()
    model.learn(args.timesteps, callback=curve)
    return model, time.perf_counter() - start, curve.points


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    parser.add_argument("--timesteps", type=int, default=40_000)
    parser.add_argument("--variants", nargs="+", default=["fp32", "bf16_cnns"], choices=list(VARIANTS))
    parser.add_argument("--width", type=int, default=128)
    parser.add_argument("--cnn-channels", type=int, nargs="+", default=[8, 16, 32])
    parser.add_argument("--batch-size", type=int, default=64)
    parser.add_argument("--eval-every", type=int, default=0, help="also evaluate every this many env steps (the train time includes it)")
    parser.add_argument("--figure", action="store_true", help="also draw every run's skills (a PNG beside the JSON)")
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args()
    th.set_num_threads(1)
    variants = [name for name in args.variants if name == "fp32" or bf16_available()]
    rows, evaluations, loads = [], [], []
    for seed in args.seeds:
        for variant in ["random", *variants]:
            model, seconds, curve = train(variant, seed, args)
            evaluation = evaluate_skills(model, make_env(seed), n_skills=48, seed=1000 + seed)
            loads.append(os.getloadavg()[0])
            row = {"variant": variant, "seed": seed, "train_s": round(seconds, 1), "state_coverage": evaluation.state_coverage,
                   "coverage_curve": curve}
            rows.append(row)
            evaluations.append((row, evaluation))
            print(json.dumps(row), flush=True)
            write(args, variants, rows, loads, finished=False)  # what is done survives a killed check
    write(args, variants, rows, loads, finished=True)
    if args.figure:
        draw(args, variants, evaluations)


def write(args: argparse.Namespace, variants: list[str], rows: list[dict], loads: list[float], finished: bool) -> None:
    summary = {}
    for variant in ["random", *variants]:
        values = [row["state_coverage"] for row in rows if row["variant"] == variant]
        if not values:
            continue
        summary[variant] = {"state_coverage_mean": float(np.mean(values)), "state_coverage_std": float(np.std(values)),
                            "per_seed": values}
    result = {
        "command": "python benchmarks/pixel_learning_check.py " + " ".join(
            [f"--seeds {' '.join(map(str, args.seeds))}", f"--timesteps {args.timesteps}", f"--variants {' '.join(args.variants)}",
             f"--eval-every {args.eval_every}", f"--width {args.width}", f"--cnn-channels {' '.join(map(str, args.cnn_channels))}", f"--batch-size {args.batch_size}"]
        ),
        "cpu": cpu_model(),
        "cpu_has_bf16": cpu_has_bf16(),
        "date": time.strftime("%Y-%m-%d"),
        "loadavg": [min(loads), max(loads)],
        "skipped_variants": sorted(set(args.variants) - set(variants)),
        "finished": finished,
        "runs": rows,
        "summary": summary,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=1) + "\n")
    if finished:
        print(json.dumps(summary))


def draw(args: argparse.Namespace, variants: list[str], evaluations: list) -> None:
    """Every run's skills, one panel each (a PNG beside the JSON)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(3.2 * (1 + len(variants)), 3.2 * len(args.seeds)))
    FigureCanvasAgg(figure)
    for index, (row, evaluation) in enumerate(evaluations):
        axis = figure.add_subplot(len(args.seeds), 1 + len(variants), index + 1)
        title = f"{row['variant']}, seed {row['seed']}: {row['state_coverage']} cells"
        plot_skill_trajectories(evaluation, LAYOUTS[PIXEL_POINT_ID], title=title, axis=axis)
    figure.tight_layout()
    figure.savefig(args.out.with_suffix(".png"), dpi=80)


if __name__ == "__main__":
    main()
