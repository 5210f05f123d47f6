"""Per-epoch wall and CPU time of sb3_fog's METRA (or FoG) on HalfCheetah at METRA's schedule.

One epoch = one collection of 8 trajectories x 200 steps (``--n-envs 8``: the 8 stepped together,
as the configs run; ``--n-envs 1``: one after the other) and one training of 50 gradient steps,
batch 256; gradient steps start once 10,000 transitions are stored, as METRA's
``sac_min_buffer_size``. 16-D continuous skills, states normalised with the preset statistics,
networks ``--width`` x 2 for actor, critics and phi, one torch thread. Each epoch is one JSON line
(``collect_s``, ``train_s`` wall; ``*_cpu_s`` CPU time of this process; the load average), then a
summary line. ``--profile a:b`` writes cProfile statistics of collection and training in epochs
a..b-1 beside the output.

    python benchmarks/metra_epoch_timing.py --width 256 --epochs 20 --out timing.jsonl
"""

from __future__ import annotations

import argparse
import cProfile
import json
import os
import time
from pathlib import Path
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")

import torch as th  # noqa: E402
from common import EPISODE, TRAJECTORIES, build_timing_model, load_average  # noqa: E402


class EpochTimer:
    """Wraps a model's ``collect_rollouts`` and ``train`` (measurement only) and writes one line per epoch."""

    def __init__(self, model: Any, out: Any, profile: tuple[int, int] | None, profile_prefix: Path) -> None:
        self.model, self.out, self.profile, self.prefix = model, out, profile, profile_prefix
        self.epoch = 0
        self.record: dict[str, Any] = {}
        self.profilers = {"collect": cProfile.Profile(), "train": cProfile.Profile()}
        self._collect, self._train = model.collect_rollouts, model.train
        model.collect_rollouts, model.train = self.collect_rollouts, self.train

    def _timed(self, key: str, function: Any, *args: Any, **kwargs: Any) -> Any:
        profiling = self.profile is not None and self.profile[0] <= self.epoch < self.profile[1]
        if profiling:
            self.profilers[key].enable()
        wall, cpu = time.perf_counter(), time.process_time()
        result = function(*args, **kwargs)
        self.record[f"{key}_s"] = time.perf_counter() - wall
        self.record[f"{key}_cpu_s"] = time.process_time() - cpu
        if profiling:
            self.profilers[key].disable()
        return result

    def collect_rollouts(self, *args: Any, **kwargs: Any) -> Any:
        if self.record:  # the previous epoch had no training (warm-up)
            self.flush()
        return self._timed("collect", self._collect, *args, **kwargs)

    def train(self, *args: Any, **kwargs: Any) -> Any:
        result = self._timed("train", self._train, *args, **kwargs)
        self.flush()
        return result

    def flush(self) -> None:
        record = {"epoch": self.epoch, **self.record, "n_transitions": int(self.model.replay_buffer.size() * self.model.n_envs),
                  "loadavg": load_average()}
        self.out.write(json.dumps(record) + "\n")
        self.out.flush()
        if self.profile is not None and self.epoch == self.profile[1] - 1:
            for key, profiler in self.profilers.items():
                profiler.dump_stats(f"{self.prefix}_{key}.pstats")
        self.epoch += 1
        self.record = {}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--method", choices=["metra", "fog"], default="metra")
    parser.add_argument("--width", type=int, default=256)
    parser.add_argument("--n-envs", type=int, default=8, choices=[1, 2, 4, 8])
    parser.add_argument("--epochs", type=int, default=20)
    parser.add_argument("--learning-starts", type=int, default=10_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--profile", default=None, help="a:b: cProfile collection and training in epochs a..b-1")
    parser.add_argument("--bf16", action="store_true", help="policy_kwargs={'bf16_matmuls': True} (needs bf16 instructions)")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    th.set_num_threads(1)
    model = build_timing_model(args.method, args.width, args.n_envs, args.seed, args.learning_starts, bf16=args.bf16)
    profile = tuple(int(part) for part in args.profile.split(":")) if args.profile else None
    with open(args.out, "w") as out:
        timer = EpochTimer(model, out, profile, args.out.with_suffix(""))  # type: ignore[arg-type]
        model.learn(args.epochs * EPISODE * TRAJECTORIES)
        if timer.record:
            timer.flush()
        summary = {"lambda": model.phi.lambda_value, "ent_coef": float(th.exp(model.log_ent_coef.detach())),
                   "n_updates": model._n_updates}
        out.write(json.dumps({"summary": summary}) + "\n")
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
