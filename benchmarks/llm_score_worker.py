"""The confined worker's cost per training step, beside in-process scoring and a FoG step on HalfCheetah.

An LLM-written score runs in a confined worker process (``sb3_fog.llm.SandboxedScore``): every
``score_batch`` is one round trip through a pipe. Measured side by side in one run:

1. the time of one ``score(states)`` call through the worker, for batches of 1 (``FoGWrapper``
   scores each env's state as it is reached) and 8 (``VecStateScoring`` over 8 envs), beside the
   same function called in this process (``StateScore``); HalfCheetah-shaped 18-D states and the
   paper's function ``abs(state[2]) <= 1.57``;
2. a FoG epoch on state HalfCheetah (8 trajectories x 200 steps = 1,600 env steps + 50 gradient
   steps, 2 x 256 networks, one torch thread), with no score, the in-process score and the worker
   score, timed in turn after a warm-up; one env step's share of it is the epoch / 1,600.

The worker's share of a step is its per-call time over a FoG step (target: under 5%). Writes
``benchmarks/results/llm_score_worker.json``.

    python benchmarks/llm_score_worker.py --calls 3000 --rounds 5 --repeats 3
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch as th

from sb3_fog import FoG, FoGWrapper
from sb3_fog.envs import HALFCHEETAH_ID
from sb3_fog.llm import SandboxedScore
from sb3_fog.scores import Score, StateScore

RESULTS = Path(__file__).parent / "results" / "llm_score_worker.json"
SOURCE = "def score(state):\n    return abs(state[2]) <= 1.57\n"
EPOCH_STEPS, GRADIENT_STEPS = 8 * 200, 50


def front_tip_upright(state: np.ndarray) -> bool:
    """The same function as ``SOURCE``, for the in-process score."""
    return abs(state[2]) <= 1.57


def cpu_model() -> str:
    try:
        lines = subprocess.run(["lscpu"], capture_output=True, text=True, check=True).stdout.splitlines()
    except (OSError, subprocess.CalledProcessError):
        return platform.processor() or platform.machine()
    return next((line.strip() for line in lines if line.strip().startswith("Model name")), "unknown")


def call_microseconds(score: Score, states: np.ndarray, calls: int, gap_s: float) -> float:
    """Mean time of ``score(states)``; with ``gap_s`` of busy work before each call, as a training step
    has (the worker then sleeps between calls and must be woken, with cold caches, as in training)."""
    total = 0.0
    for _ in range(calls):
        if gap_s:
            until = time.perf_counter() + gap_s
            while time.perf_counter() < until:
                pass
        start = time.perf_counter()
        score(states)
        total += time.perf_counter() - start
    return total / calls * 1e6


def per_call(scores: dict[str, Score], batch: int, calls: int, rounds: int, gap_s: float) -> dict[str, float]:
    """Median over interleaved rounds, so that load on the machine hits every score alike."""
    states = np.random.default_rng(0).standard_normal((batch, 18)) * 2.0
    for score in scores.values():
        call_microseconds(score, states, 200, 0.0)  # warm-up (and the worker's start)
    rows: dict[str, list[float]] = {name: [] for name in scores}
    for _ in range(rounds):
        for name, score in scores.items():
            rows[name].append(call_microseconds(score, states, calls, gap_s))
    return {name: float(np.median(values)) for name, values in rows.items()}


def fog_model(score: Score | None) -> FoG:
    env = FoGWrapper(gym.make(HALFCHEETAH_ID), skill_dim=4, score=score)
    return FoG("MlpPolicy", env, policy_kwargs={"net_arch": [256, 256]}, phi_net_arch=(256, 256), learning_starts=EPOCH_STEPS,
               buffer_size=50_000, device="cpu", seed=0)  # fmt: skip


def fog_epochs(scores: dict[str, Score | None], repeats: int) -> dict[str, dict[str, float]]:
    models = {name: fog_model(score) for name, score in scores.items()}
    for model in models.values():  # the random-action epoch, then the first training epoch
        model.learn(2 * EPOCH_STEPS)
    seconds: dict[str, list[float]] = {name: [] for name in models}
    for _ in range(repeats):
        for name, model in models.items():
            start = time.perf_counter()
            model.learn(EPOCH_STEPS, reset_num_timesteps=False)
            seconds[name].append(time.perf_counter() - start)
    return {name: {"epoch_s": float(np.median(values)), "step_us": float(np.median(values)) / EPOCH_STEPS * 1e6,
                   "all_epochs_s": values} for name, values in seconds.items()}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--calls", type=int, default=3000, help="score calls per timed round")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--repeats", type=int, default=3, help="timed FoG epochs per score")
    args = parser.parse_args()
    th.set_num_threads(1)
    import sb3_fog.envs  # noqa: F401  (registers the ids)

    worker = SandboxedScore(SOURCE, alpha=0.0, name="front_tip_upright")
    in_process = StateScore(front_tip_upright, alpha=0.0)
    sandbox = worker.start()
    load_before = os.getloadavg()
    scores: dict[str, Score] = {"worker": worker, "in_process": in_process}
    calls = {str(batch): per_call(scores, batch, args.calls, args.rounds, 0.0) for batch in (1, 8)}
    # 1 ms of other work before each call: about a FoG step's time between two scores
    cold = {str(batch): per_call(scores, batch, args.calls // 4, args.rounds, 1e-3) for batch in (1, 8)}
    print(json.dumps({"per_call_us": calls, "per_call_us_after_1ms_of_work": cold}), flush=True)
    fog = fog_epochs({"no_score": None, "in_process": in_process, "worker": worker}, args.repeats)
    print(json.dumps({"fog": fog}), flush=True)
    step_us = fog["no_score"]["step_us"]
    shares = {
        # FoGWrapper, score_every=1: one call of batch 1 per env step
        "batch_1_per_step_back_to_back": calls["1"]["worker"] / step_us,
        "batch_1_per_step_after_1ms_of_work": cold["1"]["worker"] / step_us,
        "batch_1_per_step_after_1ms_of_work_score_every_2": cold["1"]["worker"] / (2 * step_us),
        # VecStateScoring over 8 envs: one call of batch 8 per 8 env steps
        "batch_8_per_8_steps_after_1ms_of_work": cold["8"]["worker"] / (8 * step_us),
        # the whole FoG epoch (score_every=1), the worker against the same function in process
        "end_to_end_epoch_worker_over_in_process": fog["worker"]["epoch_s"] / fog["in_process"]["epoch_s"] - 1.0,
    }
    report = {
        "command": f"python benchmarks/llm_score_worker.py --calls {args.calls} --rounds {args.rounds} --repeats {args.repeats}",
        "cpu": cpu_model(),
        "cores": os.cpu_count(),
        "load_average_1_5_15_before": list(load_before),
        "load_average_1_5_15_after": list(os.getloadavg()),
        "torch_threads": 1,
        "date": time.strftime("%Y-%m-%d"),
        "function": SOURCE,
        "state_dim": 18,
        "sandbox_layers": sandbox.applied,
        "per_call_us_back_to_back": calls,
        "per_call_us_after_1ms_of_work": cold,
        "fog_epoch": {"env_steps": EPOCH_STEPS, "gradient_steps": GRADIENT_STEPS, "networks": "2 x 256", **fog},
        "worker_share_of_a_fog_step": shares,
        "target_share": 0.05,
        "meets_target": {key: value < 0.05 for key, value in shares.items()},
    }
    worker.close()
    RESULTS.parent.mkdir(exist_ok=True)
    RESULTS.write_text(json.dumps(report, indent=2) + "\n")
    print(json.dumps({"worker_share_of_a_fog_step": shares, "cpu": report["cpu"]}, indent=2))


if __name__ == "__main__":
    main()
