"""Semantic checks of an :class:`~sb3_fog.experiments.config.ExperimentConfig`, before anything is built.

The schema (unknown keys, types, missing keys) is checked when the dataclasses are read; this
module checks what the names mean: the env id is registered and has a state layout, the score and
method exist and their arguments match their signatures, the budget can be counted in env steps;
and the sizes (:mod:`sb3_fog.experiments.limits`): seeds numpy takes, skill spaces, budgets and text
within bounds, devices torch knows, and a replay buffer and networks that fit this machine's memory.
"""

from __future__ import annotations

import re
from typing import Any

import gymnasium as gym
from gymnasium.envs.registration import load_env_creator

import sb3_fog.envs  # noqa: F401  (registers the sb3_fog/ ids)
from sb3_fog.envs import LAYOUTS
from sb3_fog.envs.rendering import gl_errors_as_backend_errors
from sb3_fog.envs.statistics import STATE_STATISTICS
from sb3_fog.experiments.algo_checks import check_algorithm
from sb3_fog.experiments.config import (
    ConfigError,
    EnvConfig,
    ExperimentConfig,
    ScoreConfig,
    check_value,
    read_dataclass,
    unknown_key_error,
)
from sb3_fog.experiments.limits import (
    MAX_ENVS,
    MAX_EPOCHS,
    MAX_NAME_CHARS,
    MAX_SKILLS,
    MAX_TIMESTEPS,
    MAX_TORCH_THREADS,
    SEED_LIMIT,
    check_device,
    check_machine,
    check_range,
    check_text,
)
from sb3_fog.experiments.registry import (
    HEAVY_SCORES,
    METHODS,
    REGION_NAMES,
    SCORE_METHODS,
    SCORES,
    SKILL_METHODS,
    Parameter,
    constructor_parameters,
    score_uses,
    signature_parameters,
)
from sb3_fog.registry import named_region
from sb3_fog.wrappers import FoGWrapper

#: Names that become folder names: letters, digits and ``_ . + -``.
SAFE_NAME = re.compile(r"^[A-Za-z0-9_.+-]+$")

#: ``gym.make``'s own keyword arguments (besides the env's).
_GYM_MAKE_ARGS = {name: Parameter(Any, False) for name in ("max_episode_steps", "disable_env_checker", "render_mode")}

#: FoGWrapper arguments the ``env`` section sets itself (or the runner does).
_MANAGED_WRAPPER_ARGS = (
    "env",
    "skill_dim",
    "discrete",
    "score",
    "score_every",
    "score_key",
    "state_normalization",
    "skills",
    "phi",
)


#: Numbers of the top level and of ``eval`` with their bounds: minimum, maximum and the maximum's reason.
_SEED_RANGE = (0, SEED_LIMIT - 1, " (numpy takes 32-bit seeds)")  # nor a negative one
_RANGES: dict[str, tuple[int, int | None, str]] = {
    "seed": _SEED_RANGE,
    "checkpoint_every": (0, None, ""),
    "torch_threads": (1, MAX_TORCH_THREADS, ""),
    "keep_checkpoints": (1, None, ""),
    "trajectories_per_epoch": (1, None, ""),
    "verbose": (0, None, ""),
}
_EVAL_RANGES: dict[str, tuple[int, int | None, str]] = {
    "every": (0, None, ""),
    "n_skills": (1, MAX_SKILLS, ""),
    "video_every": (0, None, ""),
    "video_skills": (1, MAX_SKILLS, ""),
    "seed": _SEED_RANGE,
}


def validate_config(config: ExperimentConfig, machine: bool = True) -> None:
    """Raise :class:`ConfigError` (naming the key) for anything that would fail once training starts.

    :param config: the config, read by :func:`~sb3_fog.experiments.config.read_config`.
    :param machine: also check that this machine can train it (its memory, the GPU it names); off
        for a run folder trained elsewhere that is only read or evaluated here.
    """
    check_text(config)  # first: the messages below quote values
    for key in ("name", "setting"):
        check_folder_name(key, getattr(config, key))
    if config.method not in METHODS:
        raise ConfigError("method", f"names an unknown method {config.method!r}; choose one of {', '.join(sorted(METHODS))}")
    _check_env(config.env, config.method)
    if config.score is not None:
        validate_score(config.score, "score")
    elif config.method in SCORE_METHODS:
        raise ConfigError("score", f"is missing: {SCORE_METHODS[config.method]}; it needs one")
    if config.env.vec_scoring and config.method == "fr_sac":
        raise ConfigError("env.vec_scoring", "cannot be used with fr_sac: its reward is the score, computed inside each env")
    if (
        config.score is not None
        and config.env.vec_env == "subproc"
        and not config.env.vec_scoring
        and any(score_uses(config.score, name) for name in HEAVY_SCORES)
    ):
        raise ConfigError(
            "env.vec_scoring",
            "must be true with a CLIP score and vec_env 'subproc' (one model in the main process, not one per env)",
        )
    check_algorithm(config)
    check_device("algo_kwargs.device", config.algo_kwargs.get("device", "auto"))
    _check_budget(config)
    _check_eval(config)
    for key, (minimum, maximum, why) in _RANGES.items():
        check_range(key, getattr(config, key), minimum, maximum, why)
    if machine:
        check_machine(config)  # last: it builds the env once, for its spaces


