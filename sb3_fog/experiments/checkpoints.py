"""Checkpoints a run can resume from: model + replay buffer, at epoch boundaries, that survive damage.

SB3's own ``CheckpointCallback`` saves every ``save_freq`` env steps, which is usually in the middle
of METRA's epoch (8 trajectories, then the gradient steps). A run resumed from there would lose the
begun trajectories and, with ``train_freq`` in episodes, collect whole epochs after them, so it
would end at a different total number of steps than an uninterrupted run and train on another
schedule. :class:`EpochCheckpointCallback` saves when a rollout starts instead: after the previous
epoch's gradient steps, with no trajectory begun. A run resumed from such a checkpoint goes through
the same sequence of collections and trainings and ends at the same total.

Files, in ``save_path``: ``model_<steps>_steps.zip`` and ``model_replay_buffer_<steps>_steps.pkl``
(SB3's names; each written under a ``.part`` name and renamed, so a killed save never leaves a
half file under a checkpoint's name), then ``checkpoint_<steps>_steps.json`` (the pair is complete;
it holds the run's wall-clock seconds) and ``latest.json`` (the newest pair), each written atomically.

Files can still be damaged afterwards (a full disk, a copy cut short, an empty ``latest.json``).
:func:`checkpoint_candidates` therefore reads the folder, not only ``latest.json``: every pair whose
model is a readable zip and whose buffer ends as a pickle does, newest first, so that resuming can
fall back to an older pair. A manifest that is not JSON, or records a wall-clock time that is no
number of seconds (``"abc"``, negative, NaN), damages its pair the same way. Pruning keeps the newest ``keep`` pairs that pass that check and never
deletes one of them.
"""

from __future__ import annotations

import json
import os
import re
import time
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from stable_baselines3.common.callbacks import CheckpointCallback

LATEST = "latest.json"
#: Any file of a checkpoint (model, buffer, manifest): a buffer without its model is a damaged checkpoint too.
_CHECKPOINT_FILE = re.compile(r"^(?:model_|model_replay_buffer_|checkpoint_)(\d+)_steps\.(?:zip|pkl|json)$")
_PICKLE_STOP = b"."  # the last opcode of every pickle: a truncated buffer file lacks it


class CheckpointError(RuntimeError):
    """No checkpoint of a run can be resumed from; the message names the files and what to do."""


@dataclass(frozen=True)
class Checkpoint:
    """A complete checkpoint: env steps, model file, replay buffer file and the run's wall-clock seconds so far."""

    timesteps: int
    model: Path
    replay_buffer: Path | None
    wall_clock_s: float


def model_path(folder: Path, steps: int) -> Path:
    """The model file of the checkpoint at ``steps`` (SB3's ``CheckpointCallback`` name)."""
    return folder / f"model_{steps}_steps.zip"


def buffer_path(folder: Path, steps: int) -> Path:
    """The replay buffer file of the checkpoint at ``steps``."""
    return folder / f"model_replay_buffer_{steps}_steps.pkl"


def manifest_path(folder: Path, steps: int) -> Path:
    """The file that marks the checkpoint at ``steps`` complete and keeps its wall-clock seconds."""
    return folder / f"checkpoint_{steps}_steps.json"


def write_text_atomically(path: str | Path, text: str) -> None:
    """Write text to a temporary file and rename it: readers see the old file or the new one, never half."""
    path = Path(path)
    temporary = path.with_name(f".{path.name}.tmp")
    temporary.write_text(text, encoding="utf-8")
    os.replace(temporary, path)


def write_json_atomically(path: str | Path, data: Any) -> None:
    """Write JSON atomically (:func:`write_text_atomically`)."""
    write_text_atomically(path, json.dumps(data, indent=2) + "\n")


def _read_json(path: Path) -> dict[str, Any] | None:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return None
    return data if isinstance(data, dict) else None


