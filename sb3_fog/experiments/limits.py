"""What a config may ask for: sizes, seeds, text, devices, and memory that this machine has.

SB3 and the envs accept what they cannot train with and fail once training starts, after the run
folder is written: a seed numpy cannot take (``4294967296``), a device torch does not know
(``tpu``), a replay buffer or networks larger than the machine's memory, a skill space of a billion
dimensions. :func:`check_range` bounds the numbers (validation calls it for each), :func:`check_text`
the strings and :func:`check_device` the device names, from the config alone; :func:`check_machine`
refuses what this machine cannot run (a GPU index it lacks, memory), from the env's spaces.

The memory check is an estimate: SB3's replay buffer arrays (observations, next observations unless
they are shared, actions, rewards, dones, timeouts and FoG's scores, in their stored dtypes) and the
MLPs' float32 weights with their gradients and Adam's two moments, plus the target critics. CNN
encoders (a few MB) are not counted.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import torch as th
from gymnasium import spaces

from sb3_fog.envs.rendering import RenderingBackendError, gl_errors_as_backend_errors
from sb3_fog.experiments.config import ConfigError, EnvConfig, ExperimentConfig, shortened
from sb3_fog.experiments.registry import constructor_default
from sb3_fog.metra.policies import MetraPolicy
from sb3_fog.networks import METRA_CNN_CHANNELS
from sb3_fog.registry import METHODS

#: Seeds are below 2**32: SB3 seeds numpy's legacy generator, which takes 32 bits.
SEED_LIMIT = 2**32
#: The largest skill space and number of evaluation skills (METRA: 2 to 16 dimensions, 48 skills).
MAX_SKILLS = 1024
#: The largest budgets (the paper's runs: a few thousand epochs, under 10**8 env steps).
MAX_EPOCHS = 10**7
MAX_TIMESTEPS = 10**10
#: The largest numbers of envs (each is a process with ``subproc``) and torch threads.
MAX_ENVS = 1024
MAX_TORCH_THREADS = 1024
#: The longest name and setting (they name folders, whose names have at most 255 bytes).
MAX_NAME_CHARS = 100
#: The longest string anywhere in a config (``description``; it is copied into config.yaml and metrics.json).
MAX_TEXT_CHARS = 10_000
#: The most random env steps ``state_normalization: computed`` may take (the presets took 500,000).
MAX_STATISTICS_STEPS = 10**8
#: The torch device types a run can train on (``auto``: CUDA when there is one).
DEVICE_TYPES = ("cpu", "cuda", "mps")

_FLOAT32 = 4
#: Bytes of a transition beside its observations: float32 rewards, dones, timeouts and scores.
_SCALARS_PER_TRANSITION = 4 * _FLOAT32
#: Bytes per MLP weight: the weight, its gradient and Adam's two moments, all float32.
_TRAINED_WEIGHT_BYTES = 4 * _FLOAT32


def check_range(key: str, value: int, minimum: int, maximum: int | None = None, why: str = "") -> None:
    """Raise :class:`ConfigError` for ``key`` unless ``minimum <= value <= maximum``.

    :param key: the dotted key, for the message.
    :param value: its value (an int: the types are checked first).
    :param minimum: the smallest value allowed.
    :param maximum: the largest value allowed (``None``: no bound).
    :param why: the reason of the maximum, for the message.
    """
    if value < minimum:
        raise ConfigError(key, f"must be >= {minimum}, got {value}")
    if maximum is not None and value > maximum:
        raise ConfigError(key, f"must be <= {maximum:,}{why}, got {value:,}")


def check_text(config: ExperimentConfig) -> None:
    """Refuse any string of the config (keys too) too long to copy into its records."""
    for key, text in _strings(config.to_dict()):
        if len(text) > MAX_TEXT_CHARS:
            raise ConfigError(
                shortened(key),
                f"is {len(text):,} characters long; at most {MAX_TEXT_CHARS:,} (it is copied into config.yaml and metrics.json)",
            )


def _strings(value: Any, key: str = "") -> Iterator[tuple[str, str]]:
    """Every string in a config's dict, keys included, with its dotted key."""
    if isinstance(value, str):
        yield key, value
    elif isinstance(value, dict):
        for name, item in value.items():
            dotted = f"{key}.{name}" if key else str(name)
            yield from _strings(name, dotted)
            yield from _strings(item, dotted)
    elif isinstance(value, (list, tuple)):
        for index, item in enumerate(value):
            yield from _strings(item, f"{key}.{index}")


