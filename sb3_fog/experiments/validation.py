"""Semantic checks of an :class:`~sb3_fog.experiments.config.ExperimentConfig`, before anything is built.

The schema (unknown keys, types, missing keys) is checked when the dataclasses are read; this
module checks what the names mean: the env id is registered and has a state layout, the score and
method exist and their arguments match their signatures, the budget can be counted in env steps;
and the sizes (:mod:`sb3_fog.experiments.limits`): seeds numpy takes, skill spaces, budgets and text
within bounds, devices torch knows, and a replay buffer and networks that fit this machine's memory.
"""

from __future__ import annotations

import math
import re
from typing import Any

import gymnasium as gym
from gymnasium import spaces
from gymnasium.envs.registration import load_env_creator

import sb3_fog.envs  # noqa: F401  (registers the sb3_fog/ ids)
from sb3_fog.envs import LAYOUTS, StateLayout
from sb3_fog.envs.rendering import gl_errors_as_backend_errors
from sb3_fog.envs.statistics import STATE_STATISTICS
from sb3_fog.evaluation.metrics import named_region
from sb3_fog.experiments.algo_checks import check_algorithm
from sb3_fog.experiments.config import (
    ConfigError,
    EnvConfig,
    ExperimentConfig,
    ScoreConfig,
    check_value,
    read_dataclass,
    shortened,
    unknown_key_error,
)
from sb3_fog.experiments.env_section import (
    COMPUTED_DEFAULTS,
    computed_settings,
    config_layout,
    import_env_modules,
    registered_id,
    shipped_layout,
    state_layout,
)
from sb3_fog.experiments.limits import (
    MAX_ENVS,
    MAX_EPOCHS,
    MAX_NAME_CHARS,
    MAX_SKILLS,
    MAX_STATISTICS_STEPS,
    MAX_TIMESTEPS,
    MAX_TORCH_THREADS,
    SEED_LIMIT,
    check_device,
    check_machine,
    check_range,
    check_text,
    env_spaces,
)
from sb3_fog.experiments.registry import (
    HEAVY_SCORES,
    REGION_NAMES,
    SCORES,
    Parameter,
    constructor_parameters,
    score_uses,
)
from sb3_fog.registry import METHODS, method_names

#: Names that become folder names: letters, digits and ``_ . + -``.
SAFE_NAME = re.compile(r"^[A-Za-z0-9_.+-]+$")

#: ``gym.make``'s own keyword arguments (besides the env's).
_GYM_MAKE_ARGS = {name: Parameter(Any, False) for name in ("max_episode_steps", "disable_env_checker", "render_mode")}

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
    spec = METHODS.get(config.method)
    if spec is None or not spec.configurable:
        raise ConfigError(
            "method", f"names an unknown method {config.method!r}; choose one of {', '.join(method_names(configurable=True))}"
        )
    _check_env(config.env, config.method)
    if config.score is not None:
        validate_score(config.score, "score")
    elif spec.needs_score is not None:
        raise ConfigError("score", f"is missing: {spec.needs_score}; it needs one")
    if config.env.vec_scoring and not spec.learns_skills:
        raise ConfigError(
            "env.vec_scoring",
            f"cannot be used with {config.method}: its reward is the score, computed inside each env (ScoreReward)",
        )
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
    import_env_modules(env)  # first: the module registers the id
    env_id = registered_id(env)
    if env_id not in gym.registry:
        known = sorted(name for name in gym.registry if name.startswith("sb3_fog/"))
        raise ConfigError(
            "env.id",
            f"names an unregistered env {env_id!r}; sb3_fog's ids: {', '.join(known)} "
            "(your own env: name the module that registers it in env.module)",
        )
    _check_layout(env)
    for key, maximum in (("skill_dim", MAX_SKILLS), ("score_every", None), ("n_envs", MAX_ENVS)):
        check_range(f"env.{key}", getattr(env, key), 1, maximum)
    if env.discrete and env.skill_dim < 2:
        raise ConfigError("env.skill_dim", "must be >= 2 with discrete skills (one-hots)")
    learns_skills = METHODS[method].learns_skills
    if env.score_key is not None and not learns_skills:
        raise ConfigError("env.score_key", f"has no use with {method}: its ScoreReward scores the observation")
    _check_state_normalization(env, method)
    if env.vec_env not in ("dummy", "subproc"):
        raise ConfigError("env.vec_env", f"must be 'dummy' or 'subproc', got {env.vec_env!r}")
    _check_env_kwargs(env)
    if env.wrapper_kwargs:  # the key stays so that the config files of older runs (all "{}") load
        raise ConfigError(
            "env.wrapper_kwargs",
            "must be empty: every method trains on a SkillEnv built from the env section and relabels rewards with "
            "its own phi (FoGWrapper's other arguments serve the stock-SAC path only)",
        )
    _check_fits_observation(env)