def check_folder_name(key: str, name: str) -> None:
    """Refuse a name that cannot name a folder everywhere: too long, or other than letters, digits and ``_ . + -``."""
    if len(name) > MAX_NAME_CHARS:
        raise ConfigError(key, f"is {len(name):,} characters long; at most {MAX_NAME_CHARS} (it names folders)")
    if not SAFE_NAME.match(name):
        raise ConfigError(key, f"must use only letters, digits and _ . + - (it names folders), got {name!r}")


def _check_env(env: EnvConfig, method: str) -> None:
    if env.id not in gym.registry:
        known = sorted(env_id for env_id in gym.registry if env_id.startswith("sb3_fog/"))
        raise ConfigError("env.id", f"names an unregistered env {env.id!r}; sb3_fog's ids: {', '.join(known)}")
    if env.id not in LAYOUTS:
        raise ConfigError(
            "env.id", f"{env.id!r} has no state layout for the evaluation metrics; use one of {', '.join(sorted(LAYOUTS))}"
        )
    for key, maximum in (("skill_dim", MAX_SKILLS), ("score_every", None), ("n_envs", MAX_ENVS)):
        check_range(f"env.{key}", getattr(env, key), 1, maximum)
    if env.discrete and env.skill_dim < 2:
        raise ConfigError("env.skill_dim", "must be >= 2 with discrete skills (one-hots)")
    if env.score_key is not None and method not in SKILL_METHODS:
        raise ConfigError("env.score_key", f"has no use with {method}: its ScoreReward scores the observation")
    if env.state_normalization is not None:
        if env.state_normalization != "preset":
            raise ConfigError("env.state_normalization", f"must be 'preset' or null, got {env.state_normalization!r}")
        if method not in SKILL_METHODS:
            raise ConfigError("env.state_normalization", f"has no use with {method}: it trains on raw states")
        if env.id not in STATE_STATISTICS:
            raise ConfigError(
                "env.state_normalization",
                f"no preset statistics for {env.id!r} (known: {', '.join(sorted(STATE_STATISTICS))})",
            )
    if env.vec_env not in ("dummy", "subproc"):
        raise ConfigError("env.vec_env", f"must be 'dummy' or 'subproc', got {env.vec_env!r}")
    _check_env_kwargs(env)
    if env.wrapper_kwargs and method not in SKILL_METHODS:
        raise ConfigError("env.wrapper_kwargs", f"has no use with {method}: it trains on ScoreReward, not FoGWrapper")
    parameters, _ = signature_parameters(FoGWrapper.__init__, skip=("self", *_MANAGED_WRAPPER_ARGS))
    for name, value in env.wrapper_kwargs.items():
        key = f"env.wrapper_kwargs.{name}"
        if name in _MANAGED_WRAPPER_ARGS:
            where = f"use 'env.{name}'" if name not in ("env", "skills", "phi") else "it is built by the runner"
            raise ConfigError(key, f"is set by the env section: {where}")
        if name not in parameters:
            raise unknown_key_error(key, name, parameters, what=" (not a FoGWrapper argument)")
        check_value(key, value, parameters[name].annotation)