def check_device(key: str, value: Any, available: bool = False) -> None:
    """Refuse a device name torch does not know, or one that sb3_fog cannot train on.

    ``cuda`` and ``cuda:N`` pass on a machine without CUDA, where SB3 trains on the CPU instead (as
    the configs' GPU profiles rely on for validating anywhere).

    :param key: the dotted key, for the message.
    :param value: ``auto``, ``cpu``, ``cuda``, ``cuda:N``, ``mps`` (or a ``torch.device``).
    :param available: also refuse a GPU index this machine lacks, and ``mps`` where it is not available.
    """
    known = "use auto, cpu, cuda, cuda:N or mps"
    if value == "auto":
        return
    if not isinstance(value, (str, th.device)):
        raise ConfigError(key, f"must be a device name ({known}), got {type(value).__name__} {value!r}")
    try:
        device = th.device(value)
    except RuntimeError:
        raise ConfigError(key, f"names no torch device: {shortened(str(value))!r}; {known}") from None
    if device.type not in DEVICE_TYPES:
        raise ConfigError(key, f"names the torch device type {device.type!r}, which sb3_fog does not train on; {known}")
    if not available:
        return
    if (
        device.type == "cuda"
        and device.index is not None
        and th.cuda.is_available()
        and device.index >= th.cuda.device_count()
    ):
        count = th.cuda.device_count()
        raise ConfigError(key, f"names GPU {device.index}, but this machine has {count} (cuda:0 to cuda:{count - 1})")
    if device.type == "mps" and not th.backends.mps.is_available():
        raise ConfigError(key, "names mps, which is not available on this machine")


# ------------------------------------------------------------------------------------------ memory
@dataclass(frozen=True)
class MemoryEstimate:
    """What a run's replay buffer and networks take in memory, in bytes (see the module docstring)."""

    transitions: int
    transition_bytes: int
    policy_bytes: int
    phi_bytes: int

    @property
    def buffer_bytes(self) -> int:
        """The replay buffer's arrays."""
        return self.transitions * self.transition_bytes

    @property
    def total_bytes(self) -> int:
        """Replay buffer and networks."""
        return self.buffer_bytes + self.policy_bytes + self.phi_bytes

    def largest_key(self) -> str:
        """The config key of the largest part: the one to make smaller."""
        parts = {
            "algo_kwargs.buffer_size": self.buffer_bytes,
            "algo_kwargs.policy_kwargs.net_arch": self.policy_bytes,
            "algo_kwargs.phi_net_arch": self.phi_bytes,
        }
        return max(parts, key=parts.__getitem__)

    def describe(self) -> str:
        """One line: the total and its parts."""
        return (
            f"about {format_bytes(self.total_bytes)} of memory (replay buffer: {self.transitions:,} transitions x "
            f"{self.transition_bytes:,} bytes = {format_bytes(self.buffer_bytes)}; networks: "
            f"{format_bytes(self.policy_bytes + self.phi_bytes)})"
        )


def format_bytes(count: float) -> str:
    """``1536`` -> ``"1.5 KiB"``."""
    for unit in ("bytes", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if count < 1024 or unit == "PiB":
            return f"{count:.0f} bytes" if unit == "bytes" else f"{count:.1f} {unit}"
        count /= 1024
    raise AssertionError("unreachable")


def machine_memory() -> int | None:
    """This machine's physical memory in bytes (``None`` where the system does not say)."""
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, ValueError, OSError):  # not POSIX, or the names are unknown
        return None


#: (env id, repr of env.kwargs) -> the base env's spaces, or None where its renderer cannot start here.
_SPACES: dict[tuple[str, str], tuple[spaces.Space, spaces.Space] | None] = {}


def env_spaces(env: EnvConfig) -> tuple[spaces.Space, spaces.Space] | None:
    """The observation and action spaces of ``gym.make(env.id, **env.kwargs)``: one env, closed again,
    once per id and kwargs; ``None`` where its rendering backend cannot start here (training would say so).

    :raises ConfigError: the env cannot be built with these kwargs.
    """
    key = (env.id, repr(env.kwargs))
    if key not in _SPACES:
        try:
            with gl_errors_as_backend_errors():
                made = gym.make(env.id, **env.kwargs)
        except RenderingBackendError:
            made = None
        except (TypeError, ValueError) as error:
            raise ConfigError("env.kwargs", f"cannot build {env.id}: {type(error).__name__}: {error}") from error
        _SPACES[key] = None if made is None else (made.observation_space, made.action_space)
        if made is not None:
            made.close()
    return _SPACES[key]


