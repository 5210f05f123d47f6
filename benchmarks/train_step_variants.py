"""Milliseconds per gradient step of METRA's training variants, measured in one process, side by side.

Builds one METRA model per variant on HalfCheetah (8 envs, 16-D skills, preset normalisation, the
given width for actor, critics and phi), fills each buffer with 11,200 transitions of its initial
policy, then times ``train(chunk)`` for every variant in turn, ``--rounds`` times, so that the
machine's drift hits all alike. Variants: ``fp32`` (the default) and ``bf16``
(``policy_kwargs={"bf16_matmuls": True}``, needs bf16 instructions). Writes
``benchmarks/results/train_step_variants.json`` with the CPU model line and the load average.

    python benchmarks/train_step_variants.py --width 1024 --rounds 4 --chunk 10
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402
import torch as th  # noqa: E402
from stable_baselines3.common.env_util import make_vec_env  # noqa: E402
from stable_baselines3.common.logger import configure  # noqa: E402

from sb3_fog import METRA, FoGWrapper  # noqa: E402
from sb3_fog.envs import HALFCHEETAH_ID  # noqa: E402
from sb3_fog.metra.policies import cpu_has_bf16  # noqa: E402

RESULTS = Path(__file__).parent / "results" / "train_step_variants.json"
VARIANTS = {"fp32": {}, "bf16": {"bf16_matmuls": True}}


def build(width: int, policy_extra: dict, seed: int) -> METRA:
    env = make_vec_env(lambda: FoGWrapper(gym.make(HALFCHEETAH_ID), skill_dim=16, state_normalization="preset"), n_envs=8)
    model = METRA("MlpPolicy", env, policy_kwargs={"net_arch": [width, width], **policy_extra}, phi_net_arch=(width, width),
                  learning_starts=10_000, train_freq=(200, "step"), gradient_steps=0, seed=seed, device="cpu")
    model.learn(11_200)  # collection only (gradient_steps=0): a buffer to sample from
    model.set_logger(configure(None, []))
    return model


def cpu_model() -> str:
    with open("/proc/cpuinfo") as cpuinfo:
        return next((line.split(":", 1)[1].strip() for line in cpuinfo if line.startswith("model name")), "unknown")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--width", type=int, default=1024)
    parser.add_argument("--rounds", type=int, default=4)
    parser.add_argument("--chunk", type=int, default=10, help="gradient steps per timed chunk")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args()
    th.set_num_threads(1)
    variants = {name: extra for name, extra in VARIANTS.items() if name != "bf16" or cpu_has_bf16() or th.cuda.is_available()}
    models = {name: build(args.width, extra, args.seed) for name, extra in variants.items()}
    ms: dict[str, list[float]] = {name: [] for name in models}
    loads = []
    for _ in range(args.rounds):
        for name, model in models.items():
            start = time.perf_counter()
            model.train(args.chunk, 256)
            ms[name].append(1000 * (time.perf_counter() - start) / args.chunk)
            loads.append(os.getloadavg()[0])
    result = {"cpu": cpu_model(), "cpu_has_bf16": cpu_has_bf16(), "width": args.width, "chunk": args.chunk,
              "ms_per_gradient_step": ms, "loadavg": [min(loads), max(loads)],
              "skipped": sorted(set(VARIANTS) - set(variants))}
    if "bf16" in ms:
        result["bf16_over_fp32"] = [b / a for a, b in zip(ms["fp32"], ms["bf16"])]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps(result))


if __name__ == "__main__":
    main()
