"""The confined worker's cost per training step, beside in-process scoring and a FoG step on HalfCheetah.

An LLM-written score runs in a confined worker process (``sb3_fog.llm.SandboxedScore``): every
``score_batch`` is one round trip through a pipe. Measured side by side in one run:

1. the time of one ``score(states)`` call through the worker, for batches of 1 (``FoGWrapper``
   scores each env's state as it is reached) and 8 (``VecStateScoring`` over 8 envs), beside the
   same function called in this process (``StateScore``); HalfCheetah-shaped 18-D states, the
   paper's function ``abs(state[2]) <= 1.57`` (flags) and a graded one (a float per state);
2. a FoG epoch on state HalfCheetah as the cpu profile of ``configs/halfcheetah_noflip.yaml`` runs
   it: 8 envs x 200 steps = 1,600 env steps, then 50 gradient steps, 2 x 256 networks, one torch
   thread, the score on every 2nd state (``score_every: 2``); with the score inside each env
   (``FoGWrapper``, a batch of 1 per scored state) and over the 8 envs at once (``VecStateScoring``,
   ``env.vec_scoring: true``). No score, the in-process score and the worker score are timed in
   turn (interleaved, after a warm-up), each configuration on its own models.

Target: an epoch with the worker at most 5% longer than with the same function in process. Writes
``benchmarks/results/llm_score_worker.json``.

    python benchmarks/llm_score_worker.py --calls 3000 --rounds 5 --repeats 5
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
from common import cpu_model
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv

from sb3_fog import FoG, FoGWrapper
from sb3_fog.envs import HALFCHEETAH_ID
from sb3_fog.llm import SandboxedScore
from sb3_fog.scores import Score, StateScore
from sb3_fog.wrappers import VecStateScoring

RESULTS = Path(__file__).parent / "results" / "llm_score_worker.json"
SOURCE = "def score(state):\n    return abs(state[2]) <= 1.57\n"
#: a graded score (a float per state), whose values the worker reads by another path than flags
GRADED = "import numpy as np\n\ndef score(state):\n    return float(np.clip(0.5 + 0.5 * np.cos(state[2]), 0.0, 1.0))\n"
N_ENVS, EPISODE, GRADIENT_STEPS, SCORE_EVERY = 8, 200, 50, 2
EPOCH_STEPS = N_ENVS * EPISODE


def front_tip_upright(state: np.ndarray) -> bool:
    """The same function as ``SOURCE``, for the in-process score."""
    return abs(state[2]) <= 1.57


def graded_upright(state: np.ndarray) -> float:
    """The same function as ``GRADED``, for the in-process score."""
    return float(np.clip(0.5 + 0.5 * np.cos(state[2]), 0.0, 1.0))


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


def fog_model(score: Score | None, vec_scoring: bool) -> FoG:
    """FoG as the cpu profile trains it (``train_freq=(200, "step")`` over 8 envs), the score per env or batched."""

    def make() -> gym.Env:
        inner = None if vec_scoring else score
        return FoGWrapper(gym.make(HALFCHEETAH_ID), skill_dim=4, score=inner, score_every=SCORE_EVERY, intrinsic_reward=False)

    venv: VecEnv = make_vec_env(make, n_envs=N_ENVS, seed=0, vec_env_cls=DummyVecEnv)
    if vec_scoring and score is not None:
        venv = VecStateScoring(venv, score, score_every=SCORE_EVERY)
    return FoG("MlpPolicy", venv, policy_kwargs={"net_arch": [256, 256]}, phi_net_arch=(256, 256),
               learning_starts=EPOCH_STEPS, train_freq=(EPISODE, "step"), gradient_steps=GRADIENT_STEPS,
               buffer_size=50_000, device="cpu", seed=0)  # fmt: skip


def fog_epochs(scores: dict[str, Score | None], repeats: int, vec_scoring: bool) -> dict[str, dict[str, float]]:
    models = {name: fog_model(score, vec_scoring) for name, score in scores.items()}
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
    graded = SandboxedScore(GRADED, name="graded_upright")
    scores: dict[str, Score] = {"worker": worker, "in_process": in_process,
                                "worker_graded": graded, "in_process_graded": StateScore(graded_upright)}  # fmt: skip
    calls = {str(batch): per_call(scores, batch, args.calls, args.rounds, 0.0) for batch in (1, 8)}
    # 1 ms of other work before each call: about a FoG env step's time between two scores
    cold = {str(batch): per_call(scores, batch, args.calls // 4, args.rounds, 1e-3) for batch in (1, 8)}
    print(json.dumps({"per_call_us": calls, "per_call_us_after_1ms_of_work": cold}), flush=True)
    trio = {"no_score": None, "in_process": in_process, "worker": worker}
    fog = {mode: fog_epochs(trio, args.repeats, mode == "vec_scoring") for mode in ("per_env", "vec_scoring")}
    print(json.dumps({"fog": fog}), flush=True)
    # the whole FoG epoch, the worker against the same function in process (the target), per mode
    shares = {f"epoch_{mode}_worker_over_in_process": times["worker"]["epoch_s"] / times["in_process"]["epoch_s"] - 1.0
              for mode, times in fog.items()}  # fmt: skip
    shares.update({f"epoch_{mode}_in_process_over_no_score": times["in_process"]["epoch_s"] / times["no_score"]["epoch_s"] - 1.0
                   for mode, times in fog.items()})  # fmt: skip
    report = {
        "command": f"python benchmarks/llm_score_worker.py --calls {args.calls} --rounds {args.rounds} --repeats {args.repeats}",
        "cpu": cpu_model(),
        "cores": os.cpu_count(),
        "load_average_1_5_15_before": list(load_before),
        "load_average_1_5_15_after": list(os.getloadavg()),
        "torch_threads": 1,
        "date": time.strftime("%Y-%m-%d"),
        "function": SOURCE,
        "graded_function": GRADED,
        "state_dim": 18,
        "sandbox_layers": sandbox.applied,
        "per_call_us_back_to_back": calls,
        "per_call_us_after_1ms_of_work": cold,
        "fog_epoch": {"env_steps": EPOCH_STEPS, "n_envs": N_ENVS, "score_every": SCORE_EVERY,
                      "gradient_steps": GRADIENT_STEPS, "networks": "2 x 256", **fog},  # fmt: skip
        "epoch_overheads": shares,
        "target": "an epoch with the worker at most 5% longer than with the same function in process",
        "meets_target": {key: value <= 0.05 for key, value in shares.items() if key.endswith("worker_over_in_process")},
    }
    worker.close()
    graded.close()
    RESULTS.parent.mkdir(exist_ok=True)
    RESULTS.write_text(json.dumps(report, indent=2) + "\n")
    print(json.dumps({"epoch_overheads": shares, "cpu": report["cpu"]}, indent=2))


if __name__ == "__main__":
    main()
