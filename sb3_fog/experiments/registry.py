"""The names a config can use: scores and evaluation regions, with light checks of their arguments.

A config's ``method`` names a record of :data:`sb3_fog.registry.METHODS`, the one table of methods.

Nothing here builds a heavy object: a ``clip`` score's arguments are checked (intentions, mode,
precision) without loading CLIP, so that every config validates on a machine without weights.
"""

from __future__ import annotations

import inspect
import typing
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from stable_baselines3.common.base_class import BaseAlgorithm

from sb3_fog.dodont import make_instruction_score
from sb3_fog.evaluation.metrics import REGIONS
from sb3_fog.experiments.config import ConfigError, ScoreConfig
from sb3_fog.registry import READY_SCORES
from sb3_fog.scores import (
    CLIPScore,
    NoisyScore,
    Score,
    halfcheetah_run_minus_flip,
    pixel_cheetah_left_floor,
    pixel_cheetah_right_floor,
    pixel_point_north_floor,
)
from sb3_fog.scores.clip import PRECISIONS
from sb3_fog.scores.image_text import MODES, as_intentions

# ---------------------------------------------------------------------------------------- methods
# A config's method is a record of sb3_fog.registry.METHODS (class, skills or not, score needed).

#: Constructor arguments the runner sets itself, and where a config sets them instead.
RESERVED_ALGO_KWARGS: dict[str, str] = {
    "policy": "set it with the top-level key 'policy'",
    "env": "the runner builds the env from the 'env' section",
    "seed": "set it with the top-level key 'seed'",
    "tensorboard_log": "the runner logs to OUT/tb",
    "verbose": "set it with the top-level key 'verbose'",
    "_init_setup_model": "it is internal to SB3",
}


@dataclass(frozen=True)
class Parameter:
    """A constructor parameter: its annotation (``Any`` when unknown) and whether it has a default."""

    annotation: Any
    required: bool


def signature_parameters(function: Callable[..., Any], skip: tuple[str, ...] = ("self",)) -> tuple[dict[str, Parameter], bool]:
    """The named parameters of ``function`` and whether it also takes ``**kwargs``."""
    signature = inspect.signature(function)
    try:
        hints = typing.get_type_hints(function)
    except Exception:  # an annotation that does not resolve: check names only
        hints = {}
    parameters = {}
    var_keyword = False
    for name, parameter in signature.parameters.items():
        if parameter.kind is inspect.Parameter.VAR_KEYWORD:
            var_keyword = True
        elif parameter.kind is not inspect.Parameter.VAR_POSITIONAL and name not in skip:
            parameters[name] = Parameter(hints.get(name, Any), parameter.default is inspect.Parameter.empty)
    return parameters, var_keyword


def constructor_parameters(creator: Callable[..., Any]) -> tuple[dict[str, Parameter], bool]:
    """Every keyword ``creator(...)`` accepts, and whether it takes any keyword besides (``**kwargs``
    that end nowhere this can follow).

    A class contributes its ``__init__``'s parameters, and its bases' where it passes ``**kwargs`` on
    (FR-SAC, SB3's policies, Gymnasium's MuJoCo envs); a function its own.

    :param creator: a class or a function.
    :return: the named parameters, and ``True`` when unknown keywords cannot be ruled out.
    """
    if not isinstance(creator, type):
        return signature_parameters(creator)
    parameters: dict[str, Parameter] = {}
    for klass in creator.__mro__:
        if klass is object or "__init__" not in vars(klass):
            continue
        own, var_keyword = signature_parameters(vars(klass)["__init__"])
        for name, parameter in own.items():
            parameters.setdefault(name, parameter)
        if not var_keyword:
            return parameters, False
    return parameters, True  # **kwargs kept for something else (a wrapped base env): anything may be meant


def constructor_default(cls: type, name: str) -> Any:
    """The default of the keyword ``name`` in the first ``__init__`` of ``cls``'s MRO that takes it (``None``: none does)."""
    for klass in cls.__mro__:
        init: Callable[..., Any] | None = vars(klass).get("__init__")
        if init is not None and name in inspect.signature(init).parameters:
            return inspect.signature(init).parameters[name].default
    return None


