"""Frames per second of the pixel envs, side by side: policy steps per second including rendering.

For each ``sb3_fog/Pixel*`` env, Franka Kitchen's included (made with ``gym.make``, random actions) it times, in turn, chunks of
``--steps`` calls of

- ``step``: a full env step: ``action_repeat`` (2) base-env steps, the kinematics refresh, one 64x64
  frame and the frame stack. This is the number that matters for training;
- ``render``: one frame alone (``render_frame``);
- ``physics``: the same ``action_repeat`` base-env steps without any rendering,

for ``--repeats`` rounds (env after env inside each round, so that machine noise hits all alike) and
reports the median chunk. Writes ``benchmarks/results/pixel_envs.json`` and prints a markdown table.

    MUJOCO_GL=egl python benchmarks/pixel_envs.py --steps 300 --repeats 3
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before anything imports mujoco

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402
from pathlib import Path  # noqa: E402

import gymnasium as gym  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import torch as th  # noqa: E402
from common import cpu_model  # noqa: E402

from sb3_fog.envs.kitchen import PIXEL_KITCHEN_ID, register_kitchen_envs  # noqa: E402
from sb3_fog.envs.pixel import (  # noqa: E402
    PIXEL_CHEETAH_ID,
    PIXEL_HUMANOID_ID,
    PIXEL_PUPPET_ID,
    PIXEL_QUADRUPED_ID,
    register_pixel_envs,
)

RESULTS = Path(__file__).parent / "results" / "pixel_envs.json"
ENV_IDS = (PIXEL_CHEETAH_ID, PIXEL_QUADRUPED_ID, PIXEL_HUMANOID_ID, PIXEL_PUPPET_ID, PIXEL_KITCHEN_ID)
MEASURES = ("step", "render", "physics")


class Runner:
    """One env with pre-drawn random actions; times chunks of steps, renders or physics steps."""

    def __init__(self, env_id: str, seed: int) -> None:
        self.env = gym.make(env_id)
        self.pixel_env = self.env.unwrapped
        self.env.reset(seed=seed)
        self.env.action_space.seed(seed)
        self._actions = [self.env.action_space.sample() for _ in range(1000)]
        self._next = 0

    def _action(self) -> np.ndarray:
        self._next = (self._next + 1) % len(self._actions)
        return self._actions[self._next]

    def _step(self) -> float:
        action = self._action()
        start = time.perf_counter()
        _, _, terminated, truncated, _ = self.env.step(action)
        elapsed = time.perf_counter() - start
        if terminated or truncated:  # resets are rare (every 200 or 400 steps) and not timed
            self.env.reset()
        return elapsed

    def _render(self) -> float:
        start = time.perf_counter()
        self.pixel_env.render_frame()
        return time.perf_counter() - start

    def _physics(self) -> float:
        action, base = self._action(), self.pixel_env.base
        start = time.perf_counter()
        for _ in range(self.pixel_env.action_repeat):
            base.step(action)
        return time.perf_counter() - start

    def per_second(self, measure: str, n: int) -> float:
        """Calls of ``measure`` per second over a chunk of ``n`` calls."""
        timed: Callable[[], float] = {"step": self._step, "render": self._render, "physics": self._physics}[measure]
        return n / sum(timed() for _ in range(n))


def markdown_table(results: dict[str, dict[str, float]]) -> str:
    lines = [
        "| env | policy steps/s (step + render) | frames/s (render only) | policy steps/s (physics only) |",
        "|---|---:|---:|---:|",
    ]
    for env_id, fps in results.items():
        lines.append(f"| `{env_id}` | {fps['step']:.0f} | {fps['render']:.0f} | {fps['physics']:.0f} |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=300, help="calls per timed chunk")
    parser.add_argument("--repeats", type=int, default=3, help="rounds over all envs")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=RESULTS, help="the results file")
    args = parser.parse_args()
    th.set_num_threads(1)
    register_pixel_envs()
    register_kitchen_envs()
    runners = {env_id: Runner(env_id, args.seed) for env_id in ENV_IDS}
    for runner in runners.values():  # warm-up: first frames, caches
        runner.per_second("step", 20)
    chunks: dict[str, dict[str, list[float]]] = {env_id: {m: [] for m in MEASURES} for env_id in ENV_IDS}
    for _ in range(args.repeats):
        for env_id, runner in runners.items():
            for measure in MEASURES:
                chunks[env_id][measure].append(runner.per_second(measure, args.steps))
    results = {env_id: {m: float(np.median(values)) for m, values in per_env.items()} for env_id, per_env in chunks.items()}
    for runner in runners.values():
        runner.env.close()

    record = {
        "what": "policy steps/s of gym.make(id).step with random actions (action repeat 2, one 64x64 frame per step)",
        "command": f"MUJOCO_GL={os.environ['MUJOCO_GL']} python benchmarks/pixel_envs.py --steps {args.steps} "
        f"--repeats {args.repeats}",
        "mujoco_gl": os.environ["MUJOCO_GL"],
        "versions": {"mujoco": mujoco.__version__, "gymnasium": gym.__version__},
        "machine": {"platform": platform.platform(), "processor": platform.processor(), "cpu": cpu_model(),
                    "cpus": os.cpu_count()},
        "steps_per_second": results,
        "all_chunks": chunks,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(record, indent=2) + "\n")
    print(markdown_table(results))
    print(f"\nwritten to {args.out}")


if __name__ == "__main__":
    main()
