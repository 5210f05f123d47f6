"""Train one config into a run folder, resumably; write the model, the final evaluation and a figure.

A run folder ``OUT`` holds::

    config.yaml           the resolved config (a resumed run must match it, budget aside)
    tb/                   TensorBoard logs (SB3's, plus eval/* from the evaluation callback)
    checkpoints/          model + replay buffer at epoch boundaries, latest.json
    eval/                 the evaluation callback's figures and evaluations.jsonl
    model.zip             the final model
    skills.png            the final evaluation's trajectories
    metrics.json          written last: the final metrics, the config, seed, wall-clock seconds, and the
                          SHA-256 of each file the score config names (an instruction network, an LLM
                          score file), so two runs naming one path with different files can be told apart

``metrics.json`` marks a finished run: sweeps skip a run that has one.
"""

from __future__ import annotations

import hashlib
import json
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch as th
import yaml
from stable_baselines3.common.callbacks import BaseCallback

from sb3_fog.callbacks import SkillEvaluationCallback
from sb3_fog.envs import LAYOUTS
from sb3_fog.evaluation import evaluate_skills
from sb3_fog.experiments.builders import (
    build_eval_env,
    build_model,
    build_score,
    build_train_env,
    eval_region,
    eval_seed,
    load_model,
)
from sb3_fog.experiments.checkpoints import EpochCheckpointCallback, latest_checkpoint, write_json_atomically
from sb3_fog.experiments.config import RESUMABLE_KEYS, ConfigError, ExperimentConfig, config_from_dict, dump_config, plain
from sb3_fog.experiments.validation import budget_timesteps
from sb3_fog.plotting import evaluation_summary, plot_skill_trajectories

METRICS_FILE = "metrics.json"
CONFIG_FILE = "config.yaml"
EVALUATIONS_FILE = "eval/evaluations.jsonl"  # the periodic evaluations, one JSON line each


def score_file_digests(kwargs: dict[str, Any], prefix: str = "score.kwargs") -> dict[str, dict[str, str]]:
    """The SHA-256 of every existing file a score config's arguments name, by dotted key.

    Nested score configs (the ``noisy`` score's ``score``) are searched too. The config records a
    path, not the file: this is what tells runs apart whose path stayed the same while the file changed.

    :param kwargs: a score config's ``kwargs``.
    :param prefix: the dotted key of ``kwargs`` in the run config.
    :return: ``{key: {"path": ..., "sha256": ...}}``, empty when no argument names a file.
    """
    digests: dict[str, dict[str, str]] = {}
    for key, value in kwargs.items():
        dotted = f"{prefix}.{key}"
        if isinstance(value, dict):
            digests.update(score_file_digests(value, dotted))
        elif isinstance(value, str) and Path(value).is_file():
            digest = hashlib.sha256(Path(value).read_bytes()).hexdigest()
            digests[dotted] = {"path": value, "sha256": digest}
    return digests


class RunExistsError(RuntimeError):
    """The output folder already holds a run that this call would overwrite."""


@dataclass
class RunResult:
    """What :func:`train` did: the run folder, ``metrics.json``'s content and whether it trained now."""

    out_dir: Path
    report: dict[str, Any]
    trained: bool


def is_finished(out_dir: str | Path) -> bool:
    """Whether ``out_dir`` holds a finished run (its ``metrics.json``)."""
    return (Path(out_dir) / METRICS_FILE).is_file()


def _check_same_config(config: ExperimentConfig, saved_path: Path) -> None:
    saved = yaml.safe_load(saved_path.read_text(encoding="utf-8"))
    current = plain(config.to_dict())
    changed = sorted(
        key for key in set(saved) | set(current) if key not in RESUMABLE_KEYS and saved.get(key) != current.get(key)
    )
    if changed:
        raise ConfigError(
            changed[0],
            f"differs from the run being resumed ({saved_path}); a resumed run may change only "
            f"{', '.join(RESUMABLE_KEYS)} (keys that differ: {', '.join(changed)})",
        )


