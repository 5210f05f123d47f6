"""Checks of a config's algorithm section: the policy, ``algo_kwargs`` and ``policy_kwargs``, before anything is built.

Names are checked against the constructors' signatures (``inspect.signature``, following
``**kwargs`` into the bases), types against their annotations, and the values SB3 accepts without a
word and fails on later (``batch_size: -32`` fails at the first gradient step, a ``train_freq`` unit
``episodes`` when the model is built, both after the run folder is written) against their ranges.
"""

from __future__ import annotations

import re
from typing import Any

from sb3_fog.experiments.config import ConfigError, ExperimentConfig, check_value, unknown_key_error
from sb3_fog.experiments.registry import (
    RESERVED_ALGO_KWARGS,
    constructor_default,
    constructor_parameters,
    policy_names,
    torch_module_class,
)
from sb3_fog.registry import METHODS

#: ``algo_kwargs`` with the smallest value that SB3 can train with.
MINIMA: dict[str, int] = {
    "batch_size": 1,
    "buffer_size": 1,
    "learning_starts": 0,
    "gradient_steps": -1,  # -1: as many gradient steps as env steps
    "target_update_interval": 1,
    "stats_window_size": 1,
}
#: ``algo_kwargs`` that must lie in a closed interval.
INTERVALS: dict[str, tuple[float, float]] = {"tau": (0.0, 1.0), "gamma": (0.0, 1.0), "dual_slack": (0.0, float("inf"))}
#: ``algo_kwargs`` that must be > 0 when they are numbers (schedules and ``None`` are left to the constructor).
POSITIVE = ("learning_rate", "phi_learning_rate", "dual_learning_rate", "initial_lambda")
#: Policy arguments that SB3 passes itself.
_SB3_POLICY_ARGS = ("observation_space", "action_space", "lr_schedule")
_TRAIN_FREQ_UNITS = ("step", "episode")
_AUTO_ENT_COEF = re.compile(r"^auto(_\d*\.?\d+(e-?\d+)?)?$")


def check_algorithm(config: ExperimentConfig) -> None:
    """Raise :class:`ConfigError` naming the key for a bad policy, ``algo_kwargs`` or ``policy_kwargs`` entry."""
    cls = METHODS[config.method].algorithm
    if config.policy not in cls.policy_aliases:
        raise ConfigError(
            "policy",
            f"names an unknown policy {config.policy!r} for {cls.__name__}; choose one of {', '.join(policy_names(cls))}",
        )
    parameters, _ = constructor_parameters(cls)
    for name, value in config.algo_kwargs.items():
        key = f"algo_kwargs.{name}"
        if name in RESERVED_ALGO_KWARGS:
            raise ConfigError(key, f"cannot be set here: {RESERVED_ALGO_KWARGS[name]}")
        if name not in parameters:
            raise unknown_key_error(
                key, name, set(parameters) - set(RESERVED_ALGO_KWARGS), what=f" ({cls.__name__} takes no argument {name!r})"
            )
        check_value(key, value, parameters[name].annotation)
        _check_range(key, name, value)
    _check_policy_kwargs(config.algo_kwargs.get("policy_kwargs") or {}, cls.policy_aliases[config.policy])
    train_freq = config.algo_kwargs.get("train_freq", constructor_default(cls, "train_freq"))
    _check_train_freq(train_freq, config.env.n_envs)


def _check_range(key: str, name: str, value: Any) -> None:
    number = isinstance(value, (int, float)) and not isinstance(value, bool)
    if name in MINIMA and number and value < MINIMA[name]:
        raise ConfigError(key, f"must be >= {MINIMA[name]}, got {value}")
    if name in INTERVALS and number and not INTERVALS[name][0] <= value <= INTERVALS[name][1]:
        low, high = INTERVALS[name]
        raise ConfigError(key, f"must be in [{low}, {high}], got {value}")
    if name in POSITIVE and number and not value > 0:
        raise ConfigError(key, f"must be > 0, got {value}")
    if name == "phi_net_arch":
        _check_layers(key, value)
    if name == "ent_coef":
        _check_ent_coef(key, value)


def _check_ent_coef(key: str, value: Any) -> None:
    if isinstance(value, str) and not _AUTO_ENT_COEF.match(value):
        raise ConfigError(key, f"must be a number > 0, 'auto' or 'auto_<initial value>' (e.g. auto_0.01), got {value!r}")
    if isinstance(value, (int, float)) and not isinstance(value, bool) and not value > 0:
        raise ConfigError(key, f"must be > 0, got {value}")


def _check_layers(key: str, value: Any) -> None:
    """Layer widths: a list of ints >= 1 (SB3 also takes ``{pi: [...], qf: [...]}`` for ``net_arch``)."""
    lists = value.items() if isinstance(value, dict) else [("", value)]
    for part, widths in lists:
        where = f"{key}.{part}" if part else key
        if not isinstance(widths, (list, tuple)) or not all(
            isinstance(width, int) and not isinstance(width, bool) and width >= 1 for width in widths
        ):
            raise ConfigError(where, f"must be a list of layer widths (integers >= 1), got {widths!r}")


def _check_policy_kwargs(policy_kwargs: dict[str, Any], policy_class: type) -> None:
    parameters, takes_more = constructor_parameters(policy_class)
    known = set(parameters) - set(_SB3_POLICY_ARGS)
    for name, value in policy_kwargs.items():
        key = f"algo_kwargs.policy_kwargs.{name}"
        if name in _SB3_POLICY_ARGS:
            raise ConfigError(key, "is set by SB3 from the env and the learning rate")
        if name not in known:
            if takes_more:
                continue
            raise unknown_key_error(key, name, known, what=f" (not an argument of {policy_class.__name__})")
        check_value(key, value, parameters[name].annotation)
        if name.endswith("activation_fn") and isinstance(value, str) and torch_module_class(value) is None:
            raise ConfigError(key, f"names no torch.nn module class: {value!r} (e.g. ReLU, Tanh, ELU)")
        if name == "net_arch" and value is not None:
            _check_layers(key, value)
        if name == "n_critics" and isinstance(value, int) and value < 1:
            raise ConfigError(key, f"must be >= 1, got {value}")


def _check_train_freq(train_freq: Any, n_envs: int) -> None:
    key = "algo_kwargs.train_freq"
    given = train_freq
    if isinstance(train_freq, int) and not isinstance(train_freq, bool):
        train_freq = (train_freq, "step")
    if not (
        isinstance(train_freq, (list, tuple))
        and len(train_freq) == 2
        and isinstance(train_freq[0], int)
        and not isinstance(train_freq[0], bool)
        and train_freq[0] >= 1
        and train_freq[1] in _TRAIN_FREQ_UNITS
    ):
        raise ConfigError(key, f"must be a number of steps >= 1 or [n >= 1, step | episode], got {given!r}")
    if n_envs > 1 and train_freq[1] == "episode":
        raise ConfigError(
            key,
            f"is counted in episodes, which SB3 refuses with {n_envs} envs: use [episode_length, step] "
            "(each env collects one trajectory per epoch)",
        )
