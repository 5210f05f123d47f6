"""Experiment configs: YAML files in the style of the RL Zoo's hyperparameter files, read into checked dataclasses.

A config names the env (id and :class:`sb3_fog.FoGWrapper` arguments), the score (by name, see
:mod:`sb3_fog.experiments.registry`), the method (``fog``, ``metra``, ``lsd``, ``fr_sac``), the
algorithm's constructor arguments (``algo_kwargs``, passed one to one), the budget, checkpoints and
evaluation. ``profiles`` hold named sets of overrides (``cpu``, ``paper``) and ``--set key=value``
adds more; both use dotted keys and REPLACE the value at that key (no deep merge)::

    name: point_north
    method: fog
    env: {id: sb3_fog/PointNav-v0, skill_dim: 2}
    score: {name: point_north, kwargs: {alpha: 0.0}}
    algo_kwargs: {learning_starts: 2000, policy_kwargs: {net_arch: [256, 256]}, phi_net_arch: [256, 256]}
    epochs: 100
    profiles:
      cpu: {epochs: 20}

Every problem is a :class:`ConfigError` raised before anything is built, naming the key:
unknown keys (with a suggestion), wrong types, missing keys, unknown env ids, scores, methods,
regions and algorithm arguments (checked against the constructor's signature).
"""

from __future__ import annotations

import dataclasses
import difflib
import re
import types
import typing
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

#: The ``setting`` label of a run outside a sweep.
DEFAULT_SETTING = "default"


class ConfigError(ValueError):
    """A config is invalid; ``key`` is the dotted key at fault (``""`` for the whole file)."""

    def __init__(self, key: str, message: str) -> None:
        super().__init__(f"config key '{key}' {message}" if key else message)
        self.key = key
        self.message = message


# ------------------------------------------------------------------------------------------- YAML
#: The largest config file read: configs are a few kB, and parsing takes about 70 times a file's size in memory.
MAX_CONFIG_BYTES = 1_000_000
#: How deeply mappings and lists may nest (configs nest about 5 deep); PyYAML's composer recurses once a level.
MAX_YAML_DEPTH = 50
#: How many values a file may hold with its aliases expanded: 9 aliases of 9 aliases ... ("billion
#: laughs") are a few lines that copying the config (overrides, ``to_dict``) expands 9**9-fold.
MAX_YAML_VALUES = 100_000


class YAMLLimitError(yaml.YAMLError):
    """A YAML text breaks a limit of :class:`_Loader`, or repeats ``key`` (a dotted key) on ``lines``."""

    def __init__(self, message: str, key: str = "", lines: tuple[int, int] | None = None) -> None:
        super().__init__(message)
        self.key = key
        self.message = message
        self.lines = lines

    def where(self, source: str) -> str:
        """The message, saying where: ``source`` (a file's path, ``the --set value '...'``)."""
        if self.lines is None:
            return f"{source}: {self.message}"
        first, second = self.lines
        lines = f"twice on line {first}" if first == second else f"on lines {first} and {second}"
        return f"appears twice in {source}, {lines}: remove one (YAML would keep the last one)"


