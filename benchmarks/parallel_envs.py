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

import torch as th
from common import (
    EPOCH,
    RESULTS,
    TRAJECTORIES,
    build_halfcheetah,
    learn_chunk,
    machine,
    median_rates,
    timed_chunks,
    write_json,
)

from sb3_fog.scores import halfcheetah_not_flipped

RESULT_FILE = RESULTS / "parallel_envs.json"


def build(method: str, n_envs: int, width: int, seed: int):
    """METRA or FoG (the "not flipped" score), 4-D skills, ``n_envs`` envs in a DummyVecEnv (1 too)."""
    score = halfcheetah_not_flipped(alpha=0.0) if method == "fog" else None
    return build_halfcheetah(method, width, n_envs=n_envs, vectorize=True, vec_seed=seed, skill_dim=4, score=score,
                             intrinsic_reward=False, seed=seed)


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
        chunks = timed_chunks({name: learn_chunk(model, args.epochs * EPOCH) for name, model in models.items()}, args.repeats)
        fps = median_rates(chunks)
        speedup = {method: fps[f"{method}-{TRAJECTORIES}envs"] / fps[f"{method}-1envs"] for method in ("metra", "fog")}
        results[str(width)] = {"steps_per_second": fps, "speedup_8_over_1": speedup, "all_chunks": chunks}
        print(json.dumps({"width": width, **results[str(width)]}), flush=True)
    host = machine(args.threads)
    write_json(RESULT_FILE, {
        "command": f"python benchmarks/parallel_envs.py --width {' '.join(map(str, args.width))} "
        f"--epochs {args.epochs} --repeats {args.repeats} --threads {args.threads}",
        "machine": f"{host['cpu']}, {args.threads} torch thread(s)",
        "host": host,
        "date": host["date"],
        "results": results,
    })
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