def _check_layout(env: EnvConfig) -> None:
    """``env.layout``, or the layout sb3_fog (or the env's module) has for the id: one is needed."""
    layout, shipped, env_id = config_layout(env), shipped_layout(env), registered_id(env)
    if layout is None:
        if shipped is None:
            raise ConfigError(
                "env.id",
                f"names {env_id!r}, which has no state layout for the evaluation metrics: give env.layout (e.g. "
                "{position_dims: [0, 1]} for obs[0] = x, obs[1] = y), or use one of "
                f"{', '.join(sorted(name for name in LAYOUTS if name.startswith('sb3_fog/')))}",
            )
        return
    if shipped is not None and layout != shipped:
        raise ConfigError("env.layout", f"contradicts {env_id}'s own layout {shipped} (sb3_fog.envs.LAYOUTS): remove it")
    dims = layout.position_dims
    if not 1 <= len(dims) <= 2:
        raise ConfigError("env.layout.position_dims", f"must hold 1 or 2 indices (x, or x and y), got {list(dims)}")
    if len(set(dims)) != len(dims):
        raise ConfigError("env.layout.position_dims", f"names one index twice: {list(dims)}")
    for key, index in _layout_indices(layout):
        check_range(key, index, 0)


def _layout_indices(layout: StateLayout) -> list[tuple[str, int]]:
    """The state indices a layout reads, each with its config key."""
    indices = [("env.layout.position_dims", index) for index in layout.position_dims]
    return indices + ([("env.layout.pitch_dim", layout.pitch_dim)] if layout.pitch_dim is not None else [])


def _check_state_normalization(env: EnvConfig, method: str) -> None:
    value, key = env.state_normalization, "env.state_normalization"
    if value is None:
        return
    if value not in ("preset", "computed") and not isinstance(value, dict):
        raise ConfigError(key, f"must be preset, computed, {{mean: [...], std: [...]}} or null, got {value!r}")
    if not METHODS[method].learns_skills:
        raise ConfigError(key, f"has no use with {method}: it trains on raw states")
    if value == "preset":
        if registered_id(env) not in STATE_STATISTICS:
            raise ConfigError(
                key,
                f"no preset statistics for {registered_id(env)!r} (known: {', '.join(sorted(STATE_STATISTICS))}); "
                "give {mean: [...], std: [...]} or computed",
            )
    elif isinstance(value, dict) and set(value) == {"mean", "std"}:
        _check_statistics(value["mean"], value["std"])
    elif computed_settings(env) is None:  # a mapping of other keys
        raise ConfigError(key, f"as a mapping takes mean and std, or computed; got the keys {', '.join(map(str, value))}")
    elif isinstance(value, dict):
        _check_computed(value["computed"])


