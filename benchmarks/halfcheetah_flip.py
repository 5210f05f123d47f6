"""The paper's headline state-based claim on our CPUs: METRA flips HalfCheetah, FoG does not.

Trains METRA and FoG ("not flipped over": 1 if cos(pitch) >= 0 else alpha = 0) on
``sb3_fog/HalfCheetah-v0`` with 4-D continuous skills (the FoG paper's setting) and METRA's schedule
and hyperparameters, except 2 x 256 networks instead of 2 x 1024 (a 10x cheaper gradient step) and
far fewer epochs than the paper's 9,000. Every ``--eval-every`` epochs it evaluates 48 deterministic
skills: flip percentage (share of trajectories upside down at any step) and state coverage
(distinct floor(x) cells). States reach the networks raw unless ``--state-normalization preset``
(METRA's fixed statistics; the experiment configs use it, and with it the skills move much earlier:
benchmarks/RESULTS.md). One JSON line per evaluation goes to
``benchmarks/results/halfcheetah_flip.jsonl`` (appended, so runs of different seeds and methods can
run in parallel processes).

    python benchmarks/halfcheetah_flip.py --method metra --seeds 0 1 2 --epochs 1000
    python benchmarks/halfcheetah_flip.py --method fog --seeds 0 1 2 --epochs 1000
    python benchmarks/halfcheetah_flip.py --summary
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3.common.callbacks import BaseCallback

from sb3_fog import METRA, FoG, FoGWrapper, evaluate_skills
from sb3_fog.envs import HALFCHEETAH_ID
from sb3_fog.scores import halfcheetah_not_flipped

RESULTS = Path(__file__).parent / "results" / "halfcheetah_flip.jsonl"
EPOCH = 8 * 200


class PeriodicEvaluation(BaseCallback):
    def __init__(self, method: str, seed: int, every_epochs: int, started: float, normalization: str | None) -> None:
        super().__init__()
        self.method, self.seed, self.every, self.started = method, seed, every_epochs * EPOCH, started
        self.normalization = normalization
        self.env = FoGWrapper(gym.make(HALFCHEETAH_ID), skill_dim=4, score=halfcheetah_not_flipped(),
                              state_normalization=normalization, intrinsic_reward=False)

    def _on_step(self) -> bool:
        if self.num_timesteps % self.every == 0:
            result = evaluate_skills(self.model, self.env, n_skills=48, seed=1000 + self.seed)
            row = {"method": self.method, "seed": self.seed, "epoch": self.num_timesteps // EPOCH,
                   "env_steps": self.num_timesteps, "minutes": (time.perf_counter() - self.started) / 60,
                   "state_normalization": self.normalization,
                   **result.metrics()}
            RESULTS.parent.mkdir(exist_ok=True)
            with RESULTS.open("a") as file:
                file.write(json.dumps(row) + "\n")
            print(json.dumps(row), flush=True)
        return True


def train(method: str, seed: int, epochs: int, eval_every: int, width: int, normalization: str | None) -> None:
    th.manual_seed(seed)
    score = halfcheetah_not_flipped(alpha=0.0) if method == "fog" else None
    env = FoGWrapper(gym.make(HALFCHEETAH_ID), skill_dim=4, score=score, seed=seed, state_normalization=normalization)
    algorithm = FoG if method == "fog" else METRA
    model = algorithm("MlpPolicy", env, policy_kwargs={"net_arch": [width, width]}, phi_net_arch=(width, width),
                      seed=seed, device="cpu")
    model.learn(epochs * EPOCH, callback=PeriodicEvaluation(method, seed, eval_every, time.perf_counter(), normalization))


def summary() -> None:
    rows = [json.loads(line) for line in RESULTS.read_text().splitlines() if line.strip()]
    print("| states | method | epoch | seeds | flip % (mean +- std) | state coverage (mean +- std) |")
    print("|---|---|---|---|---|---|")
    for normalization in (None, "preset"):
        for method in ("metra", "fog"):
            mine = [r for r in rows if r["method"] == method and r.get("state_normalization") == normalization]
            for epoch in sorted({r["epoch"] for r in mine}):
                picked = [r for r in mine if r["epoch"] == epoch]
                flips = [r["flip_percentage"] for r in picked]
                cover = [r["state_coverage"] for r in picked]
                seeds = ",".join(str(r["seed"]) for r in picked)
                print(f"| {normalization or 'raw'} | {method} | {epoch} | {seeds} | {np.mean(flips):.1f} +- {np.std(flips):.1f} | "
                      f"{np.mean(cover):.1f} +- {np.std(cover):.1f} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--method", choices=["metra", "fog"])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--epochs", type=int, default=1000)
    parser.add_argument("--eval-every", type=int, default=250, help="epochs between evaluations")
    parser.add_argument("--width", type=int, default=256)
    parser.add_argument("--state-normalization", choices=["preset"], default=None, help="METRA's fixed statistics")
    parser.add_argument("--summary", action="store_true", help="print the table of the results file")
    args = parser.parse_args()
    if args.summary:
        summary()
        return
    if args.method is None:
        parser.error("--method is required unless --summary")
    th.set_num_threads(1)
    for seed in args.seeds:
        train(args.method, seed, args.epochs, args.eval_every, args.width, args.state_normalization)


if __name__ == "__main__":
    main()