def estimate_memory(config: ExperimentConfig, observation_space: spaces.Space, action_space: spaces.Space) -> MemoryEstimate:
    """The memory :class:`MemoryEstimate` of ``config``, given its base env's spaces (``gym.make``'s)."""
    buffer_size = config.algo_kwargs.get("buffer_size", constructor_default(METHODS[config.method].algorithm, "buffer_size"))
    policy_bytes, phi_bytes = _network_bytes(config, observation_space, action_space)
    return MemoryEstimate(
        int(buffer_size), _transition_bytes(config, observation_space, action_space), policy_bytes, phi_bytes
    )


def _skill_dim(config: ExperimentConfig) -> int:
    """Skill dimensions in the observations (FR-SAC's have none)."""
    return config.env.skill_dim if METHODS[config.method].learns_skills else 0


def _is_pixels(space: spaces.Space) -> bool:
    return len(space.shape or ()) == 3  # uint8 frames (H, W, C); else a state vector


def _transition_bytes(config: ExperimentConfig, observation_space: spaces.Space, action_space: spaces.Space) -> int:
    """Bytes of one transition in the replay buffer the method builds for these spaces."""
    skills = _skill_dim(config)
    if skills and _is_pixels(observation_space):  # SkillDictReplayBuffer: uint8 frames, stored once, and float32 skills
        stored, copies = math.prod(observation_space.shape) + skills * _FLOAT32, 1
    else:
        dtype = np.float32 if skills else observation_space.dtype  # SkillObservation casts states to float32
        stored = (math.prod(observation_space.shape) + skills) * np.dtype(dtype).itemsize
        copies = 1 if config.algo_kwargs.get("optimize_memory_usage", False) else 2  # next_observations: own array?
    return copies * stored + math.prod(action_space.shape or (1,)) * _FLOAT32 + _SCALARS_PER_TRANSITION


def _network_bytes(config: ExperimentConfig, observation_space: spaces.Space, action_space: spaces.Space) -> tuple[int, int]:
    """Bytes of the actor and critics (target critics included), and of phi, when trained with Adam."""
    cls = METHODS[config.method].algorithm
    skills, actions = _skill_dim(config), math.prod(action_space.shape or (1,))
    shape = observation_space.shape
    features = _cnn_features(shape) if _is_pixels(observation_space) else math.prod(shape)
    policy_kwargs = config.algo_kwargs.get("policy_kwargs") or {}
    policy_class = cls.policy_aliases[config.policy]
    width = 1024 if isinstance(policy_class, type) and issubclass(policy_class, MetraPolicy) else 256  # their defaults
    net_arch = policy_kwargs.get("net_arch") or [width, width]
    actor_arch, critic_arch = (
        (net_arch.get("pi", []), net_arch.get("qf", [])) if isinstance(net_arch, dict) else (net_arch,) * 2
    )
    actor = mlp_weights(features + skills, actor_arch, 2 * actions)  # mean and log std
    critics = policy_kwargs.get("n_critics", 2) * mlp_weights(features + skills + actions, critic_arch, 1)
    policy_bytes = (actor + critics) * _TRAINED_WEIGHT_BYTES + critics * _FLOAT32  # the target critics: weights only
    if not skills:
        return policy_bytes, 0
    phi_arch = config.algo_kwargs.get("phi_net_arch", constructor_default(cls, "phi_net_arch"))
    return policy_bytes, mlp_weights(features, phi_arch or (), skills) * _TRAINED_WEIGHT_BYTES


def mlp_weights(inputs: int, widths: Sequence[int], outputs: int) -> int:
    """Weights and biases of an MLP ``inputs -> widths... -> outputs``."""
    sizes = [inputs, *widths, outputs]
    return sum((before + 1) * after for before, after in zip(sizes, sizes[1:]))


def _cnn_features(frame_shape: tuple[int, ...]) -> int:
    """The features of METRA's CNN on ``(H, W, C)`` frames: 4 convs of kernel 4, stride 2 (64 x 64: 1536)."""
    height, width = frame_shape[0], frame_shape[1]
    for _ in METRA_CNN_CHANNELS:
        height, width = max((height - 4) // 2 + 1, 1), max((width - 4) // 2 + 1, 1)
    return METRA_CNN_CHANNELS[-1] * height * width


def check_machine(config: ExperimentConfig) -> None:
    """Refuse what this machine cannot run: a GPU index it lacks, ``mps`` where there is none, and a
    replay buffer with networks larger than its memory (the estimate and the memory are named)."""
    check_device("algo_kwargs.device", config.algo_kwargs.get("device", "auto"), available=True)
    memory = machine_memory()
    found = env_spaces(config.env) if memory is not None else None
    if memory is None or found is None:
        return
    estimate = estimate_memory(config, *found)
    if estimate.total_bytes > memory:
        raise ConfigError(
            estimate.largest_key(),
            f"makes the run need {estimate.describe()}, more than this machine's {format_bytes(memory)}",
        )
