"""The parent side of a score worker: a confined process that runs one LLM-written function.

The trial run (:func:`sb3_fog.llm.trial_run`) and training (:class:`sb3_fog.llm.SandboxedScore`)
both go through :class:`ScoreWorker`; this process never runs the function's source. The worker
(:mod:`sb3_fog.llm.runner`) confines itself (:mod:`sb3_fog.llm.confine`) before it runs the source
and then answers batches of states over a pipe, each within a time limit; on a timeout its whole
process group is killed. Its replies are read as untrusted numbers: every failure becomes a
fixed-form :class:`WorkerFailure` built from this side's own words, never from text the worker sent.
"""

from __future__ import annotations

import json
import math
import os
import select
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import time
import warnings
import weakref
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sb3_fog.llm import confine, runner
from sb3_fog.llm.allowlist import BUILTINS, MODULES, VALUE_ATTRIBUTES, exception_names

RUNNER = Path(runner.__file__)
_WARNED: set[frozenset[str]] = set()


class WorkerFailure(Exception):
    """The function (or its worker) failed; ``reason`` is fixed-form, ``index`` the state it failed on."""

    def __init__(self, reason: str, index: int | None = None) -> None:
        super().__init__(reason)
        self.reason = reason
        self.index = index


@dataclass(frozen=True)
class Sandbox:
    """The confinement a worker reported before any untrusted code ran (see :mod:`sb3_fog.llm.confine`)."""

    layers: int
    landlock_abi: int
    uid: int

    def has(self, layer: int) -> bool:
        return bool(self.layers & layer)

    @property
    def applied(self) -> list[str]:
        return [name for bit, name in confine.LAYER_NAMES.items() if self.layers & bit]

    @property
    def missing(self) -> list[str]:
        return [name for bit, name in confine.LAYER_NAMES.items() if not self.layers & bit]


def first_out_of_range(values: np.ndarray) -> tuple[int, str] | None:
    """The first value that is not a score in [0, 1], and what it is, in words.

    The words are fixed: a value the function returned could carry what it read, so messages say
    "above 1" and never the number.
    """
    bad = ~np.isfinite(values) | (values < 0.0) | (values > 1.0)
    if not bad.any():
        return None
    index = int(np.flatnonzero(bad)[0])
    value = float(values[index])
    kind = "NaN" if math.isnan(value) else "an infinite value" if math.isinf(value) else "a value above 1" if value > 1 else "a value below 0"
    return index, f"{kind} ({int(bad.sum())} of {len(values)} outside [0, 1])"


def _worker_env() -> dict[str, str]:
    # Nothing of this process's environment (API keys) reaches the worker; one BLAS thread keeps it
    # single-threaded, which unshare(CLONE_NEWUSER) needs and RLIMIT_NPROC = 0 would forbid later.
    env = {name: "1" for name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}
    # LD_LIBRARY_PATH: some Python builds need it to start at all; OPENBLAS_*: set on processors where
    # an older OpenBLAS computes wrong results or crashes without them
    for name in ("LD_LIBRARY_PATH", "OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE"):
        if name in os.environ:
            env[name] = os.environ[name]
    return env


