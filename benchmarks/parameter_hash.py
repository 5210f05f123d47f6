"""A hash of every policy and phi parameter after a short METRA run: to check that a change is bit-identical.

METRA on HalfCheetah, 8 envs, 16-D skills, preset normalisation, the given width, seed, and
``--epochs`` epochs of 8 x 200 steps + 50 gradient steps (training from 10,000 transitions). Run it
with two checkouts of sb3_fog (``PYTHONPATH=/path/to/other``) and compare the printed hashes.
``--plain-adam`` turns fused Adam off (``optimizer_kwargs={"fused": False}`` and phi's), which is
the one change that rounds differently by design. ``--method fog`` runs FoG instead, with the
paper's HalfCheetah score at N = 2 (the "do not flip" configs' FoG).

    python benchmarks/parameter_hash.py --width 256 --epochs 9 --plain-adam
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import torch as th  # noqa: E402
from common import EPISODE, TRAJECTORIES, build_timing_model  # noqa: E402  (benchmarks/common.py)

import sb3_fog  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--width", type=int, default=256)
    parser.add_argument("--epochs", type=int, default=9)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--plain-adam", action="store_true")
    parser.add_argument("--method", choices=["metra", "fog"], default="metra")
    args = parser.parse_args()
    th.set_num_threads(1)
    model = build_timing_model(args.method, args.width, n_envs=8, seed=args.seed, learning_starts=10_000, plain_adam=args.plain_adam)
    model.learn(args.epochs * EPISODE * TRAJECTORIES)
    digest = hashlib.sha256()
    for parameter in [*model.policy.parameters(), *model.phi.parameters()]:
        digest.update(parameter.detach().cpu().numpy().tobytes())
    print(json.dumps({"hash": digest.hexdigest()[:16], "lambda": model.phi.lambda_value, "n_updates": model._n_updates,
                      "method": args.method, "code": sb3_fog.__file__}))


if __name__ == "__main__":
    main()
