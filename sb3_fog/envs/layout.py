"""The two descriptions of an env id's state: where the metrics find position and pitch
(:class:`StateLayout`) and the fixed statistics states are normalised with (:class:`StateStatistics`).

Their own module, imported by :mod:`sb3_fog.envs.records` (the record of each id),
:mod:`sb3_fog.envs.pixel` and :mod:`sb3_fog.envs.kitchen` alike, so that none of them needs another's
half-initialised namespace.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np


@dataclass(frozen=True)
class StateLayout:
    """Where the metrics find position and pitch: indices into ``info[state_key]``.

    :param position_dims: the coordinates whose 1x1 cells count for coverage (x, or x and y).
    :param pitch_dim: the root pitch angle for the flip metric, or ``None`` if the body cannot flip.
    :param state_key: the info key of the state to read: ``"state"`` (the raw observation, for state
        envs) or e.g. ``"true_state"`` (pixel envs, whose observation is frames).
    :param counts_tasks: the env reports ``info["tasks_achieved"]`` (Franka Kitchen): evaluation then
        gives the task coverage, the number of distinct tasks any skill achieves.
    """

    position_dims: tuple[int, ...]
    pitch_dim: int | None = None
    state_key: str = "state"
    counts_tasks: bool = False


@dataclass(frozen=True)
class StateStatistics:
    """The mean and standard deviation of each state dimension.

    :param mean: per-dimension mean.
    :param std: per-dimension standard deviation (all > 0).
    """

    mean: tuple[float, ...]
    std: tuple[float, ...]

    def __post_init__(self) -> None:
        if len(self.mean) != len(self.std):
            raise ValueError(f"mean has {len(self.mean)} dims but std has {len(self.std)}")
        if not all(np.isfinite(self.mean)) or not all(np.isfinite(self.std)) or min(self.std, default=1.0) <= 0:
            raise ValueError("state statistics must be finite with std > 0")

    @property
    def dim(self) -> int:
        return len(self.mean)

    @cached_property
    def _arrays(self) -> tuple[np.ndarray, np.ndarray]:
        # float32, built once: normalize runs on every env step
        return np.asarray(self.mean, dtype=np.float32), np.asarray(self.std, dtype=np.float32)

    def normalize(self, states: np.ndarray) -> np.ndarray:
        """``(states - mean) / std`` over the last axis, as float32 (a state or a batch)."""
        mean, std = self._arrays
        return (np.asarray(states, dtype=np.float32) - mean) / std
