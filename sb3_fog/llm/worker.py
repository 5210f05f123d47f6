"""The parent side of a score worker: a confined process that runs one LLM-written function.

The trial run (:func:`sb3_fog.llm.trial_run`) and training (:class:`sb3_fog.llm.SandboxedScore`)
both go through :class:`ScoreWorker`; this process never runs the function's source. The worker
(:mod:`sb3_fog.llm.runner`) confines itself (:mod:`sb3_fog.llm.confine`) and reports its layers;
only when it has every required one (or the caller allowed less) does this side let it run the
source. It then answers batches of states over a pipe, each within a time limit; on a timeout its
whole process group is killed. Its replies are read as untrusted numbers: every failure becomes a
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

from sb3_fog.extras import MissingExtra, available
from sb3_fog.llm import confine, runner
from sb3_fog.llm.allowlist import BUILTINS, MODULES, VALUE_ATTRIBUTES, exception_names

RUNNER = Path(runner.__file__)
#: How long a call waits awake for its reply before it sleeps in select: about a small batch's round trip.
SPIN_SECONDS = 200e-6
_WARNED: set[frozenset[str]] = set()


class WorkerFailure(Exception):
    """The function (or its worker) failed; ``reason`` is fixed-form, ``index`` the state it failed on."""

    def __init__(self, reason: str, index: int | None = None) -> None:
        super().__init__(reason)
        self.reason = reason
        self.index = index


class SandboxUnavailable(WorkerFailure):
    """The worker could not get every required layer here, and the caller did not allow running without."""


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

    @property
    def missing_required(self) -> list[str]:
        """The required layers it lacks (:data:`sb3_fog.llm.confine.REQUIRED`, and chroot or Landlock)."""
        return confine.missing(self.layers)

    @property
    def complete(self) -> bool:
        """Whether it has every required layer: the only confinement LLM-written code runs in by default."""
        return not self.missing_required


def _seccomp_hint(sandbox: Sandbox) -> str:
    """Where the seccomp layer is missing for want of its binding: the extra that installs it."""
    if sandbox.has(confine.SECCOMP) or available("pyseccomp"):
        return ""  # applied, or the binding is there and the kernel or libseccomp lacks it
    return f". {MissingExtra('Seccomp filters', 'pyseccomp')}"


def first_out_of_range(values: np.ndarray) -> tuple[int, str] | None:
    """The first value that is not a score in [0, 1], and what it is, in words.

    The words are fixed: a value the function returned could carry what it read, so messages say
    "above 1" and never the number.
    """
    if len(values) == 0 or (values.min() >= 0.0 and values.max() <= 1.0):  # NaN fails both comparisons
        return None
    bad = ~np.isfinite(values) | (values < 0.0) | (values > 1.0)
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


def _exited(pid: int, timeout: float) -> bool:
    """Whether the child ``pid`` exits within ``timeout`` s, leaving it unreaped (its pid stays taken)."""
    deadline = time.monotonic() + timeout
    while True:
        try:
            if os.waitid(os.P_PID, pid, os.WEXITED | os.WNOHANG | os.WNOWAIT) is not None:
                return True
        except ChildProcessError:
            return True
        if time.monotonic() > deadline:
            return False
        time.sleep(0.002)


def _stop(process: subprocess.Popen[bytes], folder: str, owner: int) -> None:
    """Stop the worker and remove its folder (also at garbage collection and exit).

    ``SIGTERM`` asks the worker's first process to kill and reap the confined one (which is not this
    process's child); then the whole process group gets ``SIGKILL``, before the first process is
    reaped, so that its pid (the group's id) cannot have been reused by then.
    """
    if os.getpid() != owner:  # a forked child inherited the handle: the worker is its parent's
        return
    if process.returncode is None:
        try:
            process.send_signal(signal.SIGTERM)
            _exited(process.pid, 2.0)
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
    :param call_timeout: wall-clock limit of one call (one batch), seconds: the worker is killed then.
    :param start_timeout: wall-clock limit for the interpreter and numpy to start.
    :param allow_unconfined: run the code even where a required layer is missing (a
        ``RuntimeWarning`` names them); by default such a worker is stopped before the code runs
        and :class:`SandboxUnavailable` is raised.
    :param cpu_seconds: the worker's CPU-time limit over its whole life (``RLIMIT_CPU``, soft and
        hard); the worker is replaced by a fresh one before its calls could reach it. Default: the
        larger of 600 s and 4 calls' time limits.
    :param skip_layers: layers to leave out, as on a kernel without them (for tests): any of
        ``network``, ``ipc``, ``pid``, ``keyring``, ``chroot``, ``landlock``, ``seccomp``, and
        ``namespaces`` for the first three and ``chroot``. Needs ``allow_unconfined``.
    """

    def __init__(self, source: str, function_name: str, memory_mb: int = 2048, call_timeout: float = 10.0,
                 start_timeout: float = 60.0, allow_unconfined: bool = False, cpu_seconds: int | None = None,
                 skip_layers: tuple[str, ...] = ()) -> None:  # fmt: skip
        if call_timeout <= 0 or start_timeout <= 0:
            raise ValueError("timeouts must be > 0 seconds")
        if not set(skip_layers) <= confine.SKIPPABLE:
            raise ValueError(f"skip_layers may name {sorted(confine.SKIPPABLE)}, got {skip_layers}")
        self.cpu_seconds = max(600, 4 * math.ceil(call_timeout)) if cpu_seconds is None else int(cpu_seconds)
        if self.cpu_seconds < 2 * math.ceil(call_timeout):
            raise ValueError(f"cpu_seconds must cover at least two calls ({2 * math.ceil(call_timeout)} s), got {cpu_seconds}")
        self.skip_layers, self.allow_unconfined = tuple(skip_layers), bool(allow_unconfined)
        self.source, self.function_name = source, function_name
        self._lines = source.count("\n") + 1
        self.memory_mb, self.call_timeout, self.start_timeout = memory_mb, call_timeout, start_timeout
        self.sandbox: Sandbox | None = None
        self._busy = 0.0  # wall time of the calls this worker served: a bound on the CPU time it used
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
        assert process.stdout is not None
        os.set_blocking(process.stdout.fileno(), False)
        self._finalizer = weakref.finalize(self, _stop, process, folder, self._owner)
        config = {
            "source": self.source, "function": self.function_name, "folder": folder,
            "memory_bytes": self.memory_mb * 2**20, "cpu_seconds": self.cpu_seconds,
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
        if not self.sandbox.complete:  # decided before a line of the source has run
            if not self.allow_unconfined:
                self.close()
                raise SandboxUnavailable(
                    f"cannot be confined here: its worker lacks {', '.join(self.sandbox.missing_required)}. LLM-written "
                    "code runs only with every layer (docs/scores.md); pass allow_unconfined=True (--unconfined) "
                    "to run it with the static check and the layers this system has" + _seccomp_hint(self.sandbox)
                )
            self._warn_missing(self.sandbox)
        started = time.monotonic()
        self._send(runner.GO.pack(runner.MAGIC), deadline, "start")
        status, code, _, line, _ = runner.REPLY.unpack(self._receive(runner.REPLY.size, self._deadline(), "load"))
        self._busy = time.monotonic() - started
        if status == runner.LOAD_FAILED:
            self._fail(f"raised {self._name(code)}{self._line(line)} while its file loaded")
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
        limit = self.call_timeout if timeout is None else timeout
        if not self.alive or self._busy + limit > 0.9 * self.cpu_seconds:  # a fresh worker before the CPU limit
            self.start()
        dtype_code = 1 if states.dtype == np.float32 else 0
        data = np.ascontiguousarray(states, dtype=runner.DTYPES[dtype_code])
        count, shape = len(data), data.shape[1:]
        request = runner.REQUEST.pack(count, dtype_code, len(shape)) + struct.pack(f"<{len(shape)}q", *shape)
        deadline = self._deadline(timeout)
        started = time.monotonic()
        try:
            self._send(request + data.tobytes(), deadline, "call", count)
            reply = self._receive(runner.REPLY.size, deadline, "call", count)
        finally:
            self._busy += time.monotonic() - started
        status, code, index, line, answered = runner.REPLY.unpack(reply)
        if status == runner.OK and answered == count:
            body = self._receive(9 * count, deadline, "call", count)
            flags = body[8 * count :]
            if not flags.translate(None, b"\x00\x01"):  # every flag byte is 0 or 1
                return np.frombuffer(body[: 8 * count], dtype="<f8").copy(), np.frombuffer(flags, dtype=np.bool_).copy()
        elif status in (runner.RAISED, runner.NOT_A_NUMBER) and 0 <= index < count:
            if status == runner.RAISED:
                raise WorkerFailure(f"raised {self._name(code)}{self._line(line)}", int(index))
            raise WorkerFailure("returned something that is not a number", int(index))
        self._fail("its worker broke the protocol")
        raise AssertionError  # unreachable: _fail raises

    # ----------------------------------------------------------------------------------- plumbing
    def _deadline(self, timeout: float | None = None) -> float:
        self._limit = self.call_timeout if timeout is None else timeout  # for the timeout message
        return time.monotonic() + self._limit

    def _name(self, code: int) -> str:
        return self._names[code] if 0 <= code < len(self._names) else "an exception"

    def _line(self, line: int) -> str:
        """`` (line N)`` for a line of the source; nothing for any other number the worker sent."""
        return f" (line {line})" if 1 <= line <= self._lines else ""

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
        spin_until = time.perf_counter() + SPIN_SECONDS
        while len(self._pending) < size:  # a reply is one write: usually one read takes all of it
            try:  # non-blocking (set at start)
                chunk = os.read(fd, max(size - len(self._pending), 1 << 16))
            except BlockingIOError:
                if time.perf_counter() < spin_until:
                    continue  # a small batch answers within ~100 us: waiting awake saves this process a wake-up
                remaining = deadline - time.monotonic()
                if remaining <= 0 or not select.select([fd], [], [], remaining)[0]:
                    self._timeout(stage, count)
                continue
            if not chunk:
                self._died(stage, count)
            self._pending += chunk
        data = bytes(self._pending[:size])
        del self._pending[:size]
        return data

    @staticmethod
    def _warn_missing(sandbox: Sandbox) -> None:
        missing = frozenset(sandbox.missing_required)
        if missing not in _WARNED:
            _WARNED.add(missing)
            warnings.warn(f"the LLM score worker runs unconfined (allow_unconfined=True) without: {', '.join(sorted(missing))}; "
                          "see docs/scores.md for what the other layers still guarantee", RuntimeWarning, stacklevel=3)
