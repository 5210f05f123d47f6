"""Why does a skill flip? The score, phi's reward and FoG's reward along each evaluation skill of a run.

For a finished HalfCheetah run (a folder written by ``sb3-fog train`` / ``sweep``, with its
``model.zip``) this rolls out the run's 48 evaluation skills (the same skills and seeds as its final
evaluation), and records at every step the raw pitch, the score f(s') the run's config gives, the
skill reward ``(phi(s') - phi(s))^T z`` of the model's own phi and FoG's reward ``f(s')`` times it.
It writes, per run, a JSON file (per-skill rows and a summary of flipping vs upright skills: how much
reward each got before and after it first turned upside down) and a figure of the flipping skills;
with ``--video`` also a video of up to four flipping skills (needs headless rendering).

    python benchmarks/flip_diagnosis.py runs/halfcheetah_noflip/default-fog-seed0 \
        --out benchmarks/results/faithful_fog/diagnosis [--video]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np
import torch as th

from sb3_fog.envs import LAYOUTS
from sb3_fog.experiments.builders import build_eval_env, build_score, eval_seed
from sb3_fog.experiments.registry import METHODS
from sb3_fog.experiments.runner import load_run_config
from sb3_fog.metrics import is_flipped
from sb3_fog.video import RenderingUnavailable, record_skill_video


def rollout_with_rewards(model: Any, env: Any, skill: np.ndarray, seed: int, pitch_dim: int) -> dict[str, np.ndarray]:
    """One deterministic episode of ``skill``: pitch, score and both rewards at every step."""
    env.get_wrapper_attr("set_skill")(skill)
    obs, info = env.reset(seed=seed)
    observations, pitches, scores = [obs], [info["state"][pitch_dim]], []
    done = False
    while not done:
        action, _ = model.predict(obs, deterministic=True)
        obs, _, terminated, truncated, info = env.step(action)
        observations.append(obs)
        pitches.append(info["state"][pitch_dim])
        scores.append(info.get("score", 1.0))
        done = terminated or truncated
    stacked = th.as_tensor(np.stack(observations), dtype=th.float32, device=model.device)
    states, skills = model.split_observations(stacked)
    with th.no_grad():
        skill_rewards = model.phi.skill_reward(states[:-1], states[1:], model.skill_space.reward_vector(skills[:-1]))
    skill_rewards = skill_rewards.cpu().numpy().astype(np.float64)
    scores_array = np.asarray(scores, dtype=np.float64)
    return {
        "pitch": np.asarray(pitches, dtype=np.float64),
        "score": scores_array,
        "skill_reward": skill_rewards,
        "fog_reward": scores_array * skill_rewards,
    }


def summarise(skill_index: int, episode: dict[str, np.ndarray]) -> dict[str, Any]:
    """One skill's row: did it flip, when, and the rewards before and after that step."""
    upside_down = is_flipped(episode["pitch"][1:])  # the reached states, aligned with the rewards
    first = int(np.argmax(upside_down)) if upside_down.any() else None
    split = first if first is not None else len(upside_down)
    return {
        "skill": skill_index,
        "flipped": first is not None,
        "first_upside_down_step": first,
        "upside_down_steps": int(upside_down.sum()),
        "max_abs_pitch": float(np.max(np.abs(episode["pitch"]))),
        "mean_score": float(episode["score"].mean()),
        "skill_return": float(episode["skill_reward"].sum()),
        "fog_return": float(episode["fog_reward"].sum()),
        "fog_return_before_flip": float(episode["fog_reward"][:split].sum()),
        "skill_return_after_flip": float(episode["skill_reward"][split:].sum()),
        "fog_return_after_flip": float(episode["fog_reward"][split:].sum()),
    }


