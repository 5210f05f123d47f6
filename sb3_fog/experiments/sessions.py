"""Which host, code and session trained which steps of a run: ``sessions.jsonl`` in the run folder.

A run of many hours is trained in several sessions, on whichever machine is up, from a frozen
checkout of the code. Every session appends to the log, one JSON object a line:

- ``start``: a session id, the host name, ``lscpu``'s model line and the core count, the code
  (sb3_fog's version, the git commit of the checkout it was imported from and whether that checkout
  had uncommitted changes), the versions of torch, numpy, SB3, Gymnasium and MuJoCo (they live outside
  the checkout), and the step it starts from (its checkpoint's, or 0);
- ``checkpoint``: each checkpoint the session saved, with its step;
- ``end``: the step the session finished at (a killed session has none: its steps after its last
  checkpoint were trained again by the next session).

:func:`trained_steps` reads the log back as ``(session start record, first step, last kept step)``.
Appending never rewrites what earlier sessions wrote.
"""

from __future__ import annotations

import datetime
import importlib.metadata
import json
import os
import platform
import subprocess
import uuid
from pathlib import Path
from typing import Any

import torch as th

import sb3_fog
from sb3_fog.evaluation.reevaluation import cpu_model

SESSIONS_FILE = "sessions.jsonl"


def code_commit(package_dir: Path | None = None) -> dict[str, Any]:
    """The git commit of the checkout sb3_fog was imported from, and whether it had uncommitted changes."""
    folder = package_dir or Path(sb3_fog.__file__).resolve().parent

    def git(*args: str) -> str | None:
        try:
            done = subprocess.run(["git", "-C", str(folder), *args], capture_output=True, text=True, timeout=30)
        except (OSError, subprocess.SubprocessError):
            return None
        return done.stdout.strip() if done.returncode == 0 else None

    commit = git("rev-parse", "HEAD")
    status = git("status", "--porcelain", "--untracked-files=no", "--", ".") if commit else None
    return {"version": sb3_fog.__version__, "commit": commit, "uncommitted_changes": bool(status) if commit else None,
            "path": str(folder)}  # fmt: skip


def _versions() -> dict[str, str | None]:
    """The versions of the libraries whose arithmetic a run depends on (they can change under a frozen checkout)."""
    found: dict[str, str | None] = {}
    for name in ("torch", "numpy", "stable-baselines3", "gymnasium", "mujoco"):
        try:
            found[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            found[name] = None
    return found


def _now() -> str:
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")


class SessionLog:
    """Appends this session's records to ``sessions.jsonl`` in ``run_dir``.

    :param run_dir: the run folder.
    :param start_steps: the step this session starts from.
    """

    def __init__(self, run_dir: str | Path, start_steps: int) -> None:
        self.path = Path(run_dir) / SESSIONS_FILE
        self.session = uuid.uuid4().hex[:12]
        self._append({
            "event": "start", "session": self.session, "at": _now(), "steps": int(start_steps),
            "host": platform.node(), "cpu": cpu_model(), "cores": os.cpu_count(), "code": code_commit(),
            "torch": th.__version__, "packages": _versions(), "pid": os.getpid(),
        })  # fmt: skip

    def checkpoint(self, steps: int) -> None:
        """Record a checkpoint this session saved at ``steps``."""
        self._append({"event": "checkpoint", "session": self.session, "at": _now(), "steps": int(steps)})

    def end(self, steps: int) -> None:
        """Record that this session finished at ``steps``."""
        self._append({"event": "end", "session": self.session, "at": _now(), "steps": int(steps)})

    def _append(self, record: dict[str, Any]) -> None:
        with open(self.path, "a", encoding="utf-8") as file:  # one write a line: a killed session leaves whole lines
            file.write(json.dumps(record) + "\n")
            file.flush()
            os.fsync(file.fileno())


def read_sessions(run_dir: str | Path) -> list[dict[str, Any]]:
    """The records of ``sessions.jsonl`` (an unreadable line, e.g. cut by a crash, is skipped)."""
    path = Path(run_dir) / SESSIONS_FILE
    if not path.is_file():
        return []
    records = []
    for line in path.read_text(encoding="utf-8", errors="replace").splitlines():
        try:
            record = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(record, dict) and isinstance(record.get("steps"), int):
            records.append(record)
    return records


def trained_steps(run_dir: str | Path) -> list[tuple[dict[str, Any], int, int]]:
    """Per session, in order: its start record, the step it started from and the last step it kept.

    A session keeps the steps up to its end, or, if it was killed, up to its last checkpoint (the
    next session resumed from there); a session that saved nothing kept none (last = first).
    """
    sessions: dict[str, tuple[dict[str, Any], int]] = {}
    for record in read_sessions(run_dir):
        name = record.get("session")
        if record.get("event") == "start":
            sessions[name] = (record, record["steps"])
        elif name in sessions and record.get("event") in ("checkpoint", "end"):
            start, kept = sessions[name]
            sessions[name] = (start, max(kept, record["steps"]))
    return [(start, start["steps"], kept) for start, kept in sessions.values()]
