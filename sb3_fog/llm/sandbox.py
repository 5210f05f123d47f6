"""Trial runs of a score function in the same confined worker that training uses."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from sb3_fog.llm.worker import Sandbox, ScoreWorker, WorkerFailure, first_out_of_range


@dataclass
class TrialReport:
    """What a trial run found: ``ok``, the outputs per state, the reasons for rejection, the worker's confinement."""

    reasons: list[str] = field(default_factory=list)
    outputs: np.ndarray | None = None
    sandbox: Sandbox | None = None

    @property
    def ok(self) -> bool:
        return not self.reasons


def _show(state: np.ndarray) -> str:
    return np.array2string(state, precision=3, separator=", ", max_line_width=200)


def trial_run(
    source: str,
    function_name: str,
    states: np.ndarray,
    timeout: float = 10.0,
    memory_mb: int = 2048,
    allow_unconfined: bool = False,
) -> TrialReport:
    """Run ``function_name`` of ``source`` on every state in a confined worker; check its outputs.

    The worker is :class:`sb3_fog.llm.worker.ScoreWorker`, as in training: all states go in one
    batch, which must finish within ``timeout`` seconds of wall time (and of CPU time), or the
    worker is killed. Accepted outputs are finite numbers in [0, 1], one per state (flags count as
    1 / 0). The reasons hold only fixed-form text and the states passed in, never anything the
    function printed or read.

    :param source: the (statically checked) source.
    :param function_name: the score function in it.
    :param states: raw states, shape ``(n, state_dim)``.
    :param timeout: wall-clock limit of the whole run (all states), seconds.
    :param memory_mb: address-space limit of the worker.
    :param allow_unconfined: run even where the worker lacks a required layer (it warns); by default
        that is a reason for rejection, given before the function has run.
    """
    report = TrialReport()
    states = np.asarray(states, dtype=np.float64)
    with ScoreWorker(source, function_name, memory_mb=memory_mb, call_timeout=timeout, allow_unconfined=allow_unconfined) as worker:
        try:
            outputs, _ = worker.call(states)
        except WorkerFailure as failure:
            where = "" if failure.index is None else f" on state {_show(states[failure.index])}"
            report.reasons.append(f"the function {failure.reason}{where}")
            return report
        finally:
            report.sandbox = worker.sandbox
    bad = first_out_of_range(outputs)
    if bad is not None:
        index, what = bad
        report.reasons.append(f"the function returned {what} on state {_show(states[index])}; scores must be in [0, 1]")
        return report
    report.outputs = outputs
    return report