class _Loader(yaml.SafeLoader):
    """The YAML loader of configs: PyYAML's ``SafeLoader`` with floats like ``1e-4``, bounded, without duplicate keys.

    PyYAML reads ``1e-4`` as a string (YAML 1.1 wants ``1.0e-4``); hyperparameter files need floats.
    PyYAML keeps the last of two equal keys, so that a second ``env.id`` silently switches the env:
    they are refused. Nodes are counted as they are composed (before any Python object is built),
    aliases with the size of what they expand to, and nesting is bounded before PyYAML's recursion is.
    """

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0
        self._path: list[str] = []  # the dotted key of the node being composed
        self._values: dict[int, int] = {}  # id(node) -> values under it, aliases expanded
        self._heights: dict[int, int] = {}  # id(node) -> its nesting, aliases expanded

    def compose_node(self, parent: yaml.Node | None, index: Any) -> yaml.Node:
        """Compose one node, refusing it once the file nests or expands beyond the limits."""
        line = self.peek_event().start_mark.line + 1
        if self.check_event(yaml.AliasEvent):
            node = super().compose_node(parent, index)  # the anchored node, composed before
            if id(node) not in self._values:
                raise YAMLLimitError(f"the alias on line {line} refers to a node that contains it (a recursive alias)")
            return node
        if self._depth >= MAX_YAML_DEPTH:
            raise YAMLLimitError(f"nests deeper than {MAX_YAML_DEPTH} levels (line {line})")
        part = _key_part(index)
        self._depth += 1
        self._path.extend([part] if part is not None else [])
        try:
            node = super().compose_node(parent, index)
            if isinstance(node, yaml.MappingNode):
                self._check_unique_keys(node)
        finally:
            self._depth -= 1
            del self._path[len(self._path) - (part is not None) :]
        self._count(node, line)
        return node

    def _count(self, node: yaml.Node, line: int) -> None:
        children = [] if isinstance(node, yaml.ScalarNode) else node.value
        if isinstance(node, yaml.MappingNode):
            children = [child for pair in children for child in pair]
        values = 1 + sum(self._values[id(child)] for child in children)
        height = 1 + max((self._heights[id(child)] for child in children), default=0)
        if values > MAX_YAML_VALUES:
            raise YAMLLimitError(f"holds more than {MAX_YAML_VALUES:,} values, aliases expanded (at line {line})")
        if height > MAX_YAML_DEPTH:
            raise YAMLLimitError(f"nests deeper than {MAX_YAML_DEPTH} levels with its aliases expanded (line {line})")
        self._values[id(node)], self._heights[id(node)] = values, height

    def _check_unique_keys(self, node: yaml.MappingNode) -> None:
        lines: dict[tuple[str, str], int] = {}  # (tag, text) of each key -> its line
        for key, _ in node.value:
            if not isinstance(key, yaml.ScalarNode):
                continue  # a mapping or list as a key: SafeLoader refuses it when it constructs the mapping
            line = key.start_mark.line + 1
            if (key.tag, key.value) in lines:
                dotted = shortened(".".join([*self._path, key.value]), 200)
                raise YAMLLimitError("a duplicate key", dotted, (lines[key.tag, key.value], line))
            lines[key.tag, key.value] = line


def _key_part(index: Any) -> str | None:
    """The part of the dotted key that PyYAML's ``index`` of a node adds: its key's text in a mapping,
    its position in a list, none for a key itself or the document."""
    if isinstance(index, yaml.ScalarNode):
        return str(index.value)
    return str(index) if isinstance(index, int) and not isinstance(index, bool) else None


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def read_yaml(text: str, source: str) -> Any:
    """Parse YAML text with the config loader, or raise :class:`ConfigError` in one line naming ``source``.

    :param text: the YAML text.
    :param source: what it is, for the message (a file's path, ``--set value``).
    :raises ConfigError: a duplicate key (naming it and both lines), too deep or too large, or not YAML.
    """
    try:
        return yaml.load(text, Loader=_Loader)  # a SafeLoader subclass
    except YAMLLimitError as error:
        raise ConfigError(error.key, error.where(source)) from None
    except yaml.YAMLError as error:
        lines = " ".join(line.strip() for line in str(error).splitlines() if line.strip())
        raise ConfigError("", f"{source} is not valid YAML: {lines}") from error


