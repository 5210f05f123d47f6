"""Resuming a run: the newest checkpoint that loads, falling back to older ones, or a clear error.

A run folder's checkpoints can be damaged after they were written (an empty ``latest.json``, a
model or buffer cut short by a full disk or an interrupted copy). Resuming never restarts from step
0 because of that: it loads the newest pair that :func:`checkpoint_candidates` finds intact, and if
loading it fails all the same (damage inside a file), the next older one, saying so with a
:class:`CheckpointWarning`. When checkpoint files exist but none loads, :class:`CheckpointError`
names them and says what to do.
"""

from __future__ import annotations

import pickle
import warnings
import zipfile
import zlib
from collections.abc import Callable
from pathlib import Path
from typing import Any

from sb3_fog.experiments.checkpoints import Checkpoint, CheckpointError, checkpoint_candidates, has_checkpoint_files


class CheckpointWarning(UserWarning):
    """A damaged checkpoint was skipped: the run resumes from an older one."""


def _what_to_do(folder: Path) -> str:
    return (
        f"restore the files from a copy, or delete {folder} to train the run again from step 0 "
        "(or train into another --out)"
    )


def resume_candidates(folder: Path) -> list[Checkpoint]:
    """The checkpoints to try, newest first; empty for a run that has none at all.

    :param folder: the run's checkpoint folder.
    :raises CheckpointError: checkpoint files exist but none looks intact.
    """
    intact, problems = checkpoint_candidates(folder)
    if problems:
        message = f"skipped damaged checkpoint files in {folder}: " + "; ".join(problems)
        if intact:
            warnings.warn(f"{message}; resuming from the checkpoint at {intact[0].timesteps} steps", CheckpointWarning, 3)
    if not intact and has_checkpoint_files(folder):
        details = "; ".join(problems) or "no model_<steps>_steps.zip with its replay buffer"
        raise CheckpointError(f"no intact checkpoint to resume from in {folder} ({details}): {_what_to_do(folder)}")
    return intact


def is_damage(error: BaseException) -> bool:
    """Whether a load failed because a checkpoint file is damaged (cut short, garbled, missing), as
    opposed to anything else (memory, device, a wrong env), where falling back would lose progress."""
    if isinstance(error, (zipfile.BadZipFile, pickle.UnpicklingError, EOFError, zlib.error, AssertionError, KeyError, OSError)):
        return True  # SB3 asserts "No data found" on an empty archive; a missing file is an OSError
    # torch.load of a cut zip: "PytorchStreamReader failed reading zip archive"
    return isinstance(error, RuntimeError) and any(word in str(error) for word in ("zip", "archive", "PytorchStreamReader"))


def load_newest(
    candidates: list[Checkpoint], load: Callable[[Checkpoint], Any], folder: Path
) -> tuple[Any, Checkpoint]:
    """``load`` the newest checkpoint that loads; warn about each one that did not.

    :param candidates: from :func:`resume_candidates`, newest first (not empty).
    :param load: builds the model from a checkpoint (model and replay buffer).
    :param folder: the checkpoint folder, for the messages.
    :return: the loaded model and its checkpoint.
    :raises CheckpointError: none of them loads; every file and its error are named.
    """
    failures = []
    for checkpoint in candidates:
        try:
            model = load(checkpoint)
        except Exception as error:
            if not is_damage(error):
                raise  # out of memory, a device or an env mismatch: not the files' fault, so no fallback
            files = ", ".join(path.name for path in (checkpoint.model, checkpoint.replay_buffer) if path is not None)
            failures.append(f"{files}: {type(error).__name__}: {error}")
            continue
        if failures:
            warnings.warn(
                f"could not load the newer checkpoints in {folder} ({'; '.join(failures)}); "
                f"resumed from the one at {checkpoint.timesteps} steps",
                CheckpointWarning,
                2,
            )
        return model, checkpoint
    raise CheckpointError(f"no checkpoint in {folder} could be loaded ({'; '.join(failures)}): {_what_to_do(folder)}")
