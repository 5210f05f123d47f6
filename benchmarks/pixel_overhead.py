"""Pixel METRA's epoch, and FoG's CLIP overhead over it at score strides N = 1, 10, 20.

One METRA epoch on pixels = collecting 8 trajectories of 200 steps (8 envs in a DummyVecEnv, the
policy's CNN choosing actions) + 200 gradient steps (batch 256; METRA's CNN in the actor, each Q
and phi). FoG's epoch is the same plus the score: here CLIP ViT-B-32 (random weights time the same
as real ones) on every N-th frame of every env, batched across the 8 envs by ``VecStateScoring``.
FoG's gradient steps cost what METRA's do (the score is a stored number), so the two epochs share
the measured gradient-step time and differ by the measured collection times. All measured in one
run. Writes ``benchmarks/results/pixel_overhead.json``.

    python benchmarks/pixel_overhead.py --env sb3_fog/PixelCheetah-v0 --threads 2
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
from stable_baselines3.common.vec_env import DummyVecEnv

from sb3_fog import METRA, FoGWrapper
from sb3_fog.scores import CLIPScore
from sb3_fog.wrappers import VecStateScoring

RESULTS = Path(__file__).parent / "results" / "pixel_overhead.json"
INTENTION = ("The underneath plane is Green-Blue", "The underneath plane is Yellow-Orange")


def make_model(env_id: str, n_envs: int, buffer_size: int, score: CLIPScore | None = None, every: int = 1) -> METRA:
    venv = DummyVecEnv([lambda: FoGWrapper(gym.make(env_id), skill_dim=4, train_phi=False)] * n_envs)
    if score is not None:
        venv = VecStateScoring(venv, score, score_every=every)
    # gradient_steps=0: learn() only collects, with the policy (learning_starts=0). SB3 counts
    # train_freq in steps per env with several envs: 8 envs x 1 step.
    return METRA("MultiInputPolicy", venv, learning_starts=0, gradient_steps=0, train_freq=(1, "step"),
                 buffer_size=buffer_size, batch_size=256, device="cpu", seed=0)


def collection_seconds(model: METRA, steps: int) -> float:
    start = time.perf_counter()
    model.learn(steps, reset_num_timesteps=False)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="sb3_fog/PixelCheetah-v0")
    parser.add_argument("--clip-model", default="ViT-B-32")
    parser.add_argument("--precision", default="bf16")
    parser.add_argument("--strides", type=int, nargs="+", default=[1, 10, 20])
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--grad-steps", type=int, default=4, help="gradient steps timed (an epoch has 200)")
    args = parser.parse_args()
    th.set_num_threads(args.threads)
    import sb3_fog.envs  # noqa: F401  (registers the ids)

    n_envs, length = 8, gym.make(args.env).spec.max_episode_steps
    epoch_steps = n_envs * length
    metra = make_model(args.env, n_envs, buffer_size=2 * epoch_steps)
    metra.learn(n_envs)  # warm-up
    metra_collect = collection_seconds(metra, epoch_steps)
    start = time.perf_counter()
    metra.train(gradient_steps=args.grad_steps, batch_size=256)
    grad_step = (time.perf_counter() - start) / args.grad_steps
    metra_epoch = metra_collect + 200 * grad_step
    row = {"metra_collect_s": metra_collect, "grad_step_s": grad_step, "metra_epoch_s": metra_epoch}
    print(json.dumps(row), flush=True)

    score = CLIPScore(INTENTION, model_name=args.clip_model, pretrained=None, precision=args.precision, batch_size=64)
    fog = {}
    for every in args.strides:
        model = make_model(args.env, n_envs, buffer_size=2 * epoch_steps, score=score, every=every)
        model.learn(n_envs)
        collect = collection_seconds(model, epoch_steps)
        epoch = collect + 200 * grad_step
        fog[str(every)] = {"collect_s": collect, "epoch_s": epoch, "fog_over_metra": epoch / metra_epoch,
                           "scored_frames_per_epoch": int(np.ceil(length / every)) * n_envs}
        print(json.dumps({"N": every, **fog[str(every)]}), flush=True)

    RESULTS.parent.mkdir(exist_ok=True)
    RESULTS.write_text(json.dumps({
        "command": f"python benchmarks/pixel_overhead.py --env {args.env} --clip-model {args.clip_model} "
                   f"--precision {args.precision} --strides {' '.join(map(str, args.strides))} --threads {args.threads} "
                   f"--grad-steps {args.grad_steps}",
        "machine": f"{platform.processor() or platform.machine()}, cpu, {args.threads} torch threads",
        "date": time.strftime("%Y-%m-%d"),
        "metra": row,
        "fog": fog,
    }, indent=2))
    print(f"\nMETRA epoch: {metra_collect:.1f} s collection + 200 x {grad_step:.2f} s gradient steps = {metra_epoch:.0f} s")
    print("| N | FoG collection (s) | FoG epoch (s) | FoG / METRA |")
    print("|---|---|---|---|")
    for every, result in fog.items():
        print(f"| {every} | {result['collect_s']:.1f} | {result['epoch_s']:.0f} | {result['fog_over_metra']:.3f} |")


if __name__ == "__main__":
    main()
