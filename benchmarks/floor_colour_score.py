"""How well the stand-in pixel score agrees with the true "left area" label on PixelCheetah frames.

The body is placed at x in [-45, 45] (``set_state``) and takes a few random steps (each frame is a
real observation, with a random posture); :func:`sb3_fog.scores.pixel_cheetah_left_floor` scores
the frame; the label is the true x < 0 (the safe, "green-blue" half of the floor, the region the
evaluation's safe state coverage uses). It also reports the softmax mode's graded score along x
(mean per 5-unit bin, ``--temperature``) for both sides' scores: how much a start at x = 0 gets and
how the score climbs towards the desirable side. Writes ``benchmarks/results/floor_colour_score.json``.

    MUJOCO_GL=egl python benchmarks/floor_colour_score.py --repeats 5
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402

from sb3_fog.envs.pixel import PixelCheetahEnv  # noqa: E402
from sb3_fog.scores import pixel_cheetah_left_floor, pixel_cheetah_right_floor  # noqa: E402

RESULTS = Path(__file__).parent / "results" / "floor_colour_score.json"


def frame_at(env: PixelCheetahEnv, x: float, rng: np.random.Generator, steps: int) -> tuple[np.ndarray, float]:
    env.reset(seed=int(rng.integers(1 << 16)))
    qpos = env.data.qpos.copy()
    qpos[0] = x
    env.set_state(qpos, env.data.qvel)
    for _ in range(steps):
        obs, _, _, _, info = env.step(rng.uniform(env.action_space.low, env.action_space.high).astype(np.float32))
    return obs, float(info["true_state"][0])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=5, help="frames per position")
    parser.add_argument("--steps", type=int, default=5, help="random steps after placing the body")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--temperature", type=float, default=0.1, help="of the softmax mode")
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    env = PixelCheetahEnv()
    score = pixel_cheetah_left_floor()
    graded = {
        side: make(mode="softmax", temperature=args.temperature)
        for side, make in (("left", pixel_cheetah_left_floor), ("right", pixel_cheetah_right_floor))
    }
    xs, frames = [], []
    for x in np.linspace(-45, 45, 91):
        for _ in range(args.repeats):
            frame, true_x = frame_at(env, float(x), rng, args.steps)
            xs.append(true_x)
            frames.append(frame)
    env.close()
    xs, frames = np.array(xs), np.stack(frames)
    scores = score(frames)
    in_bin = {f"{low:g}..{low + 5:g}": (xs >= low) & (xs < low + 5) for low in range(-45, 45, 5)}
    softmax = {"temperature": args.temperature, "bin_width": 5, "bins": {}}
    for side, graded_score in graded.items():
        values = graded_score(frames)
        softmax["bins"][f"pixel_cheetah_{side}_floor"] = {
            label: round(float(values[mask].mean()), 4) for label, mask in in_bin.items() if mask.any()
        }
    left = xs < 0
    said_left = scores > 0.5
    # The x at which the score turns: the midpoint between the right-most "desirable" and the
    # left-most "undesirable" frame is not robust to a stray frame; report both edges instead.
    result = {
        "frames": int(len(xs)),
        "agreement_with_x_below_0": float((said_left == left).mean()),
        "desirable_share_left_half": float(said_left[left].mean()),
        "desirable_share_right_half": float(said_left[~left].mean()),
        "agreement_outside_plus_minus_10": float((said_left == left)[np.abs(xs) > 10].mean()),
        "rightmost_desirable_x": float(xs[said_left].max()) if said_left.any() else None,
        "leftmost_undesirable_x": float(xs[~said_left].min()) if (~said_left).any() else None,
        "softmax": softmax,
        "command": f"python benchmarks/floor_colour_score.py --repeats {args.repeats} --steps {args.steps} --seed {args.seed}"
        f" --temperature {args.temperature}",
    }
    RESULTS.parent.mkdir(exist_ok=True)
    RESULTS.write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
