"""What the ``env`` section names beyond ``gym.make``: the module that registers the id, the state
layout, and the state statistics (given, preset, or computed from random rollouts).

An env that sb3_fog does not ship::

    env:
      module: my_package.envs          # imported first: it registers own/Walker-v0
      id: own/Walker-v0                # or id: my_package.envs:own/Walker-v0 (Gymnasium's form), no module
      layout: {position_dims: [0, 1]}  # sb3_fog.envs.StateLayout's keys: obs[0] = x, obs[1] = y
      state_normalization: computed    # or {mean: [...], std: [...]}, or preset, or null

A module may give its env a record itself (``sb3_fog.envs.ENV_RECORDS[id] = EnvRecord(layout=...,
statistics=...)``); the config then needs neither key (``preset`` finds the statistics). ``computed`` statistics are computed once, when a run starts
(:func:`with_run_statistics`), and recorded as ``{mean, std}`` in the run folder's ``config.yaml``,
so that ``eval``, ``gallery`` and ``--resume`` use the same ones.
"""

from __future__ import annotations

import dataclasses
import importlib
import os
import re
import sys
from typing import Any

from sb3_fog.envs import ENV_RECORDS, EnvRecord, StateLayout
from sb3_fog.envs.records import env_layout
from sb3_fog.envs.statistics import compute_state_statistics
from sb3_fog.experiments.config import ConfigError, EnvConfig, ExperimentConfig, read_dataclass

#: A dotted Python module name (``my_package.envs``).
MODULE_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*$")
#: ``state_normalization: computed``'s rollouts when the config does not say: as the presets were computed.
COMPUTED_DEFAULTS: dict[str, int] = {"n_rollouts": 10_000, "rollout_length": 50, "seed": 0}

#: Env ids whose record's layout came from a config's ``env.layout`` (a later config may replace it).
_CONFIG_LAYOUTS: set[str] = set()


def env_modules(env: EnvConfig) -> list[tuple[str, str]]:
    """The modules to import before the env is made, each with the config key that names it."""
    modules = [("env.module", env.module)] if env.module is not None else []
    if ":" in env.id:
        modules.append(("env.id", env.id.partition(":")[0]))
    return modules


def import_env_modules(env: EnvConfig) -> None:
    """Import the modules the env section names (a second import is a dictionary look-up).

    The working directory is searched too, as ``python -m`` does (the ``sb3-fog`` script's path lacks it).

    :raises ConfigError: a name that is no module name, or a module that fails to import (in one line).
    """
    for key, module in env_modules(env):
        if not MODULE_NAME.match(module):
            raise ConfigError(key, f"must name a Python module (dotted names, e.g. my_package.envs), got {module!r}")
        if "" not in sys.path and os.getcwd() not in sys.path:
            sys.path.append(os.getcwd())
        try:
            importlib.import_module(module)
        except Exception as error:  # the user's module may fail any way: say how, in one line
            reason = " ".join(str(error).split()) or "(no message)"
            raise ConfigError(key, f"names a module that does not import: {module}: {type(error).__name__}: {reason}") from error


def registered_id(env: EnvConfig) -> str:
    """The id in Gymnasium's registry: ``env.id`` without its ``module:`` part."""
    return env.id.rpartition(":")[2]


def config_layout(env: EnvConfig) -> StateLayout | None:
    """``env.layout`` read as a :class:`StateLayout` (its keys and types checked), or ``None``.

    :raises ConfigError: an unknown or missing key, or a value of the wrong type (naming it).
    """
    if env.layout is None:
        return None
    layout: StateLayout = read_dataclass(StateLayout, env.layout, "env.layout.")
    return dataclasses.replace(layout, position_dims=tuple(layout.position_dims))  # YAML gives a list


def shipped_layout(env: EnvConfig) -> StateLayout | None:
    """The layout of the env's record from sb3_fog (or the env's module), not one that a config gave."""
    env_id = registered_id(env)
    record = ENV_RECORDS.get(env_id)
    return None if env_id in _CONFIG_LAYOUTS or record is None else record.layout


def state_layout(env: EnvConfig) -> StateLayout:
    """Where the metrics find position and pitch: ``env.layout``, else the layout of the env's record.

    :raises KeyError: neither is there (validation refuses such a config first).
    """
    return config_layout(env) or env_layout(registered_id(env))


def prepare_env(env: EnvConfig) -> None:
    """Import the env's modules and put ``env.layout`` into the env's record (:data:`~sb3_fog.envs.ENV_RECORDS`).

    Code outside the experiments (``sb3-fog eval``, the gallery, :func:`sb3_fog.envs.layout_of`, the
    ready scores' :func:`sb3_fog.envs.coordinates.state_coordinates_of`) finds a layout by env id, as
    Gymnasium finds the env: registering it lets them read the run's. Every process that makes the
    env calls this (the builders do).
    A layout that sb3_fog or the env's module registered is never replaced (validation refuses a
    config that contradicts it); one that an earlier config gave is.

    :param env: a validated env section.
    """
    import_env_modules(env)
    layout = config_layout(env)
    if layout is None or shipped_layout(env) is not None:
        return
    env_id = registered_id(env)
    # a module's record may hold statistics without a layout: keep them
    ENV_RECORDS[env_id] = dataclasses.replace(ENV_RECORDS.get(env_id, EnvRecord()), layout=layout)
    _CONFIG_LAYOUTS.add(env_id)


def computed_settings(env: EnvConfig) -> dict[str, Any] | None:
    """The rollouts of ``state_normalization: computed`` (``{computed: {...}}``), defaults filled in, or ``None``."""
    value = env.state_normalization
    if value == "computed":
        return dict(COMPUTED_DEFAULTS)
    if isinstance(value, dict) and set(value) == {"computed"}:
        given = value["computed"]  # validation refuses anything but a mapping or null
        return {**COMPUTED_DEFAULTS, **(given if isinstance(given, dict) else {})}
    return None


def computed_statistics(env: EnvConfig) -> dict[str, list[float]]:
    """The ``{mean, std}`` of ``computed_settings(env)``'s random rollouts of the env, made with ``env.kwargs``."""
    settings = computed_settings(env)
    assert settings is not None  # called for a computed state_normalization only
    import_env_modules(env)
    statistics = compute_state_statistics(registered_id(env), make_kwargs=env.kwargs, **settings)
    return {"mean": list(statistics.mean), "std": list(statistics.std)}


def with_run_statistics(config: ExperimentConfig, recorded: Any = None) -> ExperimentConfig:
    """``config`` with ``computed`` statistics replaced by numbers: those a run recorded, else new ones.

    :param config: a validated config.
    :param recorded: the ``env.state_normalization`` of the run folder's ``config.yaml``, when resuming:
        a ``{mean, std}`` mapping is taken as it is (the run goes on with the statistics it began with).
    """
    if computed_settings(config.env) is None:
        return config
    if isinstance(recorded, dict) and set(recorded) == {"mean", "std"}:
        statistics = recorded
    else:
        statistics = computed_statistics(config.env)
    return dataclasses.replace(config, env=dataclasses.replace(config.env, state_normalization=statistics))
