"""The score worker's program: runs one LLM-written function, confined, on batches of states from a pipe.

Started by :class:`sb3_fog.llm.worker.ScoreWorker` as ``python -I runner.py`` (no user site, no
``PYTHON*`` variables, no script folder on ``sys.path``) with a minimal environment, an empty
working folder and only its two pipes. It imports only the standard library and numpy, and loads
:mod:`sb3_fog.llm.confine` from beside itself. Sequence:

1. read the config (source, function name, limits, allowed builtins and modules) from stdin and
   point fds 0-2 at ``/dev/null``, so that nothing the function prints reaches anyone;
2. import ``math`` and ``numpy`` (with one BLAS thread: the worker must stay single-threaded),
   enter new namespaces (:func:`sb3_fog.llm.confine.enter_namespaces`) and fork: this process
   only waits for its child (:func:`sb3_fog.llm.confine.hold`), the child, the first process of
   its own PID namespace, confines itself (:func:`sb3_fog.llm.confine.confine`) and reports the
   applied layers;
3. wait for the parent's go-ahead (it refuses a worker whose layers fall short), run the source
   with reduced builtins and an ``__import__`` that hands out only the allowed, already imported
   modules; then answer requests until stdin closes.

Every reply is fixed-form numbers (a status, an index into the parent's list of builtin exception
names, a state index, a line number, the values): nothing the function wrote, read or named can
travel back as text.
"""

from __future__ import annotations

import builtins
import importlib.util
import json
import math
import os
import struct
import sys
from collections.abc import Callable
from pathlib import Path
from types import ModuleType, TracebackType
from typing import Any

CONFIG_LENGTH = struct.Struct("<q")
#: magic, layer mask, Landlock ABI, uid: sent after confinement, before the untrusted code runs
HELLO = struct.Struct("<qqqq")
#: the parent's go-ahead (the magic): the source runs only after it
GO = struct.Struct("<q")
#: count, dtype code, state ndim; then ndim int64 dimensions and the states' bytes
REQUEST = struct.Struct("<qqq")
#: status, exception code, state index, line, count; then count float64 values and count uint8 flags
REPLY = struct.Struct("<qqqqq")
MAGIC = 0x5B3F0C
OK, RAISED, NOT_A_NUMBER, LOAD_FAILED, NO_FUNCTION = range(5)
DTYPES = ("<f8", "<f4")
FILENAME = "<llm score>"
MAX_STATE_DIMS = 8


class Reader:
    """Exact reads from a pipe with one ``read`` per request where it fits (a request is one write)."""

    def __init__(self, fd: int) -> None:
        self.fd, self.buffer = fd, bytearray()

    def read(self, size: int) -> bytes:
        """``size`` bytes; :class:`EOFError` when the pipe closes first."""
        while len(self.buffer) < size:
            chunk = os.read(self.fd, max(size - len(self.buffer), 1 << 16))
            if not chunk:
                raise EOFError
            self.buffer += chunk
        data = bytes(self.buffer[:size])
        del self.buffer[:size]
        return data


def write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view):]


def _load_confine() -> ModuleType:
    spec = importlib.util.spec_from_file_location("sb3_fog_worker_confine", Path(__file__).with_name("confine.py"))
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def _safe_import(allowed: frozenset[str]) -> Callable[..., ModuleType]:
    def safe_import(name: str, globals: Any = None, locals: Any = None, fromlist: Any = (), level: int = 0) -> ModuleType:
        if level != 0 or name not in allowed:
            raise ImportError("this import is not allowed")
        # ``import numpy.linalg`` binds numpy, ``from numpy.linalg import norm`` reads numpy.linalg
        return sys.modules[name] if fromlist else sys.modules[name.partition(".")[0]]

    return safe_import


def _describe(error: BaseException, names: list[str]) -> tuple[int, int]:
    """The nearest builtin exception type (as an index into ``names``) and the deepest line of the file."""
    known = {getattr(builtins, name): index for index, name in enumerate(names)}
    code = next((known[c] for c in type(error).__mro__ if c in known), known.get(BaseException, 0))
    line = (error.lineno or 0) if isinstance(error, SyntaxError) and error.filename == FILENAME else 0
    trace: TracebackType | None = error.__traceback__
    while trace is not None:
        if trace.tb_frame.f_code.co_filename == FILENAME:
            line = trace.tb_lineno or 0
        trace = trace.tb_next
    return code, line