def _stop(process: subprocess.Popen[bytes], folder: str, owner: int) -> None:
    """Kill the worker's process group and remove its folder (also at garbage collection and exit)."""
    if os.getpid() != owner:  # a forked child inherited the handle: the worker is its parent's
        return
    if process.returncode is None:  # not reaped yet: its pid (and group id) cannot have been reused
        try:
            os.killpg(process.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        process.kill()
    try:
        process.wait(timeout=10)
    except subprocess.TimeoutExpired:
        pass
    for stream in (process.stdin, process.stdout):
        if stream is not None:
            stream.close()
    if os.path.isdir(folder):
        os.chmod(folder, 0o700)
        shutil.rmtree(folder, ignore_errors=True)


class ScoreWorker:
    """A confined worker process that runs ``function_name`` of ``source`` on batches of states.

    Example::

        worker = ScoreWorker("def score(state):\\n    return state[0] > 0\\n", "score")
        values, flags = worker.call(np.array([[1.0], [-1.0]]))   # [1, 0], both flags
        worker.close()

    :param source: the function's source (it runs only in the worker).
    :param function_name: the function to call.
    :param memory_mb: the worker's address-space limit.
    :param call_timeout: wall-clock limit of one call (one batch), seconds; also its CPU-time limit.
    :param start_timeout: wall-clock limit for the interpreter and numpy to start.
    :param skip_layers: optional layers to leave out, as on a kernel without them (for tests):
        ``"namespaces"`` (network namespace and chroot), ``"landlock"``.
    """

    def __init__(self, source: str, function_name: str, memory_mb: int = 2048, call_timeout: float = 10.0,
                 start_timeout: float = 60.0, skip_layers: tuple[str, ...] = ()) -> None:  # fmt: skip
        if call_timeout <= 0 or start_timeout <= 0:
            raise ValueError("timeouts must be > 0 seconds")
        if not set(skip_layers) <= {"namespaces", "landlock"}:
            raise ValueError(f"skip_layers may name 'namespaces' and 'landlock', got {skip_layers}")
        self.skip_layers = tuple(skip_layers)
        self.source, self.function_name = source, function_name
        self.memory_mb, self.call_timeout, self.start_timeout = memory_mb, call_timeout, start_timeout
        self.sandbox: Sandbox | None = None
        self._names = exception_names()
        self._process: subprocess.Popen[bytes] | None = None
        self._owner = os.getpid()
        self._limit = call_timeout
        self._pending = bytearray()  # bytes read from the worker beyond the last reply part
        self._finalizer: weakref.finalize | None = None

    # ---------------------------------------------------------------------------------- lifecycle
    @property
    def alive(self) -> bool:
        return self._process is not None and self._process.poll() is None and self._owner == os.getpid()

    def start(self) -> Sandbox:
        """Start the worker: interpreter, numpy, confinement, then the source (its module level).

        :raises WorkerFailure: when it cannot start or the source fails to load.
        """
        self.close()
        folder = tempfile.mkdtemp(prefix="sb3_fog_score_")
        os.chmod(folder, 0o500)  # empty and unwritable: the worker's root (or working folder)
        try:
            process = subprocess.Popen(
                [sys.executable, "-I", str(RUNNER)], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                stderr=subprocess.DEVNULL, cwd=folder, env=_worker_env(), close_fds=True, start_new_session=True,
            )  # fmt: skip
        except BaseException:
            os.rmdir(folder)  # no worker: nothing may be left behind
            raise
        self._process, self._owner, self._pending = process, os.getpid(), bytearray()
        assert process.stdin is not None
        os.set_blocking(process.stdin.fileno(), False)
        self._finalizer = weakref.finalize(self, _stop, process, folder, self._owner)
        config = {
            "source": self.source, "function": self.function_name, "folder": folder,
            "memory_bytes": self.memory_mb * 2**20, "cpu_seconds": math.ceil(self.call_timeout),
            "builtins": sorted(BUILTINS), "modules": sorted(MODULES), "exceptions": self._names,
            "skip": list(self.skip_layers),
            "warm_up_modules": {name: sorted(members) for name, members in MODULES.items() if name != "math"},
            "warm_up_attributes": sorted(VALUE_ATTRIBUTES),
        }  # fmt: skip
        payload = json.dumps(config).encode()
        deadline = time.monotonic() + self.start_timeout
        self._send(runner.CONFIG_LENGTH.pack(len(payload)) + payload, deadline, "start")
        magic, layers, abi, uid = runner.HELLO.unpack(self._receive(runner.HELLO.size, deadline, "start"))
        if magic != runner.MAGIC:
            self._fail("its worker broke the protocol")
        self.sandbox = Sandbox(layers, abi, uid)
        # it is inside the folder now (its root or working folder): remove it, so that nothing is left
        # behind even by a process that exits without finalizers (a SubprocVecEnv worker's os._exit)
        os.rmdir(folder)
        self._warn_missing(self.sandbox)
        status, code, _, line, _ = runner.REPLY.unpack(self._receive(runner.REPLY.size, self._deadline(), "load"))
        if status == runner.LOAD_FAILED:
            self._fail(f"raised {self._name(code)} (line {line}) while its file loaded")
        if status == runner.NO_FUNCTION:
            self._fail(f"defines no function {self.function_name}()")
        if status != runner.OK:
            self._fail("its worker broke the protocol")
        return self.sandbox

    def close(self) -> None:
        """Stop the worker (a later :meth:`call` starts a fresh one)."""
        if self._finalizer is not None:
            self._finalizer()
        self._process, self._finalizer = None, None

    def __enter__(self) -> ScoreWorker:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -------------------------------------------------------------------------------------- calls
    def call(self, states: np.ndarray, timeout: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Run the function on every state of a batch in one round trip (starting the worker if needed).

        :param states: shape ``(B, *state_shape)``; float32 stays float32, anything else becomes float64.
        :param timeout: this call's wall-clock limit (default: ``call_timeout``).
        :return: float64 values and a bool mask of the flags (bools, 0 / 1) among them.
        :raises WorkerFailure: when the function raises, returns a non-number, or takes too long, or
            the worker dies; the worker is then stopped, except after a raise or a non-number.
        """
        states = np.asarray(states)
        if states.ndim < 1 or states.ndim - 1 > runner.MAX_STATE_DIMS:
            raise ValueError(f"states must have shape (B, *state_shape), got {states.shape}")
        if not self.alive:
            self.start()
        dtype_code = 1 if states.dtype == np.float32 else 0
        data = np.ascontiguousarray(states, dtype=runner.DTYPES[dtype_code])
        count, shape = len(data), data.shape[1:]
        request = runner.REQUEST.pack(count, dtype_code, len(shape)) + struct.pack(f"<{len(shape)}q", *shape)
        deadline = self._deadline(timeout)
        self._send(request + data.tobytes(), deadline, "call", count)
        status, code, index, line, answered = runner.REPLY.unpack(self._receive(runner.REPLY.size, deadline, "call", count))
        if status == runner.OK and answered == count:
            body = self._receive(9 * count, deadline, "call", count)
            flags = body[8 * count :]
            if not flags.translate(None, b"\x00\x01"):  # every flag byte is 0 or 1
                return np.frombuffer(body[: 8 * count], dtype="<f8").copy(), np.frombuffer(flags, dtype=np.bool_).copy()
        elif status in (runner.RAISED, runner.NOT_A_NUMBER) and 0 <= index < count:
            if status == runner.RAISED:
                raise WorkerFailure(f"raised {self._name(code)} (line {line})", int(index))
            raise WorkerFailure("returned something that is not a number", int(index))
        self._fail("its worker broke the protocol")
        raise AssertionError  # unreachable: _fail raises

    # ----------------------------------------------------------------------------------- plumbing
    def _deadline(self, timeout: float | None = None) -> float:
        self._limit = self.call_timeout if timeout is None else timeout  # for the timeout message
        return time.monotonic() + self._limit

    def _name(self, code: int) -> str:
        return self._names[code] if 0 <= code < len(self._names) else "an exception"

    def _fail(self, reason: str, index: int | None = None) -> None:
        self.close()
        raise WorkerFailure(reason, index)

    def _timeout(self, stage: str, count: int) -> None:
        if stage == "start":
            self._fail(f"its worker did not start within {self.start_timeout:g} s")
        what = "load its file" if stage == "load" else f"finish a batch of {count} states"
        self._fail(f"did not {what} within {self._limit:g} s (an endless loop or far too slow); its worker was killed")

    def _died(self, stage: str, count: int) -> None:
        assert self._process is not None
        try:
            code = self._process.wait(timeout=5)
        except subprocess.TimeoutExpired:
            code = None
        if code is not None and code < 0:
            cause = f"signal {signal.Signals(-code).name}" if -code in signal.valid_signals() else f"signal {-code}"
            cause += " (the CPU-time limit)" if -code == signal.SIGXCPU else ""
        else:
            cause = f"exit code {code}"
        what = "while starting" if stage == "start" else f"on a batch of {count} states" if stage == "call" else "while its file loaded"
        self._fail(f"its worker process died {what} ({cause})")

    def _send(self, data: bytes, deadline: float, stage: str, count: int = 0) -> None:
        assert self._process is not None and self._process.stdin is not None
        fd, view = self._process.stdin.fileno(), memoryview(data)
        while view:
            try:  # non-blocking (set at start): a worker that stops reading must not block this process
                view = view[os.write(fd, view):]
                continue
            except BlockingIOError:
                pass
            except BrokenPipeError:
                self._died(stage, count)
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([], [fd], [], left)[1]:
                self._timeout(stage, count)

    def _receive(self, size: int, deadline: float, stage: str, count: int = 0) -> bytes:
        assert self._process is not None and self._process.stdout is not None
        fd = self._process.stdout.fileno()
        while len(self._pending) < size:  # a reply is one write: usually one read takes all of it
            remaining = deadline - time.monotonic()
            if remaining <= 0 or not select.select([fd], [], [], remaining)[0]:
                self._timeout(stage, count)
            chunk = os.read(fd, max(size - len(self._pending), 1 << 16))
            if not chunk:
                self._died(stage, count)
            self._pending += chunk
        data = bytes(self._pending[:size])
        del self._pending[:size]
        return data

    @staticmethod
    def _warn_missing(sandbox: Sandbox) -> None:
        main = confine.NETWORK_NAMESPACE | confine.CHROOT | confine.LANDLOCK_FILES
        missing = frozenset(name for bit, name in confine.LAYER_NAMES.items() if bit & main and not sandbox.has(bit))
        if missing and missing not in _WARNED:
            _WARNED.add(missing)
            warnings.warn(f"the LLM score worker runs without: {', '.join(sorted(missing))} (not available here); "
                          "see docs/scores.md for what the other layers still guarantee", RuntimeWarning, stacklevel=3)
