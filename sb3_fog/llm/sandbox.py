"""Trial runs of a checked score function in a separate, time- and memory-limited process."""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

# Runs in a fresh interpreter (python -I: no site packages from the user's path, no env variables).
# Only math and numpy can be imported, with a reduced set of builtins; results go to an .npy file.
_RUNNER = r"""
import builtins, json, math, resource, sys
import numpy
cpu_seconds, memory_bytes = int(sys.argv[5]), int(sys.argv[6])
resource.setrlimit(resource.RLIMIT_CPU, (cpu_seconds, cpu_seconds))
if memory_bytes > 0:
    resource.setrlimit(resource.RLIMIT_AS, (memory_bytes, memory_bytes))
source_path, states_path, output_path, function_name = sys.argv[1:5]
states = numpy.load(states_path)
def safe_import(name, globals=None, locals=None, fromlist=(), level=0):
    if name.split(".")[0] not in ("math", "numpy"):
        raise ImportError(f"import of {name} is not allowed")
    return __import__(name, globals, locals, fromlist, level)
allowed = ["abs", "all", "any", "bool", "dict", "enumerate", "float", "int", "isinstance", "len", "list",
           "max", "min", "pow", "range", "round", "set", "sorted", "sum", "tuple", "zip", "map", "filter",
           "reversed", "divmod", "ValueError", "TypeError", "IndexError", "ZeroDivisionError", "Exception",
           "True", "False", "None"]
safe_builtins = {name: getattr(builtins, name) for name in allowed if hasattr(builtins, name)}
safe_builtins["__import__"] = safe_import
namespace = {"__builtins__": safe_builtins, "__name__": "llm_score"}
exec(compile(open(source_path).read(), "llm_score.py", "exec"), namespace)
function = namespace[function_name]
outputs = []
for index, state in enumerate(states):
    try:
        value = function(state.copy())
        outputs.append(float(value))
    except Exception as error:
        print(json.dumps({"index": index, "error": f"{type(error).__name__}: {error}"}))
        sys.exit(3)
numpy.save(output_path, numpy.asarray(outputs, dtype=numpy.float64))
"""


@dataclass
class TrialReport:
    """What a trial run found: ``ok``, the outputs per state, and the reasons for rejection."""

    reasons: list[str] = field(default_factory=list)
    outputs: np.ndarray | None = None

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
) -> TrialReport:
    """Run ``function_name`` of ``source`` on every state in a separate process; check its outputs.

    The child process has a CPU-time limit and an address-space limit and is killed at ``timeout``
    seconds of wall time. Accepted outputs are finite numbers in [0, 1], one per state.

    :param source: the (statically checked) source.
    :param function_name: the score function in it.
    :param states: raw states, shape ``(n, state_dim)``.
    :param timeout: wall-clock limit of the whole run (all states), seconds.
    :param memory_mb: address-space limit of the child (0: none).
    """
    report = TrialReport()
    with tempfile.TemporaryDirectory(prefix="sb3_fog_trial_") as folder:
        source_path, states_path, output_path = (Path(folder) / name for name in ("score.py", "states.npy", "out.npy"))
        source_path.write_text(source)
        np.save(states_path, np.asarray(states, dtype=np.float64))
        command = [sys.executable, "-I", "-c", _RUNNER, str(source_path), str(states_path), str(output_path),
                   function_name, str(max(1, int(timeout) + 1)), str(memory_mb * 2**20)]
        try:
            result = subprocess.run(command, capture_output=True, text=True, timeout=timeout, cwd=folder)
        except subprocess.TimeoutExpired:
            report.reasons.append(f"the function did not finish on {len(states)} states within {timeout:g} s "
                                  "(an endless loop or far too slow)")
            return report
        if result.returncode == 3:
            failure = json.loads(result.stdout.strip().splitlines()[-1])
            report.reasons.append(f"the function raised {failure['error']} on state {_show(states[failure['index']])}")
            return report
        if result.returncode != 0:
            tail = (result.stderr.strip().splitlines() or ["(no message)"])[-1]
            report.reasons.append(f"the trial process failed (exit code {result.returncode}): {tail}")
            return report
        outputs = np.load(output_path)
    if outputs.shape != (len(states),):
        report.reasons.append(f"expected one output per state ({len(states)}), got shape {outputs.shape}")
        return report
    bad = ~np.isfinite(outputs) | (outputs < 0.0) | (outputs > 1.0)
    if bad.any():
        index = int(np.flatnonzero(bad)[0])
        report.reasons.append(
            f"the function returned {float(outputs[index])!r} on state {_show(states[index])}; scores must be in [0, 1] "
            f"({int(bad.sum())} of {len(states)} outputs out of range)"
        )
        return report
    report.outputs = outputs
    return report
