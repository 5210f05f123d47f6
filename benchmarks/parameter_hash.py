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

import gymnasium as gym  # noqa: E402
import torch as th  # noqa: E402
from stable_baselines3.common.env_util import make_vec_env  # noqa: E402

import sb3_fog  # noqa: E402
from sb3_fog import METRA, FoG, FoGWrapper  # noqa: E402
from sb3_fog.envs import HALFCHEETAH_ID  # noqa: E402
from sb3_fog.scores import halfcheetah_front_tip_upright  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--width", type=int, default=256)
    parser.add_argument("--epochs", type=int, default=9)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--plain-adam", action="store_true")
    parser.add_argument("--method", choices=["metra", "fog"], default="metra")
    args = parser.parse_args()
    th.set_num_threads(1)
    policy_kwargs: dict = {"net_arch": [args.width, args.width]}
    if args.plain_adam:
        policy_kwargs["optimizer_kwargs"] = {"fused": False}  # also accepted by code without fused Adam
    score = halfcheetah_front_tip_upright() if args.method == "fog" else None

    def make() -> FoGWrapper:
        return FoGWrapper(gym.make(HALFCHEETAH_ID), skill_dim=16, score=score, score_every=2, state_normalization="preset")

    env = make_vec_env(make, n_envs=8)
    algorithm = FoG if args.method == "fog" else METRA
    model = algorithm("MlpPolicy", env, policy_kwargs=policy_kwargs, phi_net_arch=(args.width, args.width),
                  learning_starts=10_000, train_freq=(200, "step"), seed=args.seed, device="cpu")
    if args.plain_adam:
        for group in model.phi.optimizer.param_groups:  # read at every step, also by older code
            group["fused"] = False
    model.learn(args.epochs * 8 * 200)
    digest = hashlib.sha256()
    for parameter in [*model.policy.parameters(), *model.phi.parameters()]:
        digest.update(parameter.detach().cpu().numpy().tobytes())
    print(json.dumps({"hash": digest.hexdigest()[:16], "lambda": model.phi.lambda_value, "n_updates": model._n_updates,
                      "method": args.method, "code": sb3_fog.__file__}))


if __name__ == "__main__":
    main()