def _warm_up(numpy: ModuleType, modules: dict[str, list[str]], attributes: list[str]) -> None:
    """Call every allowed numpy function and array method once, before confinement.

    Some import modules lazily on their first call (``np.median``, ``ndarray.std``); after the
    chroot those imports would fail, and a C-level import from the function's frame would meet the
    reduced ``__import__``. Called here once, with our own arguments, they are imported and cached.
    """
    array = numpy.linspace(0.1, 0.9, 6)
    members = [getattr(sys.modules[module], name, None) for module, names in modules.items() for name in names]
    for member in members + [getattr(array, name, None) for name in attributes]:
        if callable(member):
            for arguments in ((), (array,), (array, array), (array.reshape(2, 3),), (0.5, array, array)):
                try:
                    member(*arguments)
                except Exception:  # noqa: S112  (only the import side effect matters)
                    continue


def _reply(fd: int, status: int, code: int = 0, index: int = -1, line: int = 0) -> None:
    write_all(fd, REPLY.pack(status, code, index, line, 0))


def _number(value: Any, numpy: ModuleType) -> tuple[float, int] | None:
    """``(value, is_flag)`` as :class:`sb3_fog.scores.StateScore` reads it: a bool or 0 / 1 is a flag."""
    if isinstance(value, (bool, numpy.bool_)):
        return float(bool(value)), 1
    if isinstance(value, (int, numpy.integer)) and value in (0, 1):
        return float(value), 1
    if isinstance(value, float):  # a Python float or numpy.float64 (a float subclass): the common graded score
        return float(value), 0
    if isinstance(value, (str, bytes)) or numpy.ndim(value) != 0:
        return None
    try:
        return float(value), 0
    except (TypeError, ValueError):
        return None


def _serve(function: Callable[[Any], Any], config: dict[str, Any], reader: Reader, fd_out: int, numpy: ModuleType) -> None:
    names: list[str] = config["exceptions"]
    dtypes = [numpy.dtype(name) for name in DTYPES]
    while True:
        try:
            count, dtype_code, ndim = REQUEST.unpack(reader.read(REQUEST.size))
        except EOFError:
            return
        shape = struct.unpack(f"<{ndim}q", reader.read(8 * ndim)) if 0 <= ndim <= MAX_STATE_DIMS else ()
        dtype = dtypes[dtype_code]
        # a bytearray keeps the states writable, as rows of an in-process batch are
        data = bytearray(reader.read(count * math.prod(shape) * dtype.itemsize))
        states = numpy.frombuffer(data, dtype=dtype).reshape(count, *shape)
        values: list[float] = []
        flags = bytearray()
        for index in range(count):
            try:
                result = _number(function(states[index]), numpy)
            except BaseException as error:  # anything the function raises, MemoryError and SystemExit included
                code, line = _describe(error, names)
                _reply(fd_out, RAISED, code, index, line)
                break
            if result is None:
                _reply(fd_out, NOT_A_NUMBER, 0, index)
                break
            values.append(result[0])
            flags.append(result[1])
        else:
            write_all(fd_out, REPLY.pack(OK, 0, -1, 0, count) + struct.pack(f"<{count}d", *values) + flags)


def main() -> None:
    fd_in, fd_out = os.dup(0), os.dup(1)
    devnull = os.open(os.devnull, os.O_RDWR)
    for fd in (0, 1, 2):
        os.dup2(devnull, fd)
    os.close(devnull)
    reader = Reader(fd_in)
    config = json.loads(reader.read(CONFIG_LENGTH.unpack(reader.read(CONFIG_LENGTH.size))[0]))
    # imported before confinement: afterwards no file can be read (math already is, at the top)
    import numpy
    import numpy.linalg  # noqa: F401

    _warm_up(numpy, config["warm_up_modules"], config["warm_up_attributes"])
    confine = _load_confine()
    skip = frozenset(config["skip"])
    entered = confine.enter_namespaces(skip)
    child = os.fork()
    if child:  # this process runs nothing of the source: it waits and ends as the worker ended
        os.close(fd_in)
        os.close(fd_out)
        confine.hold(child)
    layers, abi = confine.confine(config["folder"], config["memory_bytes"], config["cpu_seconds"], entered, skip)
    write_all(fd_out, HELLO.pack(MAGIC, layers, abi, os.getuid()))
    try:
        if GO.unpack(reader.read(GO.size))[0] != MAGIC:
            return
    except EOFError:  # refused: the parent closed the pipe
        return
    allowed = {name: getattr(builtins, name) for name in config["builtins"]}
    namespace: dict[str, Any] = {"__builtins__": {**allowed, "__import__": _safe_import(frozenset(config["modules"]))},
                                 "__name__": "llm_score"}
    try:
        exec(compile(config["source"], FILENAME, "exec"), namespace)  # noqa: S102  (confined: the point of this process)
    except BaseException as error:
        code, line = _describe(error, config["exceptions"])
        _reply(fd_out, LOAD_FAILED, code, -1, line)
        return
    function = namespace.get(config["function"])
    if not callable(function):
        _reply(fd_out, NO_FUNCTION)
        return
    _reply(fd_out, OK)
    _serve(function, config, reader, fd_out, numpy)


if __name__ == "__main__":
    main()