def _check_env_kwargs(env: EnvConfig) -> None:
    """``env.kwargs`` against ``gym.make``'s own arguments and the env's constructor (where it can be
    followed: pixel envs pass unknown keywords on to their base env, which is not checked here)."""
    steps = env.kwargs.get("max_episode_steps")
    if steps is not None:
        check_value("env.kwargs.max_episode_steps", steps, int)
        if steps < 1:
            raise ConfigError("env.kwargs.max_episode_steps", f"must be >= 1, got {steps}")
    spec = gym.spec(env.id)
    with gl_errors_as_backend_errors():  # loading a MuJoCo env's class imports mujoco, which reads MUJOCO_GL
        creator = load_env_creator(spec.entry_point) if isinstance(spec.entry_point, str) else spec.entry_point
    parameters, takes_more = constructor_parameters(creator)
    known = {**parameters, **_GYM_MAKE_ARGS}
    for name, value in env.kwargs.items():
        key = f"env.kwargs.{name}"
        if name not in known:
            if takes_more:
                continue
            raise unknown_key_error(key, name, known, what=f" (neither a gym.make argument nor one of {spec.entry_point})")
        check_value(key, value, known[name].annotation)


def validate_score(score: ScoreConfig, key: str) -> None:
    """Check a score section (recursively for ``noisy``) without building the score."""
    if score.name not in SCORES:
        raise ConfigError(f"{key}.name", f"names an unknown score {score.name!r}; choose one of {', '.join(sorted(SCORES))}")
    entry = SCORES[score.name]
    parameters = entry.parameters()
    for name, value in score.kwargs.items():
        if name not in parameters:
            raise unknown_key_error(
                f"{key}.kwargs.{name}", name, parameters, what=f" (not an argument of score {score.name!r})"
            )
        if not (score.name == "noisy" and name == "score"):
            check_value(f"{key}.kwargs.{name}", value, parameters[name].annotation)
        if name == "device":  # CLIP's and the instruction networks': torch must know it
            check_device(f"{key}.kwargs.device", value)
    for name, parameter in parameters.items():
        if parameter.required and name not in score.kwargs:
            raise ConfigError(f"{key}.kwargs.{name}", f"is missing (score {score.name!r} needs it)")
    entry.check(score.kwargs, f"{key}.kwargs")
    if score.name == "noisy":
        inner = read_dataclass(ScoreConfig, score.kwargs["score"], f"{key}.kwargs.score.")
        validate_score(inner, f"{key}.kwargs.score")


def episode_length(config: ExperimentConfig) -> int | None:
    """Steps per episode: ``env.kwargs.max_episode_steps`` or the registered time limit."""
    steps = config.env.kwargs.get("max_episode_steps")
    return int(steps) if steps is not None else gym.spec(config.env.id).max_episode_steps


def budget_timesteps(config: ExperimentConfig) -> int:
    """The budget in env steps: ``total_timesteps``, or ``epochs`` x trajectories per epoch x episode length."""
    if config.total_timesteps is not None:
        return int(config.total_timesteps)
    length = episode_length(config)
    assert config.epochs is not None and length is not None  # checked by validate_config
    return int(config.epochs) * config.trajectories_per_epoch * length


def _check_budget(config: ExperimentConfig) -> None:
    if (config.epochs is None) == (config.total_timesteps is None):
        both = config.epochs is not None
        raise ConfigError(
            "total_timesteps" if both else "epochs",
            "and 'epochs' are both set: give one budget"
            if both
            else "is missing: set 'epochs' or 'total_timesteps' (the configs under configs/ set the budget in their "
            "profiles: --profile cpu or --profile paper)",
        )
    key = "epochs" if config.epochs is not None else "total_timesteps"
    check_range(key, getattr(config, key), 1, MAX_EPOCHS if key == "epochs" else MAX_TIMESTEPS)
    if key == "epochs" and episode_length(config) is None:
        raise ConfigError(
            "epochs",
            f"cannot be counted in steps: {config.env.id} has no time limit; "
            "set env.kwargs.max_episode_steps or total_timesteps",
        )
    if budget_timesteps(config) > MAX_TIMESTEPS:
        raise ConfigError(key, f"makes a budget of {budget_timesteps(config):,} env steps; at most {MAX_TIMESTEPS:,}")


def _check_eval(config: ExperimentConfig) -> None:
    evaluation = config.eval
    for key, (minimum, maximum, why) in _EVAL_RANGES.items():
        if getattr(evaluation, key) is not None:  # eval.seed: None is 1000 + the run's seed
            check_range(f"eval.{key}", getattr(evaluation, key), minimum, maximum, why)
    if evaluation.region is not None:
        if evaluation.region not in REGION_NAMES:
            raise ConfigError(
                "eval.region", f"names an unknown region {evaluation.region!r}; choose one of {', '.join(REGION_NAMES)}"
            )
        try:
            named_region(evaluation.region, LAYOUTS[config.env.id])
        except ValueError as error:
            raise ConfigError("eval.region", f"does not fit {config.env.id}: {error}") from error
