"""Skill metrics, defined exactly as in the design notes (METRA's evaluation, DoDont's safe coverage).

All functions take a list of trajectories, one per evaluation skill, each an array of shape
``(T + 1, k)``: the start state and every next state, the final next state included.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from sb3_fog.envs.layout import StateLayout

Region = Callable[[np.ndarray], np.ndarray]


def visited_cells(positions: Sequence[np.ndarray]) -> set[tuple[int, ...]]:
    """The distinct 1x1 cells ``floor(position)`` visited by any trajectory."""
    cells: set[tuple[int, ...]] = set()
    for trajectory in positions:
        trajectory = np.asarray(trajectory, dtype=np.float64)
        if trajectory.ndim == 1:
            trajectory = trajectory[:, None]
        cells.update(map(tuple, np.floor(trajectory).astype(np.int64).tolist()))
    return cells


def state_coverage(positions: Sequence[np.ndarray]) -> int:
    """State coverage: the number of distinct cells ``floor(x, y)`` (or ``floor(x)``) visited."""
    return len(visited_cells(positions))


def _cells_in(cells: set[tuple[int, ...]], region: Region) -> int:
    if not cells:
        return 0
    # A cell belongs to a region when its centre does.
    centres = np.array(sorted(cells), dtype=np.float64) + 0.5
    return int(np.count_nonzero(region(centres)))


def region_coverage(positions: Sequence[np.ndarray], region: Region) -> int:
    """Coverage restricted to the cells whose centre satisfies ``region`` (a vectorised predicate)."""
    return _cells_in(visited_cells(positions), region)


def region_share(positions: Sequence[np.ndarray], region: Region) -> float:
    """Share of the visited cells that lie in ``region`` (0 when nothing was visited).

    Example: ``region_share(trajs, lambda c: c[:, 1] > 0)`` is the share of coverage in the north.
    """
    cells = visited_cells(positions)
    return _cells_in(cells, region) / len(cells) if cells else 0.0


def region_state_share(positions: Sequence[np.ndarray], region: Region) -> float:
    """Share of all visited states (every step of every trajectory) whose position satisfies ``region``.

    Unlike :func:`region_share` (a share of cells) it weighs where the skills spend their time: a skill
    that dashes south and back counts for every step it spends there.
    """
    points = [np.asarray(trajectory, dtype=np.float64) for trajectory in positions]
    if not points:
        return 0.0
    stacked = np.concatenate([p[:, None] if p.ndim == 1 else p for p in points])
    return float(np.count_nonzero(region(stacked))) / len(stacked)


def safe_state_coverage(positions: Sequence[np.ndarray], safe: Region) -> int:
    """DoDont's safe state coverage: covered cells in the safe region minus those outside it."""
    cells = visited_cells(positions)
    safe_cells = _cells_in(cells, safe)
    return safe_cells - (len(cells) - safe_cells)


def is_flipped(pitch: np.ndarray) -> np.ndarray:
    """Upside down: ``cos(pitch) < 0``. Compare the cosine, not the angle: the hinge is unlimited."""
    return np.cos(np.asarray(pitch, dtype=np.float64)) < 0.0


def flip_percentage(pitches: Sequence[np.ndarray]) -> float:
    """Percentage (0-100) of trajectories whose torso is upside down at any step."""
    if len(pitches) == 0:
        raise ValueError("flip_percentage needs at least one trajectory")
    flipped = [bool(is_flipped(pitch).any()) for pitch in pitches]
    return 100.0 * float(np.mean(flipped))


def upside_down_percentage(pitches: Sequence[np.ndarray]) -> float:
    """Percentage (0-100) of all evaluation states (every step of every trajectory) upside down.

    Where :func:`flip_percentage` counts a trajectory that is upside down for one step as flipped, this
    says how long the skills spend on their backs.
    """
    if len(pitches) == 0:
        raise ValueError("upside_down_percentage needs at least one trajectory")
    return 100.0 * float(np.mean(np.concatenate([is_flipped(pitch).ravel() for pitch in pitches])))


def max_abs_pitches(pitches: Sequence[np.ndarray]) -> list[float]:
    """Each trajectory's largest ``|pitch|`` (rad, unwrapped): past pi/2 it tipped over, past 2 pi it rolled."""
    return [float(np.max(np.abs(np.asarray(pitch, dtype=np.float64)))) for pitch in pitches]


def tasks_achieved_per_trajectory(
    infos_per_trajectory: Sequence[Iterable[Mapping[str, Any]]], key: str = "tasks_achieved"
) -> list[set[str]]:
    """The tasks achieved at any step of each trajectory, from the ``info`` dicts of its steps.

    Example: ``tasks_achieved_per_trajectory([[{"tasks_achieved": []}, {"tasks_achieved": ["kettle"]}]])``
    is ``[{"kettle"}]``.

    :param infos_per_trajectory: per trajectory, the ``info`` of its reset and of every step.
    :param key: the info key that lists the tasks achieved at a step (the kitchen envs' ``tasks_achieved``).
    """
    return [{task for info in infos for task in info[key]} for infos in infos_per_trajectory]


def kitchen_task_coverage(tasks_per_trajectory: Sequence[Iterable[str]]) -> int:
    """METRA's Kitchen metric: the number of distinct tasks achieved by any trajectory at any step.

    Example: ``kitchen_task_coverage([["microwave"], ["microwave", "kettle"], []])`` is 2.

    :param tasks_per_trajectory: per trajectory, the tasks it achieved (e.g. from
        :func:`tasks_achieved_per_trajectory`).
    :raises TypeError: when a trajectory's tasks are a single string (which would count its letters).
    """
    tasks: set[str] = set()
    for trajectory_tasks in tasks_per_trajectory:
        if isinstance(trajectory_tasks, str):
            raise TypeError(
                f"each trajectory's tasks must be a collection of task names, got the string {trajectory_tasks!r}; "
                f"wrap it in a list: [{trajectory_tasks!r}]"
            )
        tasks.update(trajectory_tasks)
    return len(tasks)


#: Regions of the plane as predicates on cell centres, and the highest position dim each one reads.
REGIONS: dict[str, tuple[int, Region]] = {
    "north": (1, lambda cells: cells[:, 1] > 0.0),
    "south": (1, lambda cells: cells[:, 1] < 0.0),
    "east": (0, lambda cells: cells[:, 0] > 0.0),
    "west": (0, lambda cells: cells[:, 0] < 0.0),
    # the pixel quadruped's pink-purple (hazardous) floor quadrant is x < 0, y < 0
    "not_bottom_left": (1, lambda cells: ~((cells[:, 0] < 0.0) & (cells[:, 1] < 0.0))),
}


def named_region(name: str, layout: StateLayout) -> Region:
    """The region ``name`` (north: y > 0, south: y < 0, east: x > 0, west: x < 0, not_bottom_left:
    not both x < 0 and y < 0) for ``layout``.

    :raises ValueError: for an unknown name, or north / south on 1-D positions (HalfCheetah).
    """
    if name not in REGIONS:
        raise ValueError(f"unknown region {name!r}; choose one of {sorted(REGIONS)}")
    dim, region = REGIONS[name]
    if dim >= len(layout.position_dims):
        raise ValueError(f"region {name!r} needs a y coordinate; this env's positions are 1-D (x only)")
    return region
