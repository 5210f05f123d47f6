"""Env steps per second of METRA and FoG on HalfCheetah: METRA's 8 trajectories one after another
(1 env) or stepped together (8 envs in a DummyVecEnv).

The schedule is the same: an epoch is 8 trajectories of 200 steps, then 50 gradient steps, batch
256, 2 x ``--width`` networks. With 1 env SB3 counts ``train_freq = (8, "episode")``; with 8 envs
``train_freq = (200, "step")`` (200 steps of each env, as the experiment configs do with
``env.n_envs: 8``). The policy then runs once per 8 env steps instead of once per step, which is
where the time goes at small widths. After a warm-up epoch, chunks of ``--epochs`` epochs are timed
in turn (all four models, round after round, ``--repeats`` rounds), so that machine noise hits all
alike; the median chunk gives the steps per second. Writes ``benchmarks/results/parallel_envs.json``.

    python benchmarks/parallel_envs.py --width 256 --epochs 2 --repeats 5
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3.common.env_util import make_vec_env

from sb3_fog import METRA, FoG, FoGWrapper
from sb3_fog.envs import HALFCHEETAH_ID
from sb3_fog.scores import halfcheetah_not_flipped

RESULTS = Path(__file__).parent / "results" / "parallel_envs.json"
TRAJECTORIES, LENGTH = 8, 200
EPOCH = TRAJECTORIES * LENGTH


def build(method: str, n_envs: int, width: int, seed: int):
    score = halfcheetah_not_flipped(alpha=0.0) if method == "fog" else None

    def make_env() -> gym.Env:
        return FoGWrapper(gym.make(HALFCHEETAH_ID), skill_dim=4, score=score, intrinsic_reward=False)

    venv = make_vec_env(make_env, n_envs=n_envs, seed=seed)
    train_freq = (TRAJECTORIES, "episode") if n_envs == 1 else (EPOCH // n_envs, "step")
    algorithm = FoG if method == "fog" else METRA
    return algorithm(
        "MlpPolicy", venv, learning_starts=EPOCH, batch_size=256, train_freq=train_freq, gradient_steps=50,
        seed=seed, device="cpu", policy_kwargs={"net_arch": [width, width]}, phi_net_arch=(width, width),
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--width", type=int, nargs="+", default=[256])
    parser.add_argument("--epochs", type=int, default=2, help="epochs per timed chunk")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    th.set_num_threads(args.threads)
    runs = [(method, n_envs) for method in ("metra", "fog") for n_envs in (1, TRAJECTORIES)]
    results = {}
    for width in args.width:
        models = {f"{method}-{n}envs": build(method, n, width, seed=0) for method, n in runs}
        for model in models.values():  # warm-up: the random-action epoch and the first training
            model.learn(2 * EPOCH)
        chunks: dict[str, list[float]] = {name: [] for name in models}
        for _ in range(args.repeats):
            for name, model in models.items():
                start_steps, start = model.num_timesteps, time.perf_counter()
                model.learn(args.epochs * EPOCH, reset_num_timesteps=False)
                chunks[name].append((model.num_timesteps - start_steps) / (time.perf_counter() - start))
        fps = {name: float(np.median(values)) for name, values in chunks.items()}
        speedup = {method: fps[f"{method}-{TRAJECTORIES}envs"] / fps[f"{method}-1envs"] for method in ("metra", "fog")}
        results[str(width)] = {"steps_per_second": fps, "speedup_8_over_1": speedup, "all_chunks": chunks}
        print(json.dumps({"width": width, **results[str(width)]}), flush=True)
    RESULTS.parent.mkdir(exist_ok=True)
    RESULTS.write_text(
        json.dumps(
            {
                "command": f"python benchmarks/parallel_envs.py --width {' '.join(map(str, args.width))} "
                f"--epochs {args.epochs} --repeats {args.repeats} --threads {args.threads}",
                "machine": f"{platform.processor() or platform.machine()}, {args.threads} torch thread(s)",
                "date": time.strftime("%Y-%m-%d"),
                "results": results,
            },
            indent=2,
        )
    )
    print("\n| networks | method | 1 env steps/s | 8 envs steps/s | 8 / 1 |")
    print("|---|---|---|---|---|")
    for width, result in results.items():
        fps = result["steps_per_second"]
        for method in ("metra", "fog"):
            print(
                f"| 2 x {width} | {method} | {fps[f'{method}-1envs']:.0f} | {fps[f'{method}-{TRAJECTORIES}envs']:.0f} | "
                f"{result['speedup_8_over_1'][method]:.2f} |"
            )


if __name__ == "__main__":
    main()
