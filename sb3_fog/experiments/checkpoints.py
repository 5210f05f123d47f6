"""Checkpoints a run can resume from: SB3's ``CheckpointCallback`` (model + replay buffer), at epoch boundaries.

SB3's own callback saves every ``save_freq`` env steps, which is usually in the middle of METRA's
epoch (8 trajectories, then the gradient steps). A run resumed from there would lose the begun
trajectories and, with ``train_freq`` in episodes, collect whole epochs after them, so it would end
at a different total number of steps than an uninterrupted run and train on another schedule.
:class:`EpochCheckpointCallback` saves when a rollout starts instead: after the previous epoch's
gradient steps, with no trajectory begun. A run resumed from such a checkpoint goes through the same
sequence of collections and trainings and ends at the same total.

Files, in ``save_path``: ``model_<steps>_steps.zip``, ``model_replay_buffer_<steps>_steps.pkl``
(SB3's names) and ``latest.json``, written last and atomically, which names the newest complete
pair: a run killed while saving resumes from the checkpoint before.
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from stable_baselines3.common.callbacks import CheckpointCallback

LATEST = "latest.json"


@dataclass(frozen=True)
class Checkpoint:
    """A complete checkpoint: env steps, model file, replay buffer file and the run's wall-clock seconds so far."""

    timesteps: int
    model: Path
    replay_buffer: Path | None
    wall_clock_s: float


def latest_checkpoint(save_path: str | Path) -> Checkpoint | None:
    """The checkpoint ``latest.json`` names in ``save_path``, or ``None`` if there is none (or its files are gone)."""
    folder = Path(save_path)
    try:
        data = json.loads((folder / LATEST).read_text(encoding="utf-8"))
    except (FileNotFoundError, json.JSONDecodeError):
        return None
    model = folder / data["model"]
    buffer = folder / data["replay_buffer"] if data.get("replay_buffer") else None
    if not model.is_file() or (buffer is not None and not buffer.is_file()):
        return None
    return Checkpoint(int(data["timesteps"]), model, buffer, float(data.get("wall_clock_s", 0.0)))


def write_json_atomically(path: str | Path, data: Any) -> None:
    """Write JSON to a temporary file and rename it: readers see the old file or the new one, never half."""
    path = Path(path)
    temporary = path.with_name(f".{path.name}.tmp")
    temporary.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    os.replace(temporary, path)


class EpochCheckpointCallback(CheckpointCallback):
    """SB3's :class:`CheckpointCallback` (model and replay buffer), saved when a rollout starts.

    It saves at the first rollout start at least ``every`` env steps after the last save (or after
    the start of this session), then updates ``latest.json`` and deletes all but the newest
    ``keep`` checkpoints (a pixel replay buffer takes gigabytes).

    :param every: env steps between checkpoints.
    :param save_path: the folder.
    :param keep: the most recent checkpoints kept.
    :param save_replay_buffer: save the replay buffer too (needed to resume faithfully).
    :param wall_clock_offset: wall-clock seconds of earlier sessions of this run (resumed runs).
    :param session_start: ``time.perf_counter()`` when this session began (default: now), so that the
        recorded wall-clock includes building the envs and the model.
    :param verbose: 1 prints each save.
    """

    def __init__(
        self,
        every: int,
        save_path: str | Path,
        keep: int = 1,
        save_replay_buffer: bool = True,
        wall_clock_offset: float = 0.0,
        session_start: float | None = None,
        verbose: int = 0,
    ) -> None:
        if every < 1 or keep < 1:
            raise ValueError(f"need every >= 1 and keep >= 1, got {every} and {keep}")
        # save_freq=1: the parent's _on_step saves whenever this class calls it.
        super().__init__(
            save_freq=1, save_path=str(save_path), name_prefix="model", save_replay_buffer=save_replay_buffer, verbose=verbose
        )
        self.every = every
        self.keep = keep
        self.wall_clock_offset = wall_clock_offset
        self._session_start = time.perf_counter() if session_start is None else session_start
        self._last_save = 0

    def _init_callback(self) -> None:
        super()._init_callback()
        self._last_save = self.model.num_timesteps

    def _on_step(self) -> bool:
        return True  # saving happens at rollout starts only

    def _on_rollout_start(self) -> None:
        if self.model.num_timesteps - self._last_save >= self.every:
            self.save()

    def save(self) -> Checkpoint:
        """Save a checkpoint now (call it at an epoch boundary: when a rollout starts or after ``learn``)."""
        steps = self.model.num_timesteps
        self._last_save = steps
        self.num_timesteps = steps  # BaseCallback refreshes it in on_step only; the file names read it
        super()._on_step()
        model = Path(self._checkpoint_path(extension="zip"))
        buffer = Path(self._checkpoint_path("replay_buffer_", extension="pkl")) if self.save_replay_buffer else None
        wall_clock = self.wall_clock_offset + time.perf_counter() - self._session_start
        write_json_atomically(
            Path(self.save_path) / LATEST,
            {
                "timesteps": steps,
                "model": model.name,
                "replay_buffer": buffer.name if buffer else None,
                "wall_clock_s": wall_clock,
            },
        )
        self._prune()
        if self.verbose >= 1:
            print(f"Checkpoint at {steps} steps in {self.save_path}")
        return Checkpoint(steps, model, buffer, wall_clock)

    @property
    def last_save(self) -> int:
        """Env steps at the last checkpoint (or at the start of this session)."""
        return self._last_save

    def _prune(self) -> None:
        folder = Path(self.save_path)
        steps = sorted({int(path.stem.split("_")[-2]) for path in folder.glob("model_*_steps.zip")})
        for old in steps[: -self.keep]:
            for path in (folder / f"model_{old}_steps.zip", folder / f"model_replay_buffer_{old}_steps.pkl"):
                path.unlink(missing_ok=True)
