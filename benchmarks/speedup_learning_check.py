"""Does a change to the training code change what METRA learns? One run's learning curve, for comparison.

METRA on HalfCheetah as the "do not flip" configs' cpu profile runs it (2 x 256 networks, 8 envs
stepped together, 4-D continuous skills, preset normalisation, METRA's schedule); every
``--eval-every`` epochs 48 deterministic evaluation skills give the state coverage and the flip
share, with lambda, alpha and phi's loss. Run it once per version of the code, side by side
(``PYTHONPATH=/path/to/other/checkout`` for the other one), and compare the curves: a speed-up
that only reorders floating-point rounding gives curves that stay within seed noise.

    python benchmarks/speedup_learning_check.py --epochs 300 --seed 0 --out after_seed0.json

``--width 1024`` runs the paper's 2 x 1024 networks (policy, critics and phi) and ``--bf16`` turns on
``policy_kwargs={"bf16_matmuls": True}`` (the actor's hidden layers and the Qs under bf16 autocast):
the fp32 and bf16 runs of one seed, side by side, are bf16's learning check at that width.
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
from machine import cpu_model  # noqa: E402  (benchmarks/machine.py, beside this script)
from stable_baselines3.common.callbacks import BaseCallback  # noqa: E402
from stable_baselines3.common.env_util import make_vec_env  # noqa: E402

import sb3_fog  # noqa: E402
from sb3_fog import METRA, FoGWrapper, evaluate_skills  # noqa: E402
from sb3_fog.envs import HALFCHEETAH_ID  # noqa: E402

EPOCH = 8 * 200


class Curve(BaseCallback):
    def __init__(self, every_epochs: int, points: list[dict]) -> None:
        super().__init__()
        self.every, self.points, self.started = every_epochs * EPOCH, points, time.perf_counter()

    def _on_step(self) -> bool:
        if self.num_timesteps % self.every == 0:
            env = FoGWrapper(gym.make(HALFCHEETAH_ID), skill_dim=4, state_normalization="preset", intrinsic_reward=False)
            result = evaluate_skills(self.model, env, n_skills=48)
            values = self.model.logger.name_to_value
            self.points.append({
                "epoch": self.num_timesteps // EPOCH, "state_coverage": result.state_coverage,
                "flip_percentage": result.flip_percentage, "lambda": self.model.phi.lambda_value,
                "ent_coef": float(th.exp(self.model.log_ent_coef.detach())),
                "phi_loss": values.get("train/phi_loss"), "minutes": (time.perf_counter() - self.started) / 60,
            })
            print(json.dumps(self.points[-1]), flush=True)
        return True


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--epochs", type=int, default=300)
    parser.add_argument("--eval-every", type=int, default=50)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--width", type=int, default=256, help="hidden width of the 2-layer policy, critics and phi")
    parser.add_argument("--bf16", action="store_true", help="policy_kwargs bf16_matmuls=True (needs bf16 instructions)")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    th.set_num_threads(1)

    def make() -> FoGWrapper:
        return FoGWrapper(gym.make(HALFCHEETAH_ID), skill_dim=4, state_normalization="preset")

    width = [args.width, args.width]
    policy_kwargs: dict = {"net_arch": width}
    if args.bf16:  # only when asked: the key is unknown to code from before bf16 (the "before" side)
        policy_kwargs["bf16_matmuls"] = True
    model = METRA("MlpPolicy", make_vec_env(make, n_envs=8, seed=args.seed), policy_kwargs=policy_kwargs,
                  phi_net_arch=tuple(width), train_freq=(200, "step"), seed=args.seed, device="cpu")
    points: list[dict] = []
    model.learn(args.epochs * EPOCH, callback=Curve(args.eval_every, points))
    record = {"code": sb3_fog.__file__, "seed": args.seed, "epochs": args.epochs, "width": args.width,
              "bf16_matmuls": args.bf16, "cpu": cpu_model(), "load_average_end": os.getloadavg(), "curve": points}
    args.out.write_text(json.dumps(record, indent=1))


if __name__ == "__main__":
    main()