def damage(checkpoint: Checkpoint) -> str | None:
    """What is wrong with a checkpoint's files, found cheaply (``None``: they look intact).

    The model must be a zip whose directory reads (it is at the end: a cut file has none) and that
    holds SB3's ``data``; the buffer must end with a pickle's STOP byte. Damage inside a file shows
    only when it is loaded, which is why resuming falls back on a failed load too.
    """
    try:
        with zipfile.ZipFile(checkpoint.model) as archive:
            if "data" not in archive.namelist():
                return f"{checkpoint.model.name} holds no SB3 'data' entry: not a whole model file (truncated?)"
    except FileNotFoundError:
        return f"{checkpoint.model.name} is missing"
    except (OSError, zipfile.BadZipFile) as error:
        return f"{checkpoint.model.name} is not a readable zip file ({error}); truncated?"
    if checkpoint.replay_buffer is None:
        return None
    try:
        with open(checkpoint.replay_buffer, "rb") as file:
            file.seek(0, os.SEEK_END)
            if file.tell() == 0:
                return f"{checkpoint.replay_buffer.name} is empty"
            file.seek(-1, os.SEEK_END)
            if file.read(1) != _PICKLE_STOP:
                return f"{checkpoint.replay_buffer.name} does not end as a pickle does: truncated?"
    except FileNotFoundError:
        return f"{checkpoint.replay_buffer.name} is missing"
    return None


def _steps_on_disk(folder: Path) -> list[int]:
    """The steps of every checkpoint with a file in ``folder``, newest first."""
    if not folder.is_dir():
        return []
    steps = {int(match.group(1)) for path in folder.iterdir() if (match := _CHECKPOINT_FILE.match(path.name))}
    return sorted(steps, reverse=True)


def _checkpoint_at(
    folder: Path, steps: int, latest: dict[str, Any] | None, with_buffer: bool
) -> tuple[Checkpoint | None, str | None]:
    """The checkpoint at ``steps`` as its records give it, or what is wrong with the records."""
    path = manifest_path(folder, steps)
    manifest = _read_json(path)
    if manifest is None and path.exists():
        return None, f"{path.name} is empty or not a JSON object"
    source, wall_clock = path.name, (manifest or {}).get("wall_clock_s")
    if wall_clock is None and latest is not None and latest.get("timesteps") == steps:
        source, wall_clock = LATEST, latest.get("wall_clock_s")  # a pair saved before manifests existed
    seconds = _seconds(wall_clock)
    if seconds is None:
        return None, f"{source} records wall_clock_s {wall_clock!r}, not a number of seconds"
    buffer = buffer_path(folder, steps) if with_buffer else None
    return Checkpoint(steps, model_path(folder, steps), buffer, seconds), None


def _seconds(value: Any) -> float | None:
    """A recorded wall-clock time in seconds (0 where none was recorded), or ``None`` for a value that is none."""
    if value is None:
        return 0.0
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0 <= value < float("inf"):
        return None  # JSON gives NaN and Infinity too
    return float(value)


def checkpoint_candidates(save_path: str | Path, with_buffer: bool = True) -> tuple[list[Checkpoint], list[str]]:
    """Every checkpoint in ``save_path`` whose files look intact, newest first, and what is wrong with the rest.

    :param save_path: the checkpoint folder.
    :param with_buffer: a checkpoint needs its replay buffer (the runner saves one with every model).
    :return: the intact checkpoints and one line per damaged one (a damaged ``latest.json`` too).
    """
    folder = Path(save_path)
    latest = _read_json(folder / LATEST)
    problems = []
    if (folder / LATEST).exists() and latest is None:
        problems.append(f"{LATEST} is empty or not JSON")
    intact = []
    for steps in _steps_on_disk(folder):
        checkpoint, problem = _checkpoint_at(folder, steps, latest, with_buffer)
        if checkpoint is not None:
            problem = damage(checkpoint)
        if checkpoint is not None and problem is None:
            intact.append(checkpoint)
        else:
            problems.append(problem)
    return intact, problems


def latest_checkpoint(save_path: str | Path) -> Checkpoint | None:
    """The newest checkpoint in ``save_path`` whose files look intact, or ``None`` if there is none."""
    intact, _ = checkpoint_candidates(save_path)
    return intact[0] if intact else None


