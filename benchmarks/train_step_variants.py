"""Milliseconds per gradient step of METRA's training variants, measured in one process, side by side.

Builds one METRA model per variant on HalfCheetah (8 envs, 16-D skills, preset normalisation, the
given width for actor, critics and phi), fills each buffer with 11,200 transitions of its initial
policy, then times ``train(chunk)`` for every variant in turn, ``--rounds`` times, so that the
machine's drift hits all alike. Variants: ``fp32`` (the default) and ``bf16``
(``policy_kwargs={"bf16_matmuls": True}``, needs bf16 instructions). Writes
``benchmarks/results/train_step_variants.json`` with the CPU model line and the load average.

``--pixels SIZE`` times pixel METRA instead: ``sb3_fog/PixelCheetah-v0`` with SIZE x SIZE frames
(3 stacked), 4-D skills, ``--cnn-channels`` in every network, batch 256, a buffer filled with 2,000
transitions; variants ``fp32``, ``bf16_cnns`` (``bf16_cnns=True``) and ``bf16_all`` (also the MLPs).
It writes ``train_step_variants_pixels<SIZE>.json``.

    python benchmarks/train_step_variants.py --width 1024 --rounds 4 --chunk 10
    python benchmarks/train_step_variants.py --pixels 32 --cnn-channels 16 32 64 --width 256 --rounds 4 --chunk 5
    python benchmarks/train_step_variants.py --pixels 64 --width 1024 --rounds 3 --chunk 2     # METRA's pixel networks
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
from machine import cpu_model  # noqa: E402
from stable_baselines3.common.env_util import make_vec_env  # noqa: E402
from stable_baselines3.common.logger import configure  # noqa: E402

from sb3_fog import METRA, FoGWrapper  # noqa: E402
from sb3_fog.envs import HALFCHEETAH_ID  # noqa: E402
from sb3_fog.metra.policies import bf16_available, cpu_has_bf16  # noqa: E402
from sb3_fog.networks import METRA_CNN_CHANNELS  # noqa: E402

RESULTS = Path(__file__).parent / "results" / "train_step_variants.json"
#: variant -> (METRA kwargs, policy kwargs); every variant but fp32 needs bf16 instructions
VARIANTS = {"fp32": ({}, {}), "bf16": ({}, {"bf16_matmuls": True})}
PIXEL_VARIANTS = {"fp32": ({}, {}), "bf16_cnns": ({"bf16_cnns": True}, {}), "bf16_all": ({"bf16_cnns": True}, {"bf16_matmuls": True})}


def build(width: int, variant: tuple[dict, dict], seed: int) -> METRA:
    algo_extra, policy_extra = variant
    env = make_vec_env(lambda: FoGWrapper(gym.make(HALFCHEETAH_ID), skill_dim=16, state_normalization="preset"), n_envs=8)
    model = METRA("MlpPolicy", env, policy_kwargs={"net_arch": [width, width], **policy_extra}, phi_net_arch=(width, width),
                  learning_starts=10_000, train_freq=(200, "step"), gradient_steps=0, seed=seed, device="cpu", **algo_extra)
    model.learn(11_200)  # collection only (gradient_steps=0): a buffer to sample from
    model.set_logger(configure(None, []))
    return model


def build_pixels(width: int, variant: tuple[dict, dict], seed: int, size: int, channels: tuple[int, ...]) -> METRA:
    algo_extra, policy_extra = variant
    env = make_vec_env(
        lambda: FoGWrapper(gym.make("sb3_fog/PixelCheetah-v0", width=size, height=size), skill_dim=4, phi_cnn_channels=(16,)),
        n_envs=8,
    )
    policy_kwargs = {"net_arch": [width, width], "features_extractor_kwargs": {"channels": channels}, **policy_extra}
    model = METRA("MultiInputPolicy", env, policy_kwargs=policy_kwargs, phi_net_arch=(width, width), phi_cnn_channels=channels,
                  buffer_size=10_000, learning_starts=1_600, train_freq=(200, "step"), gradient_steps=0, seed=seed,
                  device="cpu", **algo_extra)
    model.learn(2_000)
    model.set_logger(configure(None, []))
    return model



def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--width", type=int, default=1024)
    parser.add_argument("--rounds", type=int, default=4)
    parser.add_argument("--chunk", type=int, default=10, help="gradient steps per timed chunk")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--pixels", type=int, default=None, metavar="SIZE", help="pixel METRA on SIZE x SIZE frames")
    parser.add_argument("--cnn-channels", type=int, nargs="+", default=list(METRA_CNN_CHANNELS))
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    th.set_num_threads(1)
    table = VARIANTS if args.pixels is None else PIXEL_VARIANTS
    variants = {name: extra for name, extra in table.items() if name == "fp32" or bf16_available()}
    if args.pixels is None:
        models = {name: build(args.width, extra, args.seed) for name, extra in variants.items()}
        out = args.out or RESULTS
    else:
        channels = tuple(args.cnn_channels)
        models = {name: build_pixels(args.width, extra, args.seed, args.pixels, channels) for name, extra in variants.items()}
        out = args.out or RESULTS.with_name(f"train_step_variants_pixels{args.pixels}.json")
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
              "skipped": sorted(set(table) - set(variants))}
    if args.pixels is not None:
        result["pixels"] = {"size": args.pixels, "cnn_channels": list(args.cnn_channels), "batch_size": 256}
    for name in ms:
        if name != "fp32":
            result[f"{name}_over_fp32"] = [b / a for a, b in zip(ms["fp32"], ms[name])]
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps(result))


if __name__ == "__main__":
    main()