def train(
    config: ExperimentConfig,
    out_dir: str | Path,
    resume: bool = False,
    callbacks: Sequence[BaseCallback] = (),
    provenance: dict[str, Any] | None = None,
) -> RunResult:
    """Train ``config`` into ``out_dir`` (see the module docstring for what it writes).

    With ``resume=True`` a run with a checkpoint continues from it: the model and its replay
    buffer are loaded and trained, without resetting the step counter, until the config's budget;
    a finished run is left as it is; a run without a checkpoint starts from scratch.

    Example::

        result = train(load_config("configs/tiny_point.yaml"), "runs/tiny")
        print(result.report["metrics"]["state_coverage"])

    :param config: a validated config.
    :param out_dir: the run folder.
    :param resume: continue the run in ``out_dir`` instead of refusing to touch it.
    :param callbacks: more SB3 callbacks (after the checkpoint and evaluation callbacks).
    :param provenance: where the config came from (file, profile, overrides), for ``metrics.json``.
    :raises RunExistsError: ``out_dir`` holds a run and ``resume`` is off.
    :raises ConfigError: a resumed run's config differs from the saved one beyond :data:`RESUMABLE_KEYS`.
    """
    out = Path(out_dir)
    checkpoint = latest_checkpoint(out / "checkpoints")
    if not resume and (is_finished(out) or checkpoint is not None):
        state = "finished" if is_finished(out) else "with checkpoints"
        raise RunExistsError(f"{out} already holds a run ({state}): pass --resume to continue it, or choose another --out")
    if (out / CONFIG_FILE).is_file() and resume:
        _check_same_config(config, out / CONFIG_FILE)
    if is_finished(out) and resume:
        report = json.loads((out / METRICS_FILE).read_text(encoding="utf-8"))
        if report.get("total_timesteps", 0) >= budget_timesteps(config):
            return RunResult(out, report, trained=False)
        if checkpoint is None:
            steps = report.get("total_timesteps")
            raise RunExistsError(
                f"{out} finished at {steps} steps without a checkpoint to continue from (checkpoint_every: 0)"
            )
        (out / METRICS_FILE).unlink()  # a larger budget: train on from the final checkpoint
    out.mkdir(parents=True, exist_ok=True)
    dump_config(config, out / CONFIG_FILE)

    th.set_num_threads(config.torch_threads)
    session_start = time.perf_counter()
    score = build_score(config.score, seed=config.seed)
    # Hashed when the score is built: the file this run learns from, even if it is replaced meanwhile.
    digests = score_file_digests(config.score.kwargs) if config.score is not None else {}  # METRA, LSD: no score
    provenance = {**(provenance or {}), "score_files": digests}
    start_steps = checkpoint.timesteps if checkpoint is not None else 0
    # A resumed session gets fresh env and torch seeds: it must not replay the first session's draws.
    session_seed = config.seed + start_steps
    env = build_train_env(config, score, seed=session_seed)
    eval_env = build_eval_env(config, score)
    tensorboard_log = out / "tb"
    if checkpoint is not None:
        model = load_model(config, checkpoint.model, env, tensorboard_log, checkpoint.replay_buffer, seed=session_seed)
    else:
        model = build_model(config, env, tensorboard_log)
    wall_clock_offset = checkpoint.wall_clock_s if checkpoint is not None else 0.0
    if checkpoint is not None:
        _drop_evaluations_after(out / EVALUATIONS_FILE, checkpoint.timesteps)

    all_callbacks: list[BaseCallback] = []
    checkpoints = None
    if config.checkpoint_every > 0:
        checkpoints = EpochCheckpointCallback(
            config.checkpoint_every,
            out / "checkpoints",
            keep=config.keep_checkpoints,
            wall_clock_offset=wall_clock_offset,
            session_start=session_start,
            verbose=config.verbose,
        )
        all_callbacks.append(checkpoints)
    if config.eval.every > 0:
        evaluations = SkillEvaluationCallback(
            eval_env,
            eval_freq=config.eval.every,
            n_skills=config.eval.n_skills,
            log_dir=(out / EVALUATIONS_FILE).parent,
            region=eval_region(config),
            video_freq=config.eval.video_every,
            video_skills=config.eval.video_skills,
            seed=eval_seed(config),
            verbose=config.verbose,
        )
        all_callbacks.append(evaluations)
    all_callbacks.extend(callbacks)

    budget = budget_timesteps(config)
    try:
        remaining = budget - model.num_timesteps
        if remaining > 0:
            model.learn(
                remaining,
                callback=all_callbacks,
                reset_num_timesteps=checkpoint is None,
                progress_bar=config.progress_bar,
            )
            if checkpoints is not None and model.num_timesteps > checkpoints.last_save:
                # The end of learn() is an epoch boundary: a later --resume with a larger budget goes on from here.
                checkpoints.save()
        model.save(out / "model.zip")
        report = _final_report(config, model, eval_env, out, budget, provenance)
    finally:
        env.close()
        eval_env.close()
    session_seconds = time.perf_counter() - session_start
    report["wall_clock_s"] = wall_clock_offset + session_seconds
    report["run"]["session_wall_clock_s"] = session_seconds
    report["run"]["resumed_from"] = checkpoint.timesteps if checkpoint is not None else None
    # Written last, atomically: it is what marks the run as finished.
    write_json_atomically(out / METRICS_FILE, report)
    return RunResult(out, report, trained=True)


