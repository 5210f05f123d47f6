"""A :class:`~sb3_fog.scores.Score` whose function runs in a confined worker process, never here."""

from __future__ import annotations

import threading
from typing import Any

import numpy as np

from sb3_fog.llm.worker import Sandbox, ScoreWorker, WorkerFailure, first_out_of_range
from sb3_fog.scores.base import Score, ScoreError


def _show(state: np.ndarray) -> str:
    return np.array2string(np.asarray(state), precision=4, separator=", ", max_line_width=120)


class SandboxedScore(Score):
    """An LLM-written function of one raw state, run batch by batch in a :class:`ScoreWorker`.

    The values follow :class:`sb3_fog.scores.StateScore`: a flag (bool, or 0 / 1) becomes 1 or
    ``alpha``, a float is used as it is. A batch costs one round trip through the worker's pipe.

    The worker starts at the first call. If the function raises, returns a non-number, takes longer
    than ``timeout`` on a batch (the worker is then killed) or its worker dies, the call raises a
    :class:`ScoreError` naming the score, which stops training; the next call would start a fresh
    worker. A worker that is gone *between* calls (closed, or in a process that was handed this
    score) is restarted without a word. :meth:`close` (or garbage collection, or the interpreter's
    exit) stops it. A pickled score carries its source, not its worker: the process that unpickles
    it (e.g. a ``SubprocVecEnv`` worker) starts its own.

    :param source: the function's source (as checked by :func:`sb3_fog.llm.check_source`).
    :param function_name: the function to call.
    :param alpha: the score of undesirable states when the function returns flags.
    :param name: shown in errors and logs.
    :param timeout: wall-clock limit of one batch, seconds.
    :param memory_mb: the worker's address-space limit.
    :param path: the file the source came from (for provenance only).
    :param allow_unconfined: run the function even where the worker lacks a required layer (a
        ``RuntimeWarning`` names them); by default the first call raises a :class:`ScoreError` then,
        before the function has run.
    """

    prefers_batches = True  # one pipe round trip per call: batch the envs' states (VecStateScoring)

    def __init__(self, source: str, function_name: str = "score", alpha: float = 0.0, name: str = "score",
                 timeout: float = 10.0, memory_mb: int = 2048, path: str | None = None,
                 allow_unconfined: bool = False) -> None:  # fmt: skip
        if isinstance(alpha, bool) or not (isinstance(alpha, (int, float)) and 0.0 <= float(alpha) <= 1.0):
            raise ValueError(f"alpha must be a number in [0, 1], got {alpha!r}")
        if not timeout > 0:
            raise ValueError(f"timeout must be > 0 seconds, got {timeout!r}")
        self.source, self.function_name, self.alpha = source, function_name, float(alpha)
        self.name, self.timeout, self.memory_mb, self.path = name, float(timeout), int(memory_mb), path
        self.allow_unconfined = bool(allow_unconfined)
        self._worker: ScoreWorker | None = None
        self._lock = threading.Lock()

    @property
    def sandbox(self) -> Sandbox | None:
        """The confinement layers of the current worker (``None`` before the first call)."""
        return self._worker.sandbox if self._worker is not None and self._worker.alive else None

    def start(self) -> Sandbox:
        """Start the worker now instead of at the first call (e.g. to see its :attr:`sandbox`)."""
        with self._lock:
            if self.sandbox is not None:
                return self.sandbox
            try:
                return self._ensure_worker().start()
            except WorkerFailure as failure:
                raise ScoreError(f"score {self.name!r} {failure.reason}") from None

    def _ensure_worker(self) -> ScoreWorker:
        if self._worker is None:
            self._worker = ScoreWorker(self.source, self.function_name, memory_mb=self.memory_mb, call_timeout=self.timeout,
                                       allow_unconfined=self.allow_unconfined)  # fmt: skip
        return self._worker

    def score_batch(self, states: np.ndarray) -> np.ndarray:
        states = np.asarray(states)
        with self._lock:
            try:
                values, flags = self._ensure_worker().call(states)
            except WorkerFailure as failure:
                where = "" if failure.index is None else f" on state {failure.index} of the batch: {_show(states[failure.index])}"
                raise ScoreError(f"score {self.name!r} {failure.reason}{where}") from None
        if flags.all():  # flags: 1 when desirable, alpha otherwise (StateScore's reading); all flags is the usual case
            values = np.where(values != 0.0, 1.0, self.alpha)
        elif flags.any():
            values[flags] = np.where(values[flags] != 0.0, 1.0, self.alpha)
        bad = first_out_of_range(values)
        if bad is not None:  # said here in fixed words: checked_scores would print the value itself
            index, what = bad
            raise ScoreError(f"score {self.name!r} returned {what} on state {index} of the batch: {_show(states[index])}; "
                             "scores must be finite and in [0, 1]")
        return values

    def close(self) -> None:
        """Stop the worker (a later call starts a fresh one)."""
        with self._lock:
            if self._worker is not None:
                self._worker.close()
            self._worker = None

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_worker"], state["_lock"] = None, None  # a process and a lock do not travel
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._lock = threading.Lock()
