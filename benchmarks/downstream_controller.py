"""The paper's downstream task on HalfCheetah: a SAC controller picks a frozen skill every K = 50 steps
to reach a goal g ~ U[-10, 10] along x (reward 10 when within 1 of it, which ends the episode).

For each saved skill model (``--model NAME PATH``, e.g. the FoG and METRA runs of
``sb3-fog sweep configs/sweeps/halfcheetah_noflip.yaml``) it trains ``--seeds`` controllers (stock
SB3 SAC, 2 x 256, one gradient step per skill choice) for ``--steps`` skill choices, measuring the
success rate over ``--eval-episodes`` fresh goals (deterministic controller, the same goals each
time) before training and every ``--eval-every`` skill choices: how fast the controller adapts, which
is what the paper's downstream figure shows, and the final rate. The controller sees the paper's
``[state, goal]``; ``--time-left`` adds the share of the episode left (``SkillSelection(time_left=True)``,
a documented variant: with it time-limit truncations are part of the state). Several ``--model`` with
one NAME (e.g. the three seeds' models of a method) are pooled in the summary. Appends one JSON line
per controller to ``benchmarks/results/downstream_controller.jsonl`` (the success curve in
``success_curve``: ``[controller steps, rate]`` pairs).

    python benchmarks/downstream_controller.py --steps 3000 --seeds 0 \\
        --model fog runs/halfcheetah_noflip/default-fog-seed0/model.zip \\
        --model fog runs/halfcheetah_noflip/default-fog-seed1/model.zip \\
        --model metra runs/halfcheetah_noflip/default-metra-seed0/model.zip
    python benchmarks/downstream_controller.py --summary
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3 import SAC

from sb3_fog.applications.downstream import GoalReaching, SkillSelection
from sb3_fog.applications.saved_models import load_model
from sb3_fog.envs import HALFCHEETAH_ID
from sb3_fog.envs.statistics import preset_statistics

RESULTS = Path(__file__).parent / "results" / "downstream_controller.jsonl"


def make_task(model, statistics, time_left: bool) -> SkillSelection:
    return SkillSelection(
        GoalReaching(gym.make(HALFCHEETAH_ID)),
        skill_policy=model,
        every=50,
        state_normalization=statistics,
        time_left=time_left,
    )


def success_rate(controller: SAC, env: SkillSelection, episodes: int, seed: int) -> float:
    successes = 0
    for episode in range(episodes):
        obs, _ = env.reset(seed=seed + episode)
        done, reward = False, 0.0
        while not done:
            action, _ = controller.predict(obs, deterministic=True)
            obs, reward, terminated, truncated, _ = env.step(action)
            done = terminated or truncated
        successes += int(terminated and reward > 0)
    return successes / episodes


def rollouts(controller: SAC, env: SkillSelection, episodes: int, seed: int) -> list[dict]:
    """Goal and x after each choice of the first eval episodes: where the controller goes."""
    shown = []
    for episode in range(episodes):
        obs, info = env.reset(seed=seed + episode)
        goal, xs, done = float(info["goal"][0]), [], False
        while not done:
            action, _ = controller.predict(obs, deterministic=True)
            obs, _, terminated, truncated, _ = env.step(action)
            done = terminated or truncated
            xs.append(round(float(obs[0]), 1))
        shown.append({"goal": round(goal, 1), "x_after_each_choice": xs})
    return shown


def run(
    name: str, path: str, seed: int, steps: int, eval_episodes: int, preset: bool, time_left: bool, ent_coef: str, show: int,
    eval_every: int = 0,
) -> dict:
    model = load_model(path)
    statistics = getattr(model, "state_normalization", None) or (preset_statistics(HALFCHEETAH_ID) if preset else None)
    env = make_task(model, statistics, time_left)
    started = time.perf_counter()
    controller = SAC(
        "MlpPolicy",
        env,
        learning_starts=200,
        policy_kwargs={"net_arch": [256, 256]},
        seed=seed,
        ent_coef=ent_coef if ent_coef.startswith("auto") else float(ent_coef),
        device="cpu",
        verbose=0,
    )
    def measured() -> float:
        return success_rate(controller, make_task(model, statistics, time_left), eval_episodes, seed=10_000)

    curve = [[0, measured()]]
    chunk = eval_every if 0 < eval_every < steps else steps
    while controller.num_timesteps < steps:  # chunks of one learn call: the episode in progress carries on
        controller.learn(min(chunk, steps - controller.num_timesteps), reset_num_timesteps=False)
        curve.append([controller.num_timesteps, measured()])
    before, after = curve[0][1], curve[-1][1]
    row = {
        "skills": name,
        "model": path,
        "seed": seed,
        "controller_steps": steps,
        "env_steps_per_choice": 50,
        "time_left": time_left,
        "ent_coef": ent_coef,
        "success_before_training": before,
        "success_rate": after,
        "success_curve": curve,
        "eval_episodes": eval_episodes,
        "minutes": (time.perf_counter() - started) / 60,
    }
    if show:
        row["rollouts"] = rollouts(controller, make_task(model, statistics, time_left), show, seed=10_000)
    return row


def summary(path: Path = RESULTS) -> None:
    rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    print(
        "| skills | time left seen | entropy coefficient | controller steps | skill models | controllers (seeds) | success rate (mean +- std) "
        "| untrained controller |"
    )
    print("|---|---|---|---:|---:|---|---|---|")

    def group(row: dict) -> tuple:
        # rows of the first try (before SkillSelection's time_left) have no "time_left": it was off
        return row["skills"], row.get("time_left", False), row.get("ent_coef", "auto"), row["controller_steps"]

    for key in dict.fromkeys(group(row) for row in rows):
        name, time_left, ent_coef, steps = key
        picked = [row for row in rows if group(row) == key]
        rates = np.array([row["success_rate"] for row in picked]) * 100
        before = np.array([row["success_before_training"] for row in picked]) * 100
        seeds = ",".join(str(row["seed"]) for row in picked)
        models = len({row["model"] for row in picked})
        print(
            f"| {name} | {'yes' if time_left else 'no'} | {ent_coef} | {steps} | {models} | {len(picked)} ({seeds}) | {rates.mean():.1f}% +- {rates.std():.1f} "
            f"| {before.mean():.1f}% |"
        )
    curves = [row for row in rows if "success_curve" in row]
    if curves:
        print("\nSuccess rate against controller steps (mean +- std over the controllers that measured that step):\n")
        print("| skills | time left seen | controller steps | success rate |")
        print("|---|---|---:|---|")
        for key in dict.fromkeys(group(row) for row in curves):
            picked = [row for row in curves if group(row) == key]
            for step in sorted({point[0] for row in picked for point in row["success_curve"]}):
                rates = np.array([rate for row in picked for at, rate in row["success_curve"] if at == step]) * 100
                print(f"| {key[0]} | {'yes' if key[1] else 'no'} | {step} | {rates.mean():.1f}% +- {rates.std():.1f} ({len(rates)}) |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--model", nargs=2, action="append", metavar=("NAME", "PATH"), default=[])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--steps", type=int, default=3000, help="controller steps (skill choices) per controller")
    parser.add_argument("--eval-episodes", type=int, default=50)
    parser.add_argument(
        "--preset", action="store_true", help="the models saw preset-normalised states but do not store their statistics"
    )
    parser.add_argument(
        "--time-left",
        action="store_true",
        help="also show the controller the share of the episode left (a variant; default: the paper's [state, goal])",
    )
    parser.add_argument(
        "--eval-every", type=int, default=500, metavar="N", help="measure the success rate every N skill choices (0: only at the end)"
    )
    parser.add_argument("--ent-coef", default="auto", help="SAC's entropy coefficient: auto (SB3's default) or a number")
    parser.add_argument(
        "--show-rollouts",
        type=int,
        default=0,
        metavar="N",
        help="record the goal and the x after each choice of the first N eval goals",
    )
    parser.add_argument("--summary", action="store_true")
    parser.add_argument("--out", type=Path, default=RESULTS, help="the JSON-lines file (default: benchmarks/results/downstream_controller.jsonl)")
    args = parser.parse_args()
    if args.summary:
        summary(args.out)
        return
    th.set_num_threads(1)
    for seed in args.seeds:
        for name, path in args.model:
            row = run(
                name,
                path,
                seed,
                args.steps,
                args.eval_episodes,
                args.preset,
                args.time_left,
                args.ent_coef,
                args.show_rollouts,
                args.eval_every,
            )
            args.out.parent.mkdir(parents=True, exist_ok=True)
            with args.out.open("a") as file:
                file.write(json.dumps(row) + "\n")
            print(json.dumps(row), flush=True)


if __name__ == "__main__":
    main()