def torch_module_class(name: str) -> type | None:
    """The ``torch.nn`` class a config names (``"ReLU"``, ``"nn.ReLU"``, ``"torch.nn.ReLU"``), or ``None``."""
    import torch.nn

    found = getattr(torch.nn, name.removeprefix("torch.").removeprefix("nn."), None)
    return found if isinstance(found, type) and issubclass(found, torch.nn.Module) else None


def policy_names(cls: type[BaseAlgorithm]) -> list[str]:
    """The policy aliases ``cls`` knows (``MlpPolicy``, ``MultiInputPolicy``, ...)."""
    return sorted(cls.policy_aliases)


# ----------------------------------------------------------------------------------------- scores
def clip_intentions(value: Any) -> list[tuple[str, str]]:
    """YAML intentions -> pairs: one ``[desirable, undesirable]`` pair or a list of them (AND)."""
    if isinstance(value, (list, tuple)) and len(value) == 2 and all(isinstance(text, str) for text in value):
        value = [value]
    if not isinstance(value, (list, tuple)):
        raise ValueError(f"give [desirable, undesirable] texts or a list of such pairs, got {value!r}")
    pairs = [tuple(pair) if isinstance(pair, list) else pair for pair in value]
    return [tuple(intention) for intention in as_intentions(pairs)]  # type: ignore[arg-type]


def make_clip_score(intentions: Any, **kwargs: Any) -> CLIPScore:
    """:class:`sb3_fog.scores.CLIPScore` from YAML intentions (loads the CLIP model)."""
    return CLIPScore(clip_intentions(intentions), **kwargs)


def make_llm_file_score(
    path: str, alpha: float | None = None, name: str | None = None, timeout: float = 10.0, allow_unconfined: bool = False
) -> Score:
    """A reviewed LLM-written score file (:func:`sb3_fog.llm.load_score_file`), run in a confined worker.

    ``timeout``: wall-clock seconds one batch may take before training stops with a ScoreError.
    ``allow_unconfined``: run it even where the worker lacks a required layer (docs/scores.md).
    """
    from sb3_fog.llm import load_score_file  # the llm package is only needed for this score

    return load_score_file(path, alpha=alpha, name=name, timeout=timeout, allow_unconfined=allow_unconfined)


def make_noisy_score(
    score: dict[str, Any], flip_probability: float, alpha: float | None = None, seed: int | None = None
) -> Score:
    """:class:`sb3_fog.scores.NoisyScore` around the score config ``score`` (the paper's noise ablation)."""
    return NoisyScore(build_score(ScoreConfig(**score), seed=seed), flip_probability=flip_probability, alpha=alpha, seed=seed)


def _check_alpha(kwargs: dict[str, Any], key: str) -> None:
    alpha = kwargs.get("alpha")
    if isinstance(alpha, (int, float)) and not 0.0 <= alpha <= 1.0:
        raise ConfigError(f"{key}.alpha", f"must be in [0, 1], got {alpha}")


def _check_mode(kwargs: dict[str, Any], key: str) -> None:
    """alpha, and the binary / softmax ``mode`` and its ``temperature`` (CLIP and its floor stand-in)."""
    _check_alpha(kwargs, key)
    if kwargs.get("mode", "binary") not in MODES:
        raise ConfigError(f"{key}.mode", f"must be one of {', '.join(MODES)}, got {kwargs['mode']!r}")
    temperature = kwargs.get("temperature")
    if isinstance(temperature, (int, float)) and not temperature > 0:
        raise ConfigError(f"{key}.temperature", f"must be > 0, got {temperature}")


def _check_clip(kwargs: dict[str, Any], key: str) -> None:
    _check_mode(kwargs, key)
    try:
        clip_intentions(kwargs.get("intentions"))
    except ValueError as error:
        raise ConfigError(f"{key}.intentions", f"is not valid: {error}") from error
    if kwargs.get("precision", "fp32") not in PRECISIONS:
        raise ConfigError(f"{key}.precision", f"must be one of {', '.join(PRECISIONS)}, got {kwargs['precision']!r}")


def _check_path(kwargs: dict[str, Any], key: str) -> None:
    path = kwargs.get("path")
    if isinstance(path, str) and not Path(path).is_file():
        raise ConfigError(f"{key}.path", f"names no file: {path} (relative paths are read from the working directory)")


