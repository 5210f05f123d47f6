"""Train one config into a run folder, resumably; write the model, the final evaluation and a figure.

A run folder ``OUT`` holds::

    config.yaml           the resolved config (a resumed run must match it, budget aside; ``computed``
                          state statistics recorded as numbers, which a resumed run takes over)
    tb/                   TensorBoard logs (SB3's, plus eval/* from the evaluation callback), where
                          tensorboard is installed (the ``report`` extra)
    checkpoints/          model + replay buffer at epoch boundaries, their manifests, latest.json
    sessions.jsonl        appended by every session: host, CPU, code commit, the steps it started from,
                          its checkpoints and its end (which host and code trained which steps)
    eval/                 the evaluation callback's figures and evaluations.jsonl
    model.zip             the final model
    skills.png            the final evaluation's trajectories
    metrics.json          written last: the final metrics, the config, seed, wall-clock seconds, and the
                          SHA-256 of each file the score config names (an instruction network, an LLM
                          score file), so two runs naming one path with different files can be told apart

    .lock                 held (``flock``) by the process training in the folder

``metrics.json`` marks a finished run: sweeps skip a run that has one. A folder that holds any of
these files (but the lock) is a run: ``train`` refuses it without ``resume``.
"""

from __future__ import annotations

import hashlib
import json
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch as th
from stable_baselines3.common.callbacks import BaseCallback

from sb3_fog.applications.saved_models import load_model as load_saved_model
from sb3_fog.evaluation import SkillEvaluation, evaluate_skills
from sb3_fog.evaluation.callbacks import SkillEvaluationCallback
from sb3_fog.evaluation.plotting import evaluation_summary, plot_skill_trajectories
from sb3_fog.experiments.builders import (
    build_eval_env,
    build_model,
    build_score,
    build_train_env,
    eval_region,
    eval_seed,
    load_model,
)
from sb3_fog.experiments.checkpoints import (
    Checkpoint,
    EpochCheckpointCallback,
    has_checkpoint_files,
    write_json_atomically,
    write_text_atomically,
)
from sb3_fog.experiments.config import (
    RESUMABLE_KEYS,
    ConfigError,
    ExperimentConfig,
    dump_config,
    load_yaml,
    plain,
    read_config,
)
from sb3_fog.experiments.env_section import computed_settings, prepare_env, state_layout, with_run_statistics
from sb3_fog.experiments.loading import config_from_dict
from sb3_fog.experiments.locking import run_lock
from sb3_fog.experiments.resume import CheckpointWarning, load_newest, resume_candidates
from sb3_fog.experiments.sessions import SESSIONS_FILE, SessionLog, trained_steps
from sb3_fog.experiments.validation import SEED_LIMIT, budget_timesteps, validate_config
from sb3_fog.extras import MissingExtra, available

METRICS_FILE = "metrics.json"
CONFIG_FILE = "config.yaml"
EVALUATIONS_FILE = "eval/evaluations.jsonl"  # the periodic evaluations, one JSON line each
#: What a run writes into its folder: a folder holding any of them is not taken for a new run.
RUN_ENTRIES = (CONFIG_FILE, METRICS_FILE, "model.zip", "skills.png", "tb", "eval", "checkpoints", "error.txt", SESSIONS_FILE)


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


def _saved_config(path: Path) -> dict[str, Any]:
    """A run's ``config.yaml`` with the defaults of keys added since it was written (``env.module``,
    ``env.layout``), so that a run folder of an older sb3_fog still resumes."""
    saved = load_yaml(path)
    try:
        return plain(read_config(saved).to_dict())
    except ConfigError:
        return saved  # the comparison names what differs


