"""StateLayout: where the metrics find position and pitch in an env's state.

Its own module, imported by :mod:`sb3_fog.envs`, :mod:`sb3_fog.envs.pixel` and
:mod:`sb3_fog.envs.kitchen` alike, so that none of them needs another's half-initialised namespace.
"""

from __future__ import annotations

from dataclasses import dataclass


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