def diagnose(run: Path, out: Path, video: bool = False, n_plot: int = 4) -> dict[str, Any]:
    config = load_run_config(run)
    layout = LAYOUTS[config.env.id]
    if layout.pitch_dim is None:
        raise SystemExit(f"{config.env.id} has no pitch: the flip diagnosis is for HalfCheetah runs")
    model = METHODS[config.method].load(run / "model.zip", device="cpu")
    env = build_eval_env(config, build_score(config.score, seed=config.seed))
    seed = eval_seed(config)
    skills = model.skill_space.evaluation_skills(config.eval.n_skills, np.random.default_rng(seed))
    episodes = [rollout_with_rewards(model, env, skill, seed + index, layout.pitch_dim) for index, skill in enumerate(skills)]
    env.get_wrapper_attr("set_skill")(None)
    rows = [summarise(index, episode) for index, episode in enumerate(episodes)]
    flipped = [row for row in rows if row["flipped"]]
    upright = [row for row in rows if not row["flipped"]]

    def mean(group: list[dict[str, Any]], key: str) -> float | None:
        return float(np.mean([row[key] for row in group])) if group else None

    summary = {
        "run": str(run),
        "method": config.method,
        "seed": config.seed,
        "score": config.score.name if config.score is not None else None,
        "score_every": config.env.score_every,
        "weighted_phi_objective": config.algo_kwargs.get("weighted_phi_objective", True),
        "flipped_skills": len(flipped),
        "skills": len(rows),
        "flipped": {key: mean(flipped, key) for key in ("fog_return", "skill_return", "fog_return_before_flip",
                                                        "skill_return_after_flip", "fog_return_after_flip",
                                                        "first_upside_down_step", "upside_down_steps", "mean_score")},
        "upright": {key: mean(upright, key) for key in ("fog_return", "skill_return", "mean_score")},
    }
    out.mkdir(parents=True, exist_ok=True)
    stem = f"{run.name}"
    (out / f"{stem}.json").write_text(json.dumps({"summary": summary, "skills": rows}, indent=2) + "\n", encoding="utf-8")
    _plot(episodes, rows, out / f"{stem}.png", title=f"{run.name}: {len(flipped)} of {len(rows)} skills flip")
    if video and flipped:
        chosen = np.stack([skills[row["skill"]] for row in flipped[:n_plot]])
        try:
            record_skill_video(model, config.env.id, chosen, out / f"{stem}_flipping.mp4", max_skills=n_plot,
                               skill_space=model.skill_space, seed=seed)
        except RenderingUnavailable as error:
            print(f"no video: {error}")
    return summary


def _plot(episodes: list[dict[str, np.ndarray]], rows: list[dict[str, Any]], path: Path, title: str, n_plot: int = 4) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    chosen = [row["skill"] for row in rows if row["flipped"]][:n_plot] or [0]
    figure = Figure(figsize=(4.0 * len(chosen), 6.0))
    FigureCanvasAgg(figure)
    for column, index in enumerate(chosen):
        episode = episodes[index]
        top = figure.add_subplot(3, len(chosen), column + 1)
        top.plot(episode["pitch"], color="C0")
        top.axhline(np.pi / 2, color="grey", lw=0.5)
        top.axhline(-np.pi / 2, color="grey", lw=0.5)
        top.set_title(f"skill {index}: pitch (rad)", fontsize=8)
        middle = figure.add_subplot(3, len(chosen), len(chosen) + column + 1)
        middle.plot(episode["score"], color="C1")
        middle.set_title("score f(s')", fontsize=8)
        bottom = figure.add_subplot(3, len(chosen), 2 * len(chosen) + column + 1)
        bottom.plot(episode["skill_reward"], color="C2", label="(phi(s') - phi(s))^T z")
        bottom.plot(episode["fog_reward"], color="C3", label="f(s') x that")
        bottom.set_title("rewards", fontsize=8)
        bottom.set_xlabel("step")
        if column == 0:
            bottom.legend(fontsize=6)
    figure.suptitle(title, fontsize=9)
    figure.tight_layout()
    figure.savefig(path, dpi=80)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="finished run folders (with model.zip)")
    parser.add_argument("--out", type=Path, required=True, help="folder for the JSON, figure and video")
    parser.add_argument("--video", action="store_true", help="also a video of up to 4 flipping skills")
    args = parser.parse_args()
    th.set_num_threads(1)
    for run in args.runs:
        summary = diagnose(run, args.out, video=args.video)
        print(json.dumps(summary))


if __name__ == "__main__":
    main()