def _final_report(
    config: ExperimentConfig, model: Any, eval_env: Any, out: Path, budget: int, provenance: dict[str, Any] | None
) -> dict[str, Any]:
    layout = LAYOUTS[config.env.id]
    region = eval_region(config)
    evaluation = evaluate_skills(
        model,
        eval_env,
        n_skills=config.eval.n_skills,
        layout=layout,
        region=region,
        seed=eval_seed(config),
        safe_region=region,
    )
    figure = plot_skill_trajectories(
        evaluation,
        layout,
        path=out / "skills.png",
        # two lines: the summary alone fills the axes' width
        title=f"{config.name} ({config.method}, seed {config.seed}), {model.num_timesteps:,} steps\n"
        f"{evaluation_summary(evaluation)}",
    )
    figure.clf()
    buffer = getattr(model, "replay_buffer", None)
    return {
        "metrics": evaluation.metrics(),
        "per_trajectory": evaluation.per_trajectory(),
        "config": plain(config.to_dict()),
        "seed": config.seed,
        "total_timesteps": int(model.num_timesteps),
        "budget_timesteps": budget,
        "wall_clock_s": None,
        "run": {
            "name": out.name,
            "setting": config.setting,
            "replay_buffer_size": int(buffer.size()) if buffer is not None else None,
            **(provenance or {}),
        },
        "files": {"model": "model.zip", "figure": "skills.png"},
    }


def _drop_evaluations_after(path: Path, timesteps: int) -> None:
    """Forget the evaluations a killed session made after its last checkpoint: the resumed session redoes
    those steps, and ``evaluations.jsonl`` stays one learning curve."""
    if not path.is_file():
        return
    lines = path.read_text(encoding="utf-8").splitlines()
    kept = [line for line in lines if line.strip() and json.loads(line).get("timesteps", 0) <= timesteps]
    if len(kept) != len(lines):
        path.write_text("".join(f"{line}\n" for line in kept), encoding="utf-8")


def load_run_config(out_dir: str | Path) -> ExperimentConfig:
    """The config a run folder was trained with (its ``config.yaml``)."""
    path = Path(out_dir) / CONFIG_FILE
    if not path.is_file():
        raise FileNotFoundError(f"{path} not found: is {out_dir} a run folder written by sb3-fog train?")
    return config_from_dict(yaml.safe_load(path.read_text(encoding="utf-8")))