def _check_statistics(mean: Any, std: Any) -> None:
    """Given statistics: lists of finite numbers, of one length, every std > 0."""
    for name, values in (("mean", mean), ("std", std)):
        key = f"env.state_normalization.{name}"
        if not isinstance(values, list) or not values or not _all_numbers(values):
            raise ConfigError(key, f"must be a list of numbers, one per state dimension, got {shortened(repr(values))}")
        bad = next((index for index, number in enumerate(values) if not math.isfinite(number)), None)
        if bad is not None:
            raise ConfigError(key, f"must be finite numbers; index {bad} is {values[bad]}")
    if len(mean) != len(std):
        raise ConfigError(
            "env.state_normalization.std", f"has {len(std)} values but mean has {len(mean)}: one each per state dimension"
        )
    bad = next((index for index, number in enumerate(std) if number <= 0), None)
    if bad is not None:
        raise ConfigError("env.state_normalization.std", f"must be > 0 (it divides the state); index {bad} is {std[bad]}")


def _all_numbers(values: list[Any]) -> bool:
    return all(isinstance(value, (int, float)) and not isinstance(value, bool) for value in values)


def _check_computed(settings: Any) -> None:
    """``{computed: {n_rollouts, rollout_length, seed}}``: known keys, integers within bounds."""
    prefix = "env.state_normalization.computed"
    if settings is None:
        return
    if not isinstance(settings, dict):
        raise ConfigError(prefix, f"must be a mapping of {', '.join(COMPUTED_DEFAULTS)} (or null), got {settings!r}")
    for name, value in settings.items():
        if name not in COMPUTED_DEFAULTS:
            raise unknown_key_error(f"{prefix}.{name}", str(name), COMPUTED_DEFAULTS)
        check_value(f"{prefix}.{name}", value, int)
    merged = {**COMPUTED_DEFAULTS, **settings}
    check_range(f"{prefix}.n_rollouts", merged["n_rollouts"], 1)
    check_range(f"{prefix}.rollout_length", merged["rollout_length"], 1)
    check_range(f"{prefix}.seed", merged["seed"], *_SEED_RANGE)
    steps = merged["n_rollouts"] * merged["rollout_length"]
    if steps > MAX_STATISTICS_STEPS:
        raise ConfigError(prefix, f"makes {steps:,} random env steps; at most {MAX_STATISTICS_STEPS:,}")


def _check_fits_observation(env: EnvConfig) -> None:
    """The layout's indices and the statistics' length against the env's observation (one ``gym.make``)."""
    layout, value = config_layout(env), env.state_normalization
    reads_observation = layout is not None and layout.state_key == "state"
    given = isinstance(value, dict) and set(value) == {"mean", "std"}
    normalised = given or computed_settings(env) is not None
    found = env_spaces(env) if reads_observation or normalised else None
    if found is None:  # nothing to check, or a renderer that cannot start here
        return
    space, env_id = found[0], registered_id(env)
    if not isinstance(space, spaces.Box) or len(space.shape) != 1:
        key = "env.state_normalization" if normalised else "env.layout.state_key"
        raise ConfigError(key, f"needs a state vector as the observation; {env_id} gives {space}")
    dim = space.shape[0]
    for key, index in _layout_indices(layout) if reads_observation and layout is not None else []:
        if index >= dim:
            raise ConfigError(key, f"reads index {index}, but {env_id}'s observation has {dim} dims (0 to {dim - 1})")
    if given and len(value["mean"]) != dim:
        raise ConfigError(
            "env.state_normalization.mean", f"has {len(value['mean'])} values, but {env_id}'s observation has {dim} dims"
        )


def _check_env_kwargs(env: EnvConfig) -> None:
    """``env.kwargs`` against ``gym.make``'s own arguments and the env's constructor (where it can be
    followed: pixel envs pass unknown keywords on to their base env, which is not checked here)."""
    steps = env.kwargs.get("max_episode_steps")
    if steps is not None:
        check_value("env.kwargs.max_episode_steps", steps, int)
        if steps < 1:
            raise ConfigError("env.kwargs.max_episode_steps", f"must be >= 1, got {steps}")
    spec = gym.spec(registered_id(env))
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
    return int(steps) if steps is not None else gym.spec(registered_id(config.env)).max_episode_steps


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
            named_region(evaluation.region, state_layout(config.env))
        except ValueError as error:
            raise ConfigError("eval.region", f"does not fit {config.env.id}: {error}") from error
