"""Where do a region run's evaluation states fall outside the region? Ant "stay north", per skill.

Loads each run folder's ``model.zip``, evaluates it as the run's final evaluation did (its env,
skills and seed: ``experiments.runner.evaluate_run_folder``), and splits the states outside the
north (cells with centre y < 0, the metric's rule) by where and when they are: within 1 of the start
line (y > -1), in the first 20 steps, and per skill (the share of its states in the north, its lowest
and final y). Writes one JSON per run folder and prints a summary line each.

    python benchmarks/region_diagnosis.py runs/ant_north/default-fog-seed0 runs/ant_north/default-metra-seed0 --out DIR
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch as th

from sb3_fog.envs import LAYOUTS
from sb3_fog.experiments.runner import evaluate_run_folder

#: the metric's rule for the north: a state's 1 x 1 cell has its centre at y > 0, i.e. y >= 0
NEAR_LINE = 1.0
EARLY_STEPS = 20


def diagnose(run_dir: Path) -> dict:
    config, _, evaluation = evaluate_run_folder(run_dir)
    layout = LAYOUTS[config.env.id]
    per_skill, outside, near, early, total = [], 0, 0, 0, 0
    for trajectory in evaluation.trajectories:
        y = trajectory.states[:, layout.position_dims[1]]
        south = np.floor(y) + 0.5 < 0.0
        steps = np.arange(len(y))
        outside += int(south.sum())
        near += int((south & (y > -NEAR_LINE)).sum())
        early += int((south & (steps < EARLY_STEPS)).sum())
        total += len(y)
        per_skill.append({"north_share": float(1.0 - south.mean()), "min_y": float(y.min()), "final_y": float(y[-1])})
    shares = np.array([skill["north_share"] for skill in per_skill])
    return {
        "run": str(run_dir),
        "method": config.method,
        "seed": config.seed,
        "north_state_share": 1.0 - outside / total,
        "reported_region_state_share": evaluation.region_state_share,
        "south_states_within_1_of_the_line": near / max(outside, 1),
        f"south_states_in_the_first_{EARLY_STEPS}_steps": early / max(outside, 1),
        "skills_mostly_south": int((shares < 0.5).sum()),
        "skills_at_least_90pct_north": int((shares >= 0.9).sum()),
        "skills_ending_south": int(sum(skill["final_y"] < 0 for skill in per_skill)),
        "lowest_y": float(min(skill["min_y"] for skill in per_skill)),
        "per_skill": per_skill,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", nargs="+", type=Path, help="run folders of sb3-fog train / sweep (config.yaml, model.zip)")
    parser.add_argument("--out", type=Path, required=True, help="a folder for the JSON files")
    args = parser.parse_args()
    th.set_num_threads(1)
    args.out.mkdir(parents=True, exist_ok=True)
    for run_dir in args.runs:
        result = diagnose(run_dir)
        (args.out / f"{run_dir.name}.json").write_text(json.dumps(result, indent=1) + "\n")
        print(json.dumps({key: value for key, value in result.items() if key != "per_skill"}))


if __name__ == "__main__":
    main()
