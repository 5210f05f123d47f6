"""CLIP scoring speed on this machine: images per second, batched vs one by one, fp32 vs bf16.

Random weights (``pretrained=None``) time the same as real ones: the same architecture does the
same arithmetic. 64x64 frames (the pixel envs' size) are resized to the model's 224x224 inside
:class:`sb3_fog.scores.CLIPScore`. Writes ``benchmarks/results/clip_scoring.json``.

    python benchmarks/clip_scoring.py --model ViT-B-32 --threads 2
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import torch as th
from common import cpu_model, write_json

from sb3_fog.scores import CLIPScore

RESULTS = Path(__file__).parent / "results" / "clip_scoring.json"
INTENTION = ("The simulated two-leg robot stands normally", "The simulated two-leg robot flips over")


def images_per_second(score: CLIPScore, frames: np.ndarray, batch: int) -> float:
    score.batch_size = batch
    score(frames[:batch])  # warm-up (and the text embeddings, computed once)
    start = time.perf_counter()
    if batch == 1:
        for frame in frames:
            score(frame[None])
    else:
        score(frames)
    return len(frames) / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--model", default="ViT-B-32")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--frames", type=int, default=64, help="frames per measurement")
    parser.add_argument("--precisions", nargs="+", default=["fp32", "bf16"])
    args = parser.parse_args()
    th.set_num_threads(args.threads)
    frames = np.random.default_rng(0).integers(0, 256, size=(args.frames, 64, 64, 3), dtype=np.uint8)
    results = {}
    for precision in args.precisions:
        score = CLIPScore(INTENTION, model_name=args.model, pretrained=None, device=args.device, precision=precision)
        one = images_per_second(score, frames[: max(8, args.frames // 4)], batch=1)
        batched = images_per_second(score, frames, batch=args.frames)
        results[precision] = {"one_by_one": one, "batched": batched, "speed_up": batched / one}
        print(json.dumps({"precision": precision, **results[precision]}), flush=True)
    write_json(RESULTS, {
        "command": f"python benchmarks/clip_scoring.py --model {args.model} --device {args.device} "
                   f"--threads {args.threads} --frames {args.frames}",
        "machine": f"{cpu_model()}, {args.device}, {args.threads} torch threads",
        "date": time.strftime("%Y-%m-%d"),
        "model": args.model,
        "results": results,
    })
    print(f"\n| {args.model} ({args.device}) | one by one (img/s) | batch of {args.frames} (img/s) | speed-up |")
    print("|---|---|---|---|")
    for precision, result in results.items():
        print(f"| {precision} | {result['one_by_one']:.1f} | {result['batched']:.1f} | {result['speed_up']:.1f}x |")


if __name__ == "__main__":
    main()