def _check_llm_file(kwargs: dict[str, Any], key: str) -> None:
    _check_alpha(kwargs, key)
    _check_path(kwargs, key)
    timeout = kwargs.get("timeout")
    if isinstance(timeout, (int, float)) and not timeout > 0:
        raise ConfigError(f"{key}.timeout", f"must be > 0 seconds, got {timeout}")
    if not isinstance(kwargs.get("allow_unconfined", False), bool):
        raise ConfigError(f"{key}.allow_unconfined", f"must be true or false, got {kwargs['allow_unconfined']!r}")


def _check_noisy(kwargs: dict[str, Any], key: str) -> None:
    _check_alpha(kwargs, key)
    probability = kwargs.get("flip_probability")
    if isinstance(probability, (int, float)) and not 0.0 <= probability <= 1.0:
        raise ConfigError(f"{key}.flip_probability", f"must be in [0, 1], got {probability}")


@dataclass(frozen=True)
class ScoreEntry:
    """A score name: its factory, the callable whose signature lists its arguments, and a light check.

    :param factory: builds the score from the config's ``kwargs``.
    :param signature: whose parameters the ``kwargs`` are checked against.
    :param check: raises :class:`ConfigError` for bad values; builds nothing.
    :param skip: parameters of ``signature`` a config cannot give.
    """

    factory: Callable[..., Score]
    signature: Callable[..., Any]
    check: Callable[[dict[str, Any], str], None] = _check_alpha
    skip: tuple[str, ...] = ("self",)

    def parameters(self) -> dict[str, Parameter]:
        return signature_parameters(self.signature, skip=self.skip)[0]


SCORES: dict[str, ScoreEntry] = {
    # the ready state scores of sb3_fog.registry
    **{name: ScoreEntry(factory, factory) for name, factory in READY_SCORES.items()},
    # METRA+'s hand-written reward on HalfCheetah, r_run - r_flip clipped to [0, 1] (rescaled: true, the old one)
    "halfcheetah_run_minus_flip": ScoreEntry(halfcheetah_run_minus_flip, halfcheetah_run_minus_flip),
    # DoDont's frozen instruction network, from sb3-fog dodont train
    "dodont_instruction": ScoreEntry(make_instruction_score, make_instruction_score, _check_path),
    # the CPU stand-in for CLIP on the pixel cheetah's floor colours (sb3_fog/scores/floor_colour.py)
    "pixel_cheetah_left_floor": ScoreEntry(pixel_cheetah_left_floor, pixel_cheetah_left_floor, _check_mode),
    "pixel_cheetah_right_floor": ScoreEntry(pixel_cheetah_right_floor, pixel_cheetah_right_floor, _check_mode),
    # the same stand-in on the point seen from above (sb3_fog/PixelPointFloor-v0): stay on the north half's floor
    "pixel_point_north_floor": ScoreEntry(pixel_point_north_floor, pixel_point_north_floor, _check_mode),
    # model and tokenizer are Python objects, not config values
    "clip": ScoreEntry(make_clip_score, CLIPScore.__init__, _check_clip, skip=("self", "model", "tokenizer")),
    "llm_file": ScoreEntry(make_llm_file_score, make_llm_file_score, _check_llm_file),
    "noisy": ScoreEntry(make_noisy_score, make_noisy_score, _check_noisy),
}

#: Scores that cost a model (load once, in the main process).
HEAVY_SCORES = ("clip",)


def score_uses(score: Any, name: str) -> bool:
    """Whether the score config ``score`` (a ScoreConfig or dict) is or wraps a score named ``name``."""
    while score is not None:
        score_name = score["name"] if isinstance(score, dict) else score.name
        kwargs = score.get("kwargs", {}) if isinstance(score, dict) else score.kwargs
        if score_name == name:
            return True
        score = kwargs.get("score") if score_name == "noisy" else None
    return False


def build_score(config: Any, seed: int | None = None) -> Score | None:
    """Build the score of a :class:`~sb3_fog.experiments.config.ScoreConfig` (``None``: no score).

    :param config: the score section.
    :param seed: default seed of a ``noisy`` score's flips (the run's seed).
    """
    if config is None:
        return None
    kwargs = dict(config.kwargs)
    if config.name == "noisy":
        kwargs.setdefault("seed", seed)
    return SCORES[config.name].factory(**kwargs)


# ---------------------------------------------------------------------------------------- regions
REGION_NAMES: tuple[str, ...] = tuple(sorted(REGIONS))
