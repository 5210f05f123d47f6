"""The validating entry points: read a config (a mapping or a YAML file with profiles and
overrides) and run the semantic checks of :mod:`sb3_fog.experiments.validation` on it.

Their own module so that imports point one way: ``config`` (schema) <- ``validation`` (which needs
the registry and so the algorithms) <- ``loading``.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from sb3_fog.experiments.config import (
    ExperimentConfig,
    apply_overrides,
    load_yaml,
    parse_assignment,
    read_config,
    resolve_profile,
)
from sb3_fog.experiments.validation import validate_config


def config_from_dict(data: Mapping[str, Any], validate: bool = True, machine: bool = True) -> ExperimentConfig:
    """Build an :class:`ExperimentConfig` from a mapping (no ``profiles``) and validate it.

    :param data: the config's keys.
    :param validate: also run the semantic checks (env id, score, method, algorithm arguments, sizes).
    :param machine: with ``validate``, also check that this machine can train it (memory, GPU index).
    :raises ConfigError: naming the key at fault.
    """
    config = read_config(data)
    if validate:
        validate_config(config, machine=machine)
    return config


def load_config(
    path: str | Path,
    profile: str | None = None,
    overrides: Iterable[str] | Mapping[str, Any] = (),
    validate: bool = True,
) -> ExperimentConfig:
    """Read a YAML config, apply ``profile`` and the ``key=value`` ``overrides``, and validate it.

    Example::

        config = load_config("configs/halfcheetah_noflip.yaml", profile="cpu", overrides=["seed=1"])

    :param path: the YAML file.
    :param profile: a key of the file's ``profiles`` (``cpu``, ``paper``), or ``None`` for the base values.
    :param overrides: ``"key=value"`` strings (values are YAML) or a mapping of dotted keys.
    :param validate: run the semantic checks too (no env, score or model is built).
    :raises ConfigError: naming the key at fault.
    """
    data = resolve_profile(load_yaml(path), profile, source=f" in {path}")
    if not isinstance(overrides, Mapping):
        overrides = [parse_assignment(text) for text in overrides]
    data = apply_overrides(data, overrides, source=" (--set)")
    return config_from_dict(data, validate=validate)