def has_checkpoint_files(save_path: str | Path) -> bool:
    """Whether ``save_path`` holds any checkpoint file (intact or not): a run that must not restart silently."""
    folder = Path(save_path)  # a .part file is a save that never completed: no checkpoint
    return folder.is_dir() and any(path.name == LATEST or _CHECKPOINT_FILE.match(path.name) for path in folder.iterdir())


class EpochCheckpointCallback(CheckpointCallback):
    """SB3's :class:`CheckpointCallback` (model and replay buffer), saved when a rollout starts.

    It saves at the first rollout start at least ``every`` env steps after the last save (or after
    the start of this session), then writes the pair's manifest and ``latest.json`` and deletes the
    checkpoints older than the newest ``keep`` intact ones (a pixel replay buffer takes gigabytes).

    :param every: env steps between checkpoints.
    :param save_path: the folder.
    :param keep: the most recent intact checkpoints kept.
    :param save_replay_buffer: save the replay buffer too (needed to resume faithfully).
    :param wall_clock_offset: wall-clock seconds of earlier sessions of this run (resumed runs).
    :param session_start: ``time.perf_counter()`` when this session began (default: now), so that the
        recorded wall-clock includes building the envs and the model.
    :param on_save: called with the steps of each checkpoint once it is complete (the run's session log).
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
        on_save: Callable[[int], None] | None = None,
        verbose: int = 0,
    ) -> None:
        if every < 1 or keep < 1:
            raise ValueError(f"need every >= 1 and keep >= 1, got {every} and {keep}")
        super().__init__(
            save_freq=1, save_path=str(save_path), name_prefix="model", save_replay_buffer=save_replay_buffer, verbose=verbose
        )
        self.every = every
        self.keep = keep
        self.wall_clock_offset = wall_clock_offset
        self._session_start = time.perf_counter() if session_start is None else session_start
        self._on_save = on_save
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
        self.num_timesteps = steps
        folder = Path(self.save_path)
        model = model_path(folder, steps)
        _save_renamed(model, self.model.save)
        buffer = buffer_path(folder, steps) if self.save_replay_buffer else None
        if buffer is not None:
            _save_renamed(buffer, self.model.save_replay_buffer)  # type: ignore[attr-defined]
        wall_clock = self.wall_clock_offset + time.perf_counter() - self._session_start
        record = {
            "timesteps": steps,
            "model": model.name,
            "replay_buffer": buffer.name if buffer else None,
            "wall_clock_s": wall_clock,
        }
        write_json_atomically(manifest_path(folder, steps), record)
        write_json_atomically(folder / LATEST, record)
        self._prune()
        if self._on_save is not None:
            self._on_save(steps)
        if self.verbose >= 1:
            print(f"Checkpoint at {steps} steps in {self.save_path}")
        return Checkpoint(steps, model, buffer, wall_clock)

    @property
    def last_save(self) -> int:
        """Env steps at the last checkpoint (or at the start of this session)."""
        return self._last_save

    def _prune(self) -> None:
        """Delete every checkpoint older than the newest ``keep`` intact ones (never one of those)."""
        folder = Path(self.save_path)
        intact, _ = checkpoint_candidates(folder, with_buffer=self.save_replay_buffer)
        if not intact:
            return
        oldest_kept = intact[: self.keep][-1].timesteps
        for steps in _steps_on_disk(folder):
            if steps < oldest_kept:
                for path in (model_path(folder, steps), buffer_path(folder, steps), manifest_path(folder, steps)):
                    path.unlink(missing_ok=True)
        for leftover in folder.glob("*.part"):  # of a save that was killed
            leftover.unlink(missing_ok=True)


def _save_renamed(path: Path, save: Any) -> None:
    """``save(temporary)`` then rename it to ``path``: a killed save leaves only a ``.part`` file."""
    temporary = path.with_name(f"{path.name}.part")  # a suffix, so that SB3 adds none
    save(temporary)
    os.replace(temporary, path)
