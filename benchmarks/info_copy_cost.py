"""How much of a METRA epoch goes to SB3's deep copies (DummyVecEnv's infos and observations, the stored next states)?

An earlier profile put DummyVecEnv's ``deepcopy`` of the step infos at ~6% of a 2 x 256 epoch, so a
VecEnv that copies less was a candidate speed-up. This measures it without a profiler (cProfile
inflates many small Python calls): the ``deepcopy`` names that SB3's ``dummy_vec_env`` and
``off_policy_algorithm`` modules call are wrapped in a timer, and the time inside them is set beside
the wall time of the same epochs. The model is ``metra_epoch_timing.py``'s (HalfCheetah, 8 envs stepped
together, METRA's schedule, one torch thread).

    python benchmarks/info_copy_cost.py --width 256 --epochs 12 --out benchmarks/results/info_copy_cost.json
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import time
from pathlib import Path
from typing import Any

import stable_baselines3.common.off_policy_algorithm as off_policy_module
import stable_baselines3.common.vec_env.dummy_vec_env as dummy_vec_env_module
import torch as th
from machine import cpu_model
from metra_epoch_timing import EPISODE, TRAJECTORIES, build


class TimedDeepcopy:
    """``copy.deepcopy`` that adds up the wall time spent in it (measurement only)."""

    def __init__(self) -> None:
        self.seconds, self.calls = 0.0, 0

    def __call__(self, value: Any, *args: Any) -> Any:
        started = time.perf_counter()
        result = copy.deepcopy(value, *args)
        self.seconds += time.perf_counter() - started
        self.calls += 1
        return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--width", type=int, default=256)
    parser.add_argument("--epochs", type=int, default=12, help="timed epochs, after the warm-up")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    th.set_num_threads(1)
    warm_up_epochs = 7  # 10,000 transitions (METRA's warm-up) and a first training
    model = build("metra", args.width, n_envs=8, seed=0, learning_starts=10_000)
    model.learn(warm_up_epochs * EPISODE * TRAJECTORIES)

    timers = {"dummy_vec_env (infos, observations)": TimedDeepcopy(), "off_policy_algorithm (next states)": TimedDeepcopy()}
    dummy_vec_env_module.deepcopy = timers["dummy_vec_env (infos, observations)"]  # type: ignore[attr-defined]
    off_policy_module.deepcopy = timers["off_policy_algorithm (next states)"]  # type: ignore[attr-defined]
    load_start = os.getloadavg()[0]
    started = time.perf_counter()
    model.learn(args.epochs * EPISODE * TRAJECTORIES, reset_num_timesteps=False)
    wall = time.perf_counter() - started
    record = {
        "cpu": cpu_model(), "width": args.width, "epochs_timed": args.epochs, "load_average": [load_start, os.getloadavg()[0]],
        "epoch_wall_s": wall / args.epochs,
        "deepcopy": {name: {"calls": t.calls, "seconds_per_epoch": t.seconds / args.epochs, "share_of_epoch": t.seconds / wall}
                     for name, t in timers.items()},
    }
    record["deepcopy_share_of_epoch"] = sum(t.seconds for t in timers.values()) / wall
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(record, indent=1))
    print(json.dumps(record, indent=1))


if __name__ == "__main__":
    main()
