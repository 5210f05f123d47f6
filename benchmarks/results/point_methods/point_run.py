"""Point-env check of DADS / GuidedDADS / CSF / GuidedCSF with configs/diayn_point.yaml's settings.

The script that produced the JSON files beside it (README.md there: the table and its reading).

    OMP_NUM_THREADS=1 python benchmarks/results/point_methods/point_run.py METHOD SEED [--out DIR]

METHOD: dads, guided_dads, csf, guided_csf or random (random actions); writes DIR/METHOD_sSEED.json
(DIR: this folder by default).
"""

import argparse
import json
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3.common.env_util import make_vec_env

from sb3_fog import CSF, DADS, FoGWrapper, GuidedCSF, GuidedDADS, evaluate_skills
from sb3_fog.scores import point_north

CLASSES = {"dads": DADS, "guided_dads": GuidedDADS, "csf": CSF, "guided_csf": GuidedCSF, "random": None}


def north(cells: np.ndarray) -> np.ndarray:
    return cells[:, 1] > 0.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("method", choices=sorted(CLASSES))
    parser.add_argument("seed", type=int)
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parent)
    args = parser.parse_args()
    th.set_num_threads(1)
    # DADS as the METRA code runs it: skills from N(0, I) (--unit_length 0); CSF: unit-length skills (its default)
    unit_length = args.method in ("csf", "guided_csf")

    def make() -> gym.Env:
        return FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, unit_length=unit_length,
                          score=point_north(alpha=0.0), intrinsic_reward=False)

    start = time.time()
    model = None
    if CLASSES[args.method] is not None:
        env = make_vec_env(make, n_envs=1, seed=args.seed)
        model = CLASSES[args.method]("MlpPolicy", env, learning_starts=2000, batch_size=256, gradient_steps=50,
                                     buffer_size=1_000_000, policy_kwargs={"net_arch": [256, 256]}, phi_net_arch=(256, 256),
                                     device="cpu", seed=args.seed)
        model.learn(50 * 8 * 50)  # 50 epochs of 8 trajectories x 50 steps
    result = evaluate_skills(model, make(), n_skills=48, region=north, seed=1000 + args.seed)
    out = {"method": args.method, "seed": args.seed, "state_coverage": result.state_coverage,
           "region_share": result.region_share, "region_state_share": result.region_state_share,
           "mean_score": result.mean_score, "wall_s": round(time.time() - start, 1)}
    if model is not None:
        out["train"] = {key: value for key, value in model.logger.name_to_value.items() if key.startswith("train/")}
    print(json.dumps(out))
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / f"{args.method}_s{args.seed}.json").write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