def _check_same_config(config: ExperimentConfig, saved_path: Path) -> None:
    saved = _saved_config(saved_path)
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
    a damaged newest checkpoint is skipped for the next older intact one (with a
    :class:`~sb3_fog.experiments.resume.CheckpointWarning`); a finished run is left as it is; a run
    without any checkpoint file starts again from scratch. The folder is locked while training
    (:mod:`sb3_fog.experiments.locking`).

    Example::

        result = train(load_config("configs/tiny_point.yaml"), "runs/tiny")
        print(result.report["metrics"]["state_coverage"])

    :param config: a config; it is validated before the run folder is created or touched. ``computed``
        state statistics are computed from random rollouts once the folder is locked (a resumed run
        takes those its ``config.yaml`` recorded).
    :param out_dir: the run folder (an empty or missing one for a new run).
    :param resume: continue the run in ``out_dir`` instead of refusing to touch it.
    :param callbacks: more SB3 callbacks (after the checkpoint and evaluation callbacks).
    :param provenance: where the config came from (file, profile, overrides), for ``metrics.json``.
    :raises RunExistsError: ``out_dir`` holds a run (finished or not) and ``resume`` is off.
    :raises RunLockedError: another process is training in ``out_dir``.
    :raises CheckpointError: ``resume`` finds checkpoint files, but none that loads.
    :raises ConfigError: the config cannot train (:func:`~sb3_fog.experiments.validation.validate_config`),
        or a resumed run's config differs from the saved one beyond :data:`RESUMABLE_KEYS`.
    """
    out = Path(out_dir)
    validate_config(config)  # before the folder exists: a folder of a config that cannot train blocks a retry
    prepare_env(config.env)  # env.layout into LAYOUTS, for what finds layouts by id (sb3_fog.envs.layout_of)
    with run_lock(out):
        return _train_locked(config, out, resume, callbacks, provenance)


def run_state(out_dir: str | Path) -> str | None:
    """What ``out_dir`` holds: ``"finished"``, ``"with checkpoints"``, ``"unfinished"`` (files of a run
    without a checkpoint) or ``None`` (missing, empty, or no file a run writes)."""
    out = Path(out_dir)
    if is_finished(out):
        return "finished"
    if has_checkpoint_files(out / "checkpoints"):
        return "with checkpoints"
    return "unfinished" if any((out / name).exists() for name in RUN_ENTRIES) else None


def _read_report(out: Path) -> dict[str, Any]:
    path = out / METRICS_FILE
    try:
        report = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        report = error
    if isinstance(report, dict) and not _is_count(report.get("total_timesteps")):
        report = ValueError(f"total_timesteps is {report.get('total_timesteps')!r}, not a number of steps")
    if not isinstance(report, dict):
        raise RunExistsError(
            f"{path} is damaged ({report}); it marks the run finished: restore it, or delete it to resume the "
            "run from its last checkpoint"
        )
    return report


def _is_count(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= 0


def _resume_point(config: ExperimentConfig, out: Path, resume: bool, budget: int) -> tuple[list[Checkpoint], RunResult | None]:
    """The checkpoints to resume from (newest first; none: from step 0), or the result of a run that
    has already trained ``budget`` steps. Refuses what must not be touched."""
    state = run_state(out)
    if not resume and state is not None:
        raise RunExistsError(f"{out} already holds a run ({state}): pass --resume to continue it, or choose another --out")
    if not resume:
        return [], None
    if (out / CONFIG_FILE).is_file():
        _check_same_config(config, out / CONFIG_FILE)
    report = _read_report(out) if state == "finished" else None
    if report is not None and report["total_timesteps"] >= budget:
        return [], RunResult(out, report, trained=False)
    candidates = resume_candidates(out / "checkpoints")
    if report is not None and not candidates:
        steps = report["total_timesteps"]
        raise RunExistsError(f"{out} finished at {steps} steps without a checkpoint to continue from (checkpoint_every: 0)")
    if report is None and not candidates and state is not None:
        warnings.warn(f"{out} has no checkpoint: training its run again from step 0", CheckpointWarning, 4)
    return candidates, None


def _with_statistics(config: ExperimentConfig, out: Path, resume: bool) -> ExperimentConfig:
    """``config`` with ``computed`` statistics as numbers: a resumed run's own (its ``config.yaml``), else new ones.

    A folder that :func:`_resume_point` refuses (a run there, no ``resume``) costs no rollouts.
    """
    if computed_settings(config.env) is None or (not resume and run_state(out) is not None):
        return config
    saved = out / CONFIG_FILE
    env = load_yaml(saved).get("env") if resume and saved.is_file() else None
    return with_run_statistics(config, env.get("state_normalization") if isinstance(env, dict) else None)


def _train_locked(
    config: ExperimentConfig,
    out: Path,
    resume: bool,
    callbacks: Sequence[BaseCallback],
    provenance: dict[str, Any] | None,
) -> RunResult:
    budget = budget_timesteps(config)
    config = _with_statistics(config, out, resume)
    candidates, done = _resume_point(config, out, resume, budget)
    if done is not None:
        return done

    th.set_num_threads(config.torch_threads)
    session_start = time.perf_counter()
    score = build_score(config.score, seed=config.seed)
    # Hashed when the score is built: the file this run learns from, even if it is replaced meanwhile.
    digests = score_file_digests(config.score.kwargs) if config.score is not None else {}  # METRA, LSD: no score
    provenance = {**(provenance or {}), "score_files": digests}
    env = build_train_env(config, score, seed=config.seed)
    eval_env = build_eval_env(config, score)
    try:
        model, checkpoint = _model_for_session(config, candidates, env, out)
        # Nothing in the folder changes before here: a resume that fails to load leaves the run as it was.
        # A finished run given a larger budget trains on from its final checkpoint: it is finished no more.
        (out / METRICS_FILE).unlink(missing_ok=True)
        dump_config(config, out / CONFIG_FILE)
        # The evaluations a killed session made after its checkpoint (all of them without one) are redone.
        _drop_evaluations_after(out / EVALUATIONS_FILE, checkpoint.timesteps if checkpoint is not None else 0)
        wall_clock_offset = checkpoint.wall_clock_s if checkpoint is not None else 0.0
        session_log = SessionLog(out, checkpoint.timesteps if checkpoint is not None else 0)
        checkpoints = _checkpoint_callback(config, out, wall_clock_offset, session_start, session_log.checkpoint)
        all_callbacks = [*([checkpoints] if checkpoints is not None else []), *_evaluation_callbacks(config, eval_env, out)]
        all_callbacks.extend(callbacks)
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
        session_log.end(model.num_timesteps)
        report = _final_report(config, model, eval_env, out, budget, provenance)
    finally:
        env.close()
        eval_env.close()
    session_seconds = time.perf_counter() - session_start
    report["wall_clock_s"] = wall_clock_offset + session_seconds
    report["run"]["session_wall_clock_s"] = session_seconds
    report["run"]["resumed_from"] = checkpoint.timesteps if checkpoint is not None else None
    report["run"]["sessions"] = [
        {"host": start["host"], "cpu": start["cpu"], "commit": start["code"]["commit"], "from_step": first, "to_step": last}
        for start, first, last in trained_steps(out)
    ]
    # Written last, atomically: it is what marks the run as finished.
    write_json_atomically(out / METRICS_FILE, report)
    return RunResult(out, report, trained=True)


def _model_for_session(
    config: ExperimentConfig, candidates: list[Checkpoint], env: Any, out: Path
) -> tuple[Any, Checkpoint | None]:
    """A new model, or the newest checkpoint that loads (with its replay buffer).

    A resumed session gets fresh env and torch seeds (the run's seed + the checkpoint's steps): it
    must not replay the first session's draws.
    """
    tensorboard_log: Path | None = out / "tb"
    if not available("tensorboard"):  # the logs are optional: the run's own files do not need them
        warnings.warn(f"{MissingExtra('TensorBoard logs', 'tensorboard')}; training without {tensorboard_log}", stacklevel=3)
        tensorboard_log = None
    if not candidates:
        return build_model(config, env, tensorboard_log), None

    def load(checkpoint: Checkpoint) -> Any:
        seed = (config.seed + checkpoint.timesteps) % SEED_LIMIT  # numpy's legacy seeding takes 32 bits
        return load_model(config, checkpoint.model, env, tensorboard_log, checkpoint.replay_buffer, seed=seed)

    return load_newest(candidates, load, out / "checkpoints")


def _checkpoint_callback(
    config: ExperimentConfig, out: Path, wall_clock_offset: float, session_start: float, on_save: Callable[[int], None]
) -> EpochCheckpointCallback | None:
    if config.checkpoint_every <= 0:
        return None
    return EpochCheckpointCallback(
        config.checkpoint_every,
        out / "checkpoints",
        keep=config.keep_checkpoints,
        wall_clock_offset=wall_clock_offset,
        session_start=session_start,
        on_save=on_save,
        verbose=config.verbose,
    )


def _evaluation_callbacks(config: ExperimentConfig, eval_env: Any, out: Path) -> list[BaseCallback]:
    """The periodic evaluation, on multiples of ``eval.every`` counted from step 0 (resumed runs too)."""
    if config.eval.every <= 0:
        return []
    return [
        SkillEvaluationCallback(
            eval_env,
            eval_freq=config.eval.every,
            n_skills=config.eval.n_skills,
            log_dir=(out / EVALUATIONS_FILE).parent,
            layout=state_layout(config.env),
            region=eval_region(config),
            video_freq=config.eval.video_every,
            video_skills=config.eval.video_skills,
            seed=eval_seed(config),
            verbose=config.verbose,
        )
    ]


def evaluate_as_configured(config: ExperimentConfig, model: Any, eval_env: Any) -> SkillEvaluation:
    """The evaluation a run's config asks for (its skills, region and seed), as the final report does."""
    region = eval_region(config)
    return evaluate_skills(
        model,
        eval_env,
        n_skills=config.eval.n_skills,
        layout=state_layout(config.env),
        region=region,
        seed=eval_seed(config),
        safe_region=region,
    )


