"""Env steps per second of stock SB3 SAC, METRA and FoG on HalfCheetah at METRA's schedule.

All three use the same networks (``--width`` x 2 for actor, critics and phi), batch 256 and METRA's
schedule: 8 trajectories of 200 steps, then 50 gradient steps. SAC runs on the raw
``sb3_fog/HalfCheetah-v0``; METRA and FoG on it wrapped in ``FoGWrapper`` (4-D continuous skills),
FoG with the paper's "not flipped" state score. After a warm-up epoch, chunks of ``--epochs`` epochs
are timed in turn (SAC, METRA, FoG, SAC, ...) for ``--repeats`` rounds, so that machine noise hits all
three alike; the median chunk gives the steps per second. Writes ``benchmarks/results/throughput.json``.

    python benchmarks/throughput.py --width 1024 256 --epochs 2 --repeats 3
"""

from __future__ import annotations

import argparse
import json
import time

import gymnasium as gym
import torch as th
from common import EPOCH, RESULTS, build_halfcheetah, learn_chunk, machine, median_rates, timed_chunks, write_json

from sb3_fog import FoGWrapper
from sb3_fog.envs import HALFCHEETAH_ID
from sb3_fog.scores import halfcheetah_not_flipped

RESULT_FILE = RESULTS / "throughput.json"


def build(method: str, width: int, seed: int):
    """SAC on the raw env; METRA and FoG (the "not flipped" score) in FoGWrapper, 4-D skills, 1 env."""
    score = halfcheetah_not_flipped(alpha=0.0) if method == "fog" else None
    return build_halfcheetah(method, width, skill_dim=4, score=score, seed=seed)


def wrapper_step_microseconds(score: bool, steps: int = 20_000) -> float:
    """Time of one FoGWrapper step (intrinsic reward off, as under FoG/METRA), with or without the score."""
    env = FoGWrapper(gym.make(HALFCHEETAH_ID), skill_dim=4, score=halfcheetah_not_flipped() if score else None)
    env.set_intrinsic_reward(False)
    env.reset(seed=0)
    action = env.action_space.sample()
    start = time.perf_counter()
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    return (time.perf_counter() - start) / steps * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--width", type=int, nargs="+", default=[1024, 256])
    parser.add_argument("--epochs", type=int, default=2, help="epochs per timed chunk")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    th.set_num_threads(args.threads)
    methods = ("sac", "metra", "fog")
    results = {}
    for width in args.width:
        models = {method: build(method, width, seed=0) for method in methods}
        for model in models.values():  # warm-up: the random-action epoch and the first training
            model.learn(2 * EPOCH)
        chunks = timed_chunks({method: learn_chunk(model, args.epochs * EPOCH) for method, model in models.items()}, args.repeats)
        fps = median_rates(chunks)
        results[str(width)] = {
            "steps_per_second": fps,
            "all_chunks": chunks,
            "metra_over_sac": fps["metra"] / fps["sac"],
            "fog_over_metra": fps["fog"] / fps["metra"],
        }
        print(json.dumps({"width": width, **results[str(width)]}), flush=True)
    # The score's own cost, free of the gradient-step noise: interleaved, best of 3 each.
    step_us = {"no_score": [], "score": []}
    for _ in range(3):
        step_us["no_score"].append(wrapper_step_microseconds(score=False))
        step_us["score"].append(wrapper_step_microseconds(score=True))
    wrapper = {key: min(values) for key, values in step_us.items()}
    print(json.dumps({"wrapper_step_us": wrapper}), flush=True)
    host = machine(args.threads)
    write_json(RESULT_FILE, {
        "command": f"python benchmarks/throughput.py --width {' '.join(map(str, args.width))} "
        f"--epochs {args.epochs} --repeats {args.repeats} --threads {args.threads}",
        "machine": f"{host['cpu']}, {args.threads} torch thread(s)",
        "host": host,
        "date": host["date"],
        "results": results,
        "wrapper_step_microseconds": wrapper,
    })
    print("\n| networks | SAC steps/s | METRA steps/s | FoG steps/s | METRA / SAC | FoG / METRA |")
    print("|---|---|---|---|---|---|")
    for width, result in results.items():
        fps = result["steps_per_second"]
        print(
            f"| 2 x {width} | {fps['sac']:.0f} | {fps['metra']:.0f} | {fps['fog']:.0f} | "
            f"{result['metra_over_sac']:.2f} | {result['fog_over_metra']:.2f} |"
        )
    print(f"\nFoGWrapper step: {wrapper['no_score']:.1f} us without a score, {wrapper['score']:.1f} us with it")


if __name__ == "__main__":
    main()
