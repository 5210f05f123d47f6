"""One trainer per run folder: an exclusive ``flock`` on ``OUT/.lock``, held for the whole of training.

Two processes training into one folder overwrite each other's checkpoints and prune each other's
files (a sweep started again while an orphaned worker of the first one still trains). The lock is
taken with ``fcntl.flock(LOCK_EX | LOCK_NB)``: the kernel drops it when its holder dies, however it
dies, so a lock file left behind by a killed process never blocks a later run; the file itself is
kept (deleting a lock file while others may have it open lets two holders in). The holder writes
its process id into the file, for the message of whoever finds the folder locked.

On systems without ``fcntl`` (Windows) runs are not locked.
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]

#: The lock file in a run folder (hidden: it is no result of the run).
LOCK_FILE = ".lock"
#: How long a trainer retries a held lock: :func:`is_locked` holds it (shared) for an instant.
_RETRY_SECONDS = 0.5


class RunLockedError(RuntimeError):
    """Another process is training in this run folder."""


def _holder(path: Path) -> str:
    try:
        pid = path.read_text(encoding="utf-8").strip()
    except OSError:
        pid = ""
    return f"process {pid}" if pid.isdigit() else "another process"


def _try_lock(descriptor: int) -> bool:
    deadline = time.monotonic() + _RETRY_SECONDS
    while True:
        try:
            fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return True
        except BlockingIOError:
            if time.monotonic() >= deadline:
                return False
            time.sleep(0.05)


@contextmanager
def run_lock(out_dir: str | Path) -> Iterator[Path]:
    """Hold the exclusive lock of the run folder ``out_dir`` (created if missing) inside the block.

    Example::

        with run_lock("runs/tiny"):
            ...  # train; a second process gets RunLockedError meanwhile

    :param out_dir: the run folder.
    :return: the lock file's path.
    :raises RunLockedError: another live process holds the lock; the message names the folder.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / LOCK_FILE
    if fcntl is None:  # pragma: no cover - Windows
        yield path
        return
    descriptor = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        if not _try_lock(descriptor):
            raise RunLockedError(
                f"{out} is locked: {_holder(path)} is training in it (lock file {path}); wait for it to finish, "
                "stop it, or choose another --out"
            )
        os.ftruncate(descriptor, 0)
        os.write(descriptor, f"{os.getpid()}\n".encode())
        yield path
    finally:
        os.close(descriptor)  # closing the only descriptor releases the lock


def is_locked(out_dir: str | Path) -> bool:
    """Whether a live process holds the lock of ``out_dir`` (a lock file alone does not count)."""
    path = Path(out_dir) / LOCK_FILE
    if fcntl is None or not path.is_file():
        return False
    descriptor = os.open(path, os.O_RDONLY)
    try:
        fcntl.flock(descriptor, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    finally:
        os.close(descriptor)
    return False