def evaluate_run_folder(run_dir: str | Path, random_actions: bool = False) -> tuple[ExperimentConfig, Any, SkillEvaluation]:
    """Load a finished run folder's ``model.zip`` (by its config's method) and evaluate it as the
    run's final evaluation did: its evaluation env, skills, region and seed.

    :param run_dir: a run folder of ``sb3-fog train`` (``config.yaml`` and ``model.zip``).
    :param random_actions: evaluate uniform random actions in that env instead (no model is loaded).
    :return: the run's config, the model (``None`` with ``random_actions``) and the evaluation.
    """
    config = load_run_config(run_dir)
    model = None if random_actions else load_saved_model(Path(run_dir) / "model.zip", config.method)
    env = build_eval_env(config, build_score(config.score, seed=config.seed))
    try:
        return config, model, evaluate_as_configured(config, model, env)
    finally:
        env.close()


def _final_report(
    config: ExperimentConfig, model: Any, eval_env: Any, out: Path, budget: int, provenance: dict[str, Any] | None
) -> dict[str, Any]:
    layout = state_layout(config.env)
    evaluation = evaluate_as_configured(config, model, eval_env)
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


def _evaluation_steps(line: str) -> int | None:
    """The ``timesteps`` of one line of ``evaluations.jsonl``; ``None`` for a line cut short by a kill."""
    try:
        record = json.loads(line)
    except json.JSONDecodeError:
        return None
    steps = record.get("timesteps") if isinstance(record, dict) else None
    return steps if isinstance(steps, int) else None


def _drop_evaluations_after(path: Path, timesteps: int) -> None:
    """Forget the evaluations a killed session made after its last checkpoint (and any line it left half
    written): the resumed session redoes those steps, and ``evaluations.jsonl`` stays one learning curve."""
    if not path.is_file():
        return
    lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
    kept = [line for line in lines if (steps := _evaluation_steps(line)) is not None and steps <= timesteps]
    if len(kept) != len(lines):
        write_text_atomically(path, "".join(f"{line}\n" for line in kept))


def load_run_config(out_dir: str | Path) -> ExperimentConfig:
    """The config a run folder was trained with (its ``config.yaml``), its env's module imported and
    its ``env.layout`` registered (:func:`~sb3_fog.experiments.env_section.prepare_env`)."""
    path = Path(out_dir) / CONFIG_FILE
    if not path.is_file():
        raise FileNotFoundError(f"{path} not found: is {out_dir} a run folder written by sb3-fog train?")
    config = config_from_dict(load_yaml(path), machine=False)  # trained, perhaps elsewhere: read it here, not train it
    prepare_env(config.env)
    return config