def read_text_file(path: str | Path, limit: int = MAX_CONFIG_BYTES) -> str:
    """A UTF-8 text file of at most ``limit`` bytes, or :class:`ConfigError` saying why not (in one line)."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError("", f"config file not found: {path}")
    with open(path, "rb") as file:
        data = file.read(limit + 1)  # not stat(): a file can grow while it is read
    if len(data) > limit:
        raise ConfigError("", f"{path} is larger than {limit:,} bytes: not a config file")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise ConfigError("", f"{path} is not UTF-8 text (byte 0x{data[error.start]:02x} at offset {error.start})") from None


def load_yaml(path: str | Path) -> dict[str, Any]:
    """Read a YAML mapping (``1e-4`` is a float; sizes bounded, no duplicate keys), or raise :class:`ConfigError`."""
    path = Path(path)
    data = read_yaml(read_text_file(path), str(path))
    if not isinstance(data, dict):
        raise ConfigError("", f"{path} must hold a mapping of config keys, got {type(data).__name__}")
    return data


def parse_value(text: str) -> Any:
    """A ``--set`` value as YAML: ``3e-4`` -> float, ``[64, 64]`` -> list, ``null`` -> None, ``abc`` -> str.

    :raises ConfigError: the value breaks a limit of the loader or repeats a key (it is no plain string either).
    """
    try:
        return yaml.load(text, Loader=_Loader)
    except YAMLLimitError as error:
        raise ConfigError(error.key, error.where(f"the --set value {shortened(text)!r}")) from None
    except yaml.YAMLError:
        return text


def shortened(text: str, length: int = 60) -> str:
    """``text``, cut to ``length`` characters with ``...`` (for messages that quote what a user gave)."""
    return text if len(text) <= length else f"{text[: length - 3]}..."


def parse_assignment(text: str) -> tuple[str, Any]:
    """``"algo_kwargs.learning_rate=3e-4"`` -> ``("algo_kwargs.learning_rate", 3e-4)``."""
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise ConfigError("", f"--set takes key=value (dotted keys, e.g. algo_kwargs.learning_rate=3e-4), got {text!r}")
    try:
        return key.strip(), parse_value(value)
    except ConfigError as error:  # a key repeated inside the value: name it from the top
        raise ConfigError(f"{key.strip()}.{error.key}" if error.key else "", error.message) from None


def apply_overrides(
    data: dict[str, Any], overrides: Mapping[str, Any] | Iterable[tuple[str, Any]], source: str = ""
) -> dict[str, Any]:
    """Set each dotted key of ``overrides`` in a copy of ``data`` (the value replaces what is there).

    Missing intermediate mappings are created, so that a misspelt key reaches validation and is
    reported there by name.
    """
    items = overrides.items() if isinstance(overrides, Mapping) else overrides
    result = _deep_copy(data)
    for key, value in items:
        if not isinstance(key, str) or not key or any(not part for part in key.split(".")):
            raise ConfigError(str(key), f"is not a dotted config key{source}")
        parts = key.split(".")
        if len(parts) > MAX_YAML_DEPTH:  # a mapping that deep is refused in a file too
            raise ConfigError(shortened(key), f"nests deeper than {MAX_YAML_DEPTH} levels{source}")
        node = result
        for depth, part in enumerate(parts[:-1]):
            child = node.get(part)
            if child is None:
                child = node[part] = {}
            elif not isinstance(child, dict):
                parent = ".".join(parts[: depth + 1])
                raise ConfigError(key, f"cannot be set{source}: '{parent}' holds {child!r}, not a mapping")
            node = child
        node[parts[-1]] = _deep_copy(value)
    return result


def _deep_copy(value: Any) -> Any:
    if isinstance(value, dict):
        return {key: _deep_copy(item) for key, item in value.items()}
    if isinstance(value, list):
        return [_deep_copy(item) for item in value]
    return value


# ---------------------------------------------------------------------------------------- schema
@dataclass
class ScoreConfig:
    """A score by registry name (:data:`sb3_fog.experiments.registry.SCORES`) and its arguments.

    :param name: ``halfcheetah_front_tip_upright`` (the paper's), ``halfcheetah_not_flipped`` (its
        cosine variant), ``ant_north``, ``point_north`` (``alpha``), ``clip``
        (``intentions`` as [desirable, undesirable] pairs, and :class:`sb3_fog.scores.CLIPScore`'s
        arguments), ``llm_file`` (``path``, ``alpha``) or ``noisy`` (``score``: another score
        config, ``flip_probability``).
    :param kwargs: the factory's arguments, checked against its signature.
    """

    name: str
    kwargs: dict[str, Any] = field(default_factory=dict)


@dataclass
class EnvConfig:
    """The training env: ``gym.make(id, **kwargs)`` in a :class:`sb3_fog.FoGWrapper` (FR-SAC: ScoreReward).

    :param id: a registered Gymnasium id (``sb3_fog/...``, or your own env's), or Gymnasium's
        ``module:EnvId`` (the module that registers the id is imported first).
    :param module: a module to import before the env is made: the one that registers ``id``
        (e.g. ``my_package.envs``; installed, or found from the working directory as ``python -m`` finds it).
    :param layout: where the metrics find position and pitch in the env's state, as the keys of
        :class:`sb3_fog.envs.StateLayout` (``{position_dims: [0, 1], pitch_dim: null}``); needed for an
        env that has no entry in :data:`sb3_fog.envs.LAYOUTS`.
    :param kwargs: ``gym.make`` arguments (e.g. ``max_episode_steps``).
    :param skill_dim: D, the number of skill dimensions (FR-SAC: ignored).
    :param discrete: one-hot skills instead of unit-sphere ones.
    :param unit_length: continuous skills on the unit sphere (METRA); ``false``: drawn from ``N(0, I)``
        and left so, as the METRA code runs DIAYN (``--unit_length 0``).
    :param score_every: N: score every N-th state and hold it for the N-1 after (paper: N = 2).
    :param score_key: score ``info[score_key]`` instead of the observation (e.g. ``frames`` on
        ``sb3_fog/HalfCheetahFrames-v0``: DoDont's frame classifier with a state policy).
    :param state_normalization: normalise the state part of the observation with fixed statistics, as
        METRA does (:mod:`sb3_fog.envs.statistics`): ``preset`` (the env's entry of ``STATE_STATISTICS``),
        ``{mean: [...], std: [...]}``, or ``computed`` from random rollouts before training
        (``{computed: {n_rollouts: 10000, rollout_length: 50, seed: 0}}`` sets how many; the run
        folder's config records the statistics); ``None``: raw states. Scores and metrics read raw
        states either way. Skill methods only.
    :param n_envs: parallel envs (with ``train_freq`` in steps: ``(episode_length, "step")``).
    :param vec_env: ``dummy`` (one process) or ``subproc``.
    :param vec_scoring: score the states of all envs in one batch (:class:`sb3_fog.wrappers.VecStateScoring`),
        in the main process: the way to run CLIP with several envs.
    :param wrapper_kwargs: must be empty; kept so that the config files of older runs load.
    """

    id: str
    module: str | None = None
    layout: dict[str, Any] | None = None
    kwargs: dict[str, Any] = field(default_factory=dict)
    skill_dim: int = 2
    discrete: bool = False
    unit_length: bool = True
    score_every: int = 1
    score_key: str | None = None
    state_normalization: str | dict[str, Any] | None = None
    n_envs: int = 1
    vec_env: str = "dummy"
    vec_scoring: bool = False
    wrapper_kwargs: dict[str, Any] = field(default_factory=dict)


@dataclass
class EvalConfig:
    """Skill evaluation (:class:`sb3_fog.evaluation.callbacks.SkillEvaluationCallback` during training, and a final one).

    :param every: env steps between evaluations during training (0: only the final one).
    :param n_skills: evaluation skills (METRA: 48).
    :param region: the safe region for region share and safe state coverage (``north``, ``south``,
        ``east``, ``west``, ``not_bottom_left``), or none.
    :param with_score: score the evaluation states (``eval/mean_score``); off spares a costly CLIP.
    :param video_every: env steps between skill videos (0: none).
    :param video_skills: skills per video.
    :param seed: seed of the evaluation skills and resets; ``None``: 1000 + the run's seed.
    """

    every: int = 0
    n_skills: int = 48
    region: str | None = None
    with_score: bool = True
    video_every: int = 0
    video_skills: int = 4
    seed: int | None = None


@dataclass
class ExperimentConfig:
    """One training run. See the module docstring for the file format.

    :param name: the experiment's name (default output folder, report rows).
    :param method: ``fog``, ``metra``, ``lsd`` or ``fr_sac``.
    :param env: the env section.
    :param score: the score section (``None``: no score; FoG then equals METRA).
    :param description: free text (what the experiment reproduces).
    :param setting: the label the report groups runs by (a sweep sets its grid point's name).
    :param seed: the run's seed (model, envs, evaluation).
    :param policy: the SB3 policy (``MlpPolicy``; pixels: ``MultiInputPolicy``, FR-SAC ``CnnPolicy``).
    :param algo_kwargs: the algorithm's constructor arguments, one to one (RL-Zoo style).
    :param epochs: budget in METRA epochs of ``trajectories_per_epoch`` episodes (or ``total_timesteps``).
    :param total_timesteps: budget in env steps (or ``epochs``).
    :param trajectories_per_epoch: episodes per epoch (METRA: 8).
    :param checkpoint_every: env steps between checkpoints (model + replay buffer; 0: none).
    :param keep_checkpoints: the most recent checkpoints kept on disk (pixel buffers are GBs).
    :param eval: the evaluation section.
    :param torch_threads: ``torch.set_num_threads`` (1 is fastest for small MLPs on small CPUs).
    :param progress_bar: SB3's progress bar (needs tqdm and rich).
    :param verbose: SB3's verbosity.
    """

    name: str
    method: str
    env: EnvConfig
    score: ScoreConfig | None = None
    description: str = ""
    setting: str = DEFAULT_SETTING
    seed: int = 0
    policy: str = "MlpPolicy"
    algo_kwargs: dict[str, Any] = field(default_factory=dict)
    epochs: int | None = None
    total_timesteps: int | None = None
    trajectories_per_epoch: int = 8
    checkpoint_every: int = 0
    keep_checkpoints: int = 1
    eval: EvalConfig = field(default_factory=EvalConfig)
    torch_threads: int = 1
    progress_bar: bool = True
    verbose: int = 0

    def to_dict(self) -> dict[str, Any]:
        """A plain dict (YAML / JSON ready) that :func:`config_from_dict` reads back."""
        return dataclasses.asdict(self)


#: Keys a resumed run may change: the budget and how the run is watched, not what it learns.
RESUMABLE_KEYS = (
    "epochs",
    "total_timesteps",
    "checkpoint_every",
    "keep_checkpoints",
    "eval",
    "progress_bar",
    "verbose",
    "torch_threads",
)


# ----------------------------------------------------------------------------------- type checks
def _matches(value: Any, annotation: Any) -> bool | None:
    """Whether ``value`` fits ``annotation``; ``None`` when the annotation cannot be checked here
    (classes, callables, schedules): those are left to the constructor."""
    if annotation is Any:
        return True
    if annotation is None or annotation is type(None):
        return value is None
    if dataclasses.is_dataclass(annotation):
        return isinstance(value, dict)  # a section: ``env: null`` is no env
    origin = typing.get_origin(annotation)
    if origin in (typing.Union, types.UnionType):
        results = [_matches(value, member) for member in typing.get_args(annotation)]
        return True if any(results) else (None if None in results else False)
    if origin is Callable or annotation is Callable:
        return callable(value)  # a YAML value never is: a schedule must be given in Python
    if annotation is bool:
        return isinstance(value, bool)
    if annotation is int:
        return isinstance(value, int) and not isinstance(value, bool)
    if annotation is float:
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if annotation is str:
        return isinstance(value, str)
    if annotation in (dict, Mapping) or origin in (dict, Mapping):
        if not isinstance(value, dict):
            return False
        args = typing.get_args(annotation)
        return _all_match(value.values(), args[1]) if len(args) == 2 else True
    if origin is tuple:
        if not isinstance(value, (list, tuple)):
            return False
        args = typing.get_args(annotation)
        if len(args) == 2 and args[1] is Ellipsis:
            return _all_match(value, args[0])
        if args and len(args) != len(value):
            return False
        results = [_matches(item, arg) for item, arg in zip(value, args, strict=True)]
        return False if False in results else (None if None in results else True)
    if annotation in (list, tuple, Sequence) or origin in (list, Sequence):
        if isinstance(value, str) or not isinstance(value, (list, tuple)):
            return False
        args = typing.get_args(annotation)
        return _all_match(value, args[0]) if args else True
    return None


def _all_match(values: Iterable[Any], annotation: Any) -> bool | None:
    results = [_matches(item, annotation) for item in values]
    return False if False in results else (None if None in results else True)


def type_name(annotation: Any) -> str:
    """A readable name of an annotation (``int | None`` -> ``"int or null"``)."""
    if annotation is type(None) or annotation is None:
        return "null"
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        return " or ".join(type_name(member) for member in typing.get_args(annotation))
    if (
        dataclasses.is_dataclass(annotation)
        or annotation in (dict, Mapping)
        or typing.get_origin(annotation) in (dict, Mapping)
    ):
        return "a mapping"
    if typing.get_origin(annotation) in (list, tuple, Sequence):
        return "a list"  # what YAML calls it: list[int] and tuple[int, ...] alike
    return getattr(annotation, "__name__", None) or str(annotation).replace("typing.", "")


def check_value(key: str, value: Any, annotation: Any) -> None:
    """Raise :class:`ConfigError` for ``key`` if ``value`` clearly does not fit ``annotation``."""
    if _matches(value, annotation) is False:
        raise ConfigError(key, f"must be {type_name(annotation)}, got {type(value).__name__} {value!r}")


def unknown_key_error(key: str, name: str, known: Iterable[str], what: str = "") -> ConfigError:
    """``config key 'a.b' is unknown`` with the closest known name, if any, and the known names."""
    known = sorted(known)
    close = difflib.get_close_matches(name, known, n=1)
    hint = f" (did you mean '{close[0]}'?)" if close else ""
    return ConfigError(key, f"is unknown{what}{hint}; known keys: {', '.join(known)}")


def read_dataclass(cls: type, data: Any, prefix: str = "") -> Any:
    """Read the dataclass ``cls`` from a mapping, checking keys and types; ``prefix`` starts error keys."""
    if not isinstance(data, dict):
        raise ConfigError(prefix.rstrip("."), f"must be a mapping, got {type(data).__name__} {data!r}")
    hints = typing.get_type_hints(cls)
    fields = {item.name: item for item in dataclasses.fields(cls)}
    for name in data:
        if name not in fields:
            raise unknown_key_error(f"{prefix}{name}", str(name), fields)
    values = {}
    for name, item in fields.items():
        key = f"{prefix}{name}"
        if name not in data:
            if item.default is dataclasses.MISSING and item.default_factory is dataclasses.MISSING:
                raise ConfigError(key, "is missing")
            continue
        value, annotation = data[name], hints[name]
        nested = _dataclass_in(annotation)
        if nested is not None and value is not None:
            values[name] = read_dataclass(nested, value, f"{key}.")
        else:
            check_value(key, value, annotation)
            values[name] = value
    return cls(**values)


def _dataclass_in(annotation: Any) -> type | None:
    """The dataclass in ``X`` or ``X | None``, if any."""
    members = (
        typing.get_args(annotation) if typing.get_origin(annotation) in (typing.Union, types.UnionType) else (annotation,)
    )
    return next((member for member in members if dataclasses.is_dataclass(member)), None)


def read_config(data: Mapping[str, Any]) -> ExperimentConfig:
    """Read a mapping (no ``profiles``) into an :class:`ExperimentConfig`, checking keys and types only.

    The semantic checks (env id, score, method, algorithm arguments) need the registry, which imports
    the algorithms: :func:`sb3_fog.experiments.loading.config_from_dict` runs both.

    :raises ConfigError: naming the key at fault.
    """
    config: ExperimentConfig = read_dataclass(ExperimentConfig, dict(data), "")
    return config


def resolve_profile(data: Mapping[str, Any], profile: str | None, source: str = "") -> dict[str, Any]:
    """Apply the config's profile ``profile`` (if any) and drop the ``profiles`` section."""
    data = dict(data)
    profiles = data.pop("profiles", None) or {}
    if not isinstance(profiles, dict) or not all(isinstance(value, dict) for value in profiles.values()):
        raise ConfigError("profiles", "must map profile names to mappings of dotted keys")
    if profile is None:
        return data
    if profile not in profiles:
        available = ", ".join(sorted(profiles)) or "none"
        raise ConfigError(f"profiles.{profile}", f"does not exist{source}; profiles of this config: {available}")
    return apply_overrides(data, profiles[profile], source=f" (profile {profile!r})")


def dump_config(config: ExperimentConfig, path: str | Path) -> None:
    """Write ``config`` as YAML (loadable by :func:`load_config`)."""
    Path(path).write_text(yaml.safe_dump(plain(config.to_dict()), sort_keys=False), encoding="utf-8")


def plain(value: Any) -> Any:
    """``value`` with tuples as lists, so that YAML and JSON write it and read it back the same."""
    if isinstance(value, dict):
        return {key: plain(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(item) for item in value]
    return value
