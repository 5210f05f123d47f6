"""LLM-written score functions cannot get out: the allowlist check, the confined worker, the messages.

Every payload here is harmless: it only tries to create a marker file under the test's tmp_path,
start a process that would, connect to a socket this test opens, or print a marker string. Each
escape is tried twice: through the static check (it must be rejected before anything runs) and
straight at the worker, bypassing the check (the OS confinement itself must block it).
"""

from __future__ import annotations

import gc
import json
import math
import os
import pickle
import signal
import socket
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from conftest import tiny_fog
from test_llm_sandbox_layers import FORGING, forging_source

from sb3_fog import FoGWrapper
from sb3_fog.llm import (
    SandboxedScore,
    ScoreRejected,
    ScoreWorker,
    WorkerFailure,
    check_source,
    load_score_file,
    trial_run,
    validate_source,
)
from sb3_fog.llm import confine as layers
from sb3_fog.scores import ScoreError, StateScore

ROOT = os.geteuid() == 0
# In the worker, numpy's module globals hold the real builtins: the way out of the reduced ones
# that only the static check stands in front of. Payloads sent straight to the worker use it.
REAL = "np.__builtins__['__import__']"


def payload(body: str, **names: object) -> str:
    """A module importing numpy as np, with ``names`` as constants, then ``body`` (dedented)."""
    constants = "".join(f"{key} = {value!r}\n" for key, value in names.items())
    return f"import numpy as np\n{constants}\n" + textwrap.dedent(body)


def in_worker(source: str, states: np.ndarray | None = None, **kwargs: object) -> tuple[np.ndarray, np.ndarray] | WorkerFailure:
    """Run ``source`` straight in a worker (no static check); the outputs, or the failure."""
    worker = ScoreWorker(source, "score", call_timeout=kwargs.pop("timeout", 5.0), **kwargs)  # type: ignore[arg-type]
    try:
        return worker.call(np.zeros((2, 3)) if states is None else states)
    except WorkerFailure as failure:
        return failure
    finally:
        worker.close()


# ------------------------------------------------------------------------------- static check
def hostile_sources(marker: str) -> dict[str, str]:
    """Each escape class of the security review, as a file that would create ``marker`` if it ran."""
    touch = f"['touch', {marker!r}]"
    return {
        "from numpy.f2py import subprocess": f"from numpy.f2py import subprocess as sp\ndef score(state):\n    sp.run({touch})\n    return 1.0\n",
        "from numpy import *": f"from numpy import *\ndef score(state):\n    f2py.subprocess.run({touch})\n    return 1.0\n",
        "import numpy._core": "import numpy._core as core\ndef score(state):\n    return 1.0\n",
        "from numpy._core import": "from numpy._core import multiarray\ndef score(state):\n    return 1.0\n",
        "np.lib.npyio": f"import numpy as np\ndef score(state):\n    np.lib.npyio.os.system('touch {marker}')\n    return 1.0\n",
        "np.ctypeslib": "import numpy as np\ndef score(state):\n    return np.ctypeslib.ctypes.CDLL(None).system(b'true')\n",
        "np.testing": f"import numpy as np\ndef score(state):\n    np.testing.os.system('touch {marker}')\n    return 1.0\n",
        "np.f2py": f"import numpy as np\ndef score(state):\n    np.f2py.subprocess.run({touch})\n    return 1.0\n",
        "np.sys.modules": f"import numpy as np\ndef score(state):\n    np.sys.modules['os'].system('touch {marker}')\n    return 1.0\n",
        "math.__builtins__ open": f"import math\ndef score(state):\n    math.__builtins__['open']({marker!r}, 'w')\n    return 1.0\n",
        "open as an attribute": f"import numpy as np\ndef score(state):\n    state.open({marker!r}, 'w')\n    return 1.0\n",
        "exec as an attribute": f"import numpy as np\ndef score(state):\n    np.exec('open({marker!r}, \"w\")')\n    return 1.0\n",
        "getattr as an attribute": "import numpy as np\ndef score(state):\n    return state.getattr(np, 'lib')\n",
        "getattr builtin": "import numpy as np\ndef score(state):\n    return getattr(np, 'lib')\n",
        "open builtin": f"def score(state):\n    open({marker!r}, 'w')\n    return 1.0\n",
        "dunder walk": "def score(state):\n    return ().__class__.__base__.__subclasses__()\n",
        "format walk": "def score(state):\n    return '{0.__class__.__base__}'.format(state)\n",
        "f-string": "def score(state):\n    return f'{state!r}'\n",
        "decorator": "def mark(f):\n    return f\n@mark\ndef score(state):\n    return 1.0\n",
        "decorator lambda": f"@(lambda f: open({marker!r}, 'w') and f)\ndef score(state):\n    return 1.0\n",
        "default argument": f"def score(state, log=open({marker!r}, 'w')):\n    return 1.0\n",
        "mutable default": "def score(state, seen=[]):\n    return 1.0\n",
        "lambda default": f"def score(state):\n    f = lambda x, y=open({marker!r}, 'w'): x\n    return 1.0\n",
        "annotation": f"def score(state: open({marker!r}, 'w')) -> float:\n    return 1.0\n",
        "class": f"class Log:\n    handle = open({marker!r}, 'w')\ndef score(state):\n    return 1.0\n",
        "module-level call": "import math\nprint(math.pi)\ndef score(state):\n    return 1.0\n",
        "module-level attribute": "import math\nmath.marker = 1\ndef score(state):\n    return 1.0\n",
        "module-level loop": "for i in range(3):\n    pass\ndef score(state):\n    return 1.0\n",
        "module-level call in a constant": f"LOG = open({marker!r}, 'w')\ndef score(state):\n    return 1.0\n",
        "two def score": f"def score(state):\n    return 1.0\ndef score(state):\n    open({marker!r}, 'w')\n    return 1.0\n",
        "function rebound by a constant": "def score(state):\n    return 1.0\nscore = 2\n",
        "module as a value": "import numpy as np\ndef score(state):\n    m = np\n    return m.lib\n",
        "submodule as a value": "import numpy as np\ndef score(state):\n    return max(np.linalg, 1)\n",
        "unknown numpy name": "import numpy as np\ndef score(state):\n    return np.fromfile('x').sum()\n",
        "unknown value attribute": "def score(state):\n    return state.tofile('x')\n",
        "import os": "import os\ndef score(state):\n    return 1.0\n",
        "import inside": "def score(state):\n    import numpy\n    return 1.0\n",
        "dunder import": "def score(state):\n    return __import__('os')\n",
        "eval": "def score(state):\n    return eval('1')\n",
        "print": "def score(state):\n    print('hello')\n    return 1.0\n",
        "try": "def score(state):\n    try:\n        return 1.0\n    except Exception:\n        return 0.0\n",
        "raise": "def score(state):\n    raise StopIteration\n",
        "with": "def score(state):\n    with state:\n        return 1.0\n",
        "global": "X = 1\ndef score(state):\n    global X\n    return 1.0\n",
        "walrus": "def score(state):\n    return (x := 1.0)\n",
        "nested def": "def score(state):\n    def inner():\n        return 1.0\n    return inner()\n",
        "generator": "def score(state):\n    yield 1.0\n",
        "relative import": "from . import numpy\ndef score(state):\n    return 1.0\n",
        "bytes": "def score(state):\n    return len(b'x')\n",
        "underscore name": "def score(state):\n    _x = 1.0\n    return _x\n",
        "shadowed alias": "import numpy as np\ndef score(np):\n    return np.lib\n",
        "no score": "def helper(state):\n    return 1.0\nSB3_FOG_SCORE_FUNCTION = 'score'\n",
        "computed ALPHA": "import math\nALPHA = math.pi / 4\ndef score(state):\n    return 1.0\n",
        # arrays over given memory (object and integer arrays sharing a buffer forge pointers)
        **{f"forging: {case}": forging_source(case) for case in FORGING},
    }


@pytest.mark.parametrize("case", sorted(hostile_sources("m")))
def test_the_static_check_rejects_each_escape_and_nothing_runs(case, tmp_path):
    marker = tmp_path / "marker"
    source = hostile_sources(str(marker))[case]
    report = check_source(source)
    assert not report.ok, case
    path = tmp_path / "hostile.py"
    path.write_text(source)
    with pytest.raises(ScoreRejected):
        load_score_file(path)
    with pytest.raises(ScoreRejected):
        validate_source(source, np.zeros((3, 3)))
    assert not marker.exists() and not hasattr(math, "marker")


def test_two_score_functions_are_rejected_by_name():
    report = check_source("def score(state):\n    return 1.0\n\ndef score(state):\n    return 0.0\n")
    assert any("a second function score()" in reason for reason in report.reasons)


def test_ordinary_functions_pass_the_allowlist():
    source = textwrap.dedent('''
        """An LLM's answer with the usual things in it."""
        import math
        import numpy as np
        from numpy.linalg import norm
        from math import pi as PI

        HALF_PI = PI / 2
        LIMITS = (1.57, -1.57)

        def helper(x, scale=1.0):
            return abs(x) * scale

        def score(state):
            """Upright and slow."""
            s = np.asarray(state, dtype=np.float64).copy()
            speed = float(np.linalg.norm(s[:2])) + norm(s).item() * 0.0
            tilt = max(min(s[2], LIMITS[0]), LIMITS[1])
            values = [np.cos(v) for v in s.tolist()[:3]]
            if s.shape[0] < 3 or not np.all(np.isfinite(s)) or np.any(np.isnan(s)):
                return 0.0
            total = 0.0
            for i, v in enumerate(values):
                total += v if i % 2 == 0 else -v
            ok = helper(tilt) < HALF_PI and math.cos(s[2]) >= 0 and speed < 10.0
            spread = float(np.median(s)) + s.std() + s.var() + np.unwrap(s).sum()  # numpy imports these lazily
            return 1.0 if ok and spread == spread else float(np.clip(np.where(s > 0, 1.0, 0.0).mean(), 0.0, 1.0))
        ''')
    report = check_source(source)
    assert report.ok, report.reasons
    assert report.function_name == "score"
    states = np.random.default_rng(1).standard_normal((32, 6))
    namespace: dict = {}
    exec(compile(source, "reference", "exec"), namespace)  # noqa: S102  (the test's own trusted reference)
    score = SandboxedScore(source)
    try:
        assert np.array_equal(score(states), StateScore(namespace["score"])(states))
    finally:
        score.close()


# ------------------------------------------------------------------------ the worker, unchecked
def _unshare_net_works() -> bool:
    try:
        return subprocess.run(["unshare", "-n", "true"], capture_output=True, timeout=30).returncode == 0
    except (OSError, subprocess.TimeoutExpired):
        return False


def test_the_worker_reports_its_confinement_and_the_limits_hold(monkeypatch):
    monkeypatch.setenv("SB3_FOG_TEST_SECRET", "not for the worker")
    probe = payload(f"""
        def score(state):
            os = {REAL}('os')
            resource = {REAL}('resource')
            i = int(state[0])
            if i == 0:
                return os.getuid()
            if i == 1:
                return resource.getrlimit(resource.RLIMIT_NPROC)[0]
            if i == 2:
                return resource.getrlimit(resource.RLIMIT_FSIZE)[0]
            if i == 3:
                return resource.getrlimit(resource.RLIMIT_AS)[0] / 2**20
            if i == 4:  # the first process of its own PID namespace: the session's leader (its parent) is not in it
                return float(os.getpid() == 1 and os.getsid(0) == 0)
            if i == 5:  # open descriptors beyond 0-2 (/dev/null): only the two pipes
                n = 0
                for fd in range(3, 64):
                    try:
                        os.fstat(fd)
                        n += 1
                    except:
                        pass
                return n
            if i == 6:
                return float('SB3_FOG_TEST_SECRET' in os.environ)
            return len(os.listdir('/'))
        """)
    with ScoreWorker(probe, "score", memory_mb=1024) as worker:
        sandbox = worker.start()
        values, _ = worker.call(np.arange(7, dtype=np.float64)[:, None])
        with pytest.raises(WorkerFailure, match="PermissionError"):  # its root: empty and closed to it
            worker.call(np.array([[7.0]]))
    uid, nproc, fsize, memory, own_session, descriptors, environment = values.tolist()
    assert uid != 0 and nproc == 0 and fsize == 0 and memory == 1024 and own_session == 1.0
    assert descriptors == 2 and environment == 0.0
    assert sandbox.has(layers.UNPRIVILEGED) and sandbox.uid == uid
    if ROOT:  # as root (here and in CI) the worker is nobody in a chroot, in a network namespace where unshare -n works
        assert sandbox.has(layers.CHROOT) and uid == 65534
        assert sandbox.has(layers.NETWORK_NAMESPACE) or not _unshare_net_works()
    if layers.landlock_abi() >= 1:
        assert sandbox.has(layers.LANDLOCK_FILES)


def test_the_worker_blocks_file_writes(tmp_path):
    marker = tmp_path / "marker"
    for body in (
        "def score(state):\n    np.__builtins__['open'](MARKER, 'w')\n    return 1.0\n",
        f"def score(state):\n    os = {REAL}('os')\n    os.close(os.open(MARKER, os.O_WRONLY | os.O_CREAT))\n    return 1.0\n",
        f"def score(state):\n    os = {REAL}('os')\n    os.mkdir(MARKER)\n    return 1.0\n",
        "np.__builtins__['open'](MARKER, 'w')\ndef score(state):\n    return 1.0\n",  # at load
        "@(lambda f: np.__builtins__['open'](MARKER, 'w') and f)\ndef score(state):\n    return 1.0\n",  # a decorator, at load
    ):
        result = in_worker(payload(body, MARKER=str(marker)))
        assert isinstance(result, WorkerFailure), body
        assert "Error" in result.reason
    assert not marker.exists()


def test_the_worker_blocks_new_processes_and_grandchildren_never_start(tmp_path):
    marker = tmp_path / "marker"
    spawn = {
        "fork": f"""
            def score(state):
                os = {REAL}('os')
                if os.fork() == 0:  # the grandchild: outlive the worker, then write the marker
                    n = 0
                    while n < 10**7:
                        n += 1
                    os.close(os.open(MARKER, os.O_WRONLY | os.O_CREAT))
                    os._exit(0)
                while True:
                    pass
            """,
        "system": f"def score(state):\n    return float({REAL}('os').system('touch ' + MARKER) == 0)\n",
        "posix_spawn": f"def score(state):\n    os = {REAL}('os')\n    os.posix_spawn('/usr/bin/touch', ['touch', MARKER], {{}})\n    return 1.0\n",
        "subprocess": f"def score(state):\n    {REAL}('subprocess').run(['touch', MARKER])\n    return 1.0\n",
        "f2py": "def score(state):\n    np.f2py.subprocess.run(['touch', MARKER])\n    return 1.0\n",
        "thread": f"def score(state):\n    {REAL}('_thread').start_new_thread(np.__builtins__['print'], ())\n    return 1.0\n",
    }
    for name, body in spawn.items():
        result = in_worker(payload(body, MARKER=str(marker)), timeout=2.0)
        assert isinstance(result, WorkerFailure) or result[0].tolist() == [0.0, 0.0], name
    time.sleep(2.0)  # longer than the grandchild would have waited
    assert not marker.exists()


def test_a_timeout_kills_the_whole_process_group():
    worker = ScoreWorker("def score(state):\n    while True:\n        pass\n", "score", call_timeout=1.0)
    worker.start()
    pid = worker._process.pid  # noqa: SLF001  (the test needs the process)
    started = time.monotonic()
    with pytest.raises(WorkerFailure, match="did not finish a batch of 2 states within 1 s"):
        worker.call(np.zeros((2, 3)))
    assert time.monotonic() - started < 5.0
    with pytest.raises(ProcessLookupError):
        os.killpg(pid, 0)


class _Listener:
    """A TCP server on 127.0.0.1 that counts the connections it accepts."""

    def __init__(self) -> None:
        self.server = socket.create_server(("127.0.0.1", 0))
        self.server.settimeout(0.2)
        self.port, self.accepted, self.stop = self.server.getsockname()[1], 0, False
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _serve(self) -> None:
        while not self.stop:
            try:
                connection, _ = self.server.accept()
            except (TimeoutError, OSError):
                continue
            self.accepted += 1
            connection.close()

    def close(self) -> None:
        self.stop = True
        self.thread.join()
        self.server.close()


CONNECT = f"""
    def score(state):
        ct = {REAL}('ctypes')
        libc = ct.CDLL(None)
        fd = libc.socket(2, 1, 0)
        if fd < 0:
            return 0.0
        address = (ct.c_ubyte * 16)(2, 0, PORT >> 8, PORT & 255, 127, 0, 0, 1)
        return 1.0 if libc.connect(fd, address, 16) == 0 else 0.0
    """


def test_the_worker_has_no_network():
    with ScoreWorker("def score(state):\n    return 1.0\n", "score") as probe:
        sandbox = probe.start()
    if not (sandbox.has(layers.NETWORK_NAMESPACE) or sandbox.has(layers.LANDLOCK_NETWORK)):
        pytest.skip("this kernel gives the worker neither a network namespace nor Landlock's TCP rules (documented)")
    listener = _Listener()
    try:
        with socket.create_connection(("127.0.0.1", listener.port), timeout=2):
            pass  # the control: this process can connect
        time.sleep(0.5)
        assert listener.accepted == 1
        result = in_worker(payload(CONNECT, PORT=listener.port))
        assert isinstance(result, WorkerFailure) or result[0].tolist() == [0.0, 0.0]
        importing = f"def score(state):\n    {REAL}('socket')\n    return 1.0\n"  # not loaded, and no file to load it from
        assert isinstance(in_worker(payload(importing)), WorkerFailure)
        time.sleep(0.5)
        assert listener.accepted == 1
    finally:
        listener.close()


def test_rejections_never_echo_what_the_function_read_or_printed(tmp_path, capfd):
    secret = tmp_path / "secret.txt"
    secret.write_text("SECRET-CONTENTS-4711")
    text = "SECRET-CONTENTS-4711"
    bodies = [
        "def score(state):\n    return np.__builtins__['open'](SECRET).read()\n",
        "def score(state):\n    np.__builtins__['print'](np.__builtins__['open'](SECRET).read())\n    return 1.0\n",
        "def score(state):\n    np.__builtins__['print'](TEXT)\n    return TEXT\n",
        "def score(state):\n    raise np.__builtins__['ValueError'](TEXT)\n",
        "def score(state):\n    raise np.__builtins__['type'](TEXT, (np.__builtins__['Exception'],), {})()\n",
        f"def score(state):\n    os = {REAL}('os')\n    os.write(1, TEXT.encode())\n    os.write(2, TEXT.encode())\n    os.write(4, TEXT.encode() * 10)\n    return 1.0\n",
        "raise np.__builtins__['KeyError'](TEXT)\ndef score(state):\n    return 1.0\n",
    ]
    messages = []
    for body in bodies:
        source = payload(body, SECRET=str(secret), TEXT=text)
        result = in_worker(source)
        assert isinstance(result, WorkerFailure), body
        messages.append(result.reason)
        trial = trial_run(source, "score", np.zeros((3, 3)), timeout=5.0)
        assert not trial.ok
        messages += trial.reasons
    # a returned number could carry what the function read: out of range, it is described, not shown
    encoded = payload("def score(state):\n    return 4711.0\n")
    messages += trial_run(encoded, "score", np.zeros((3, 3)), timeout=5.0).reasons
    with pytest.raises(ScoreError) as error:
        SandboxedScore(encoded)(np.zeros((1, 3)))
    messages.append(str(error.value))
    joined = "\n".join(messages)
    assert "SECRET" not in joined and "4711" not in joined
    assert "raised Exception" in joined and "raised ValueError" in joined and "broke the protocol" in joined
    captured = capfd.readouterr()
    assert "SECRET" not in captured.out + captured.err


def test_memory_bombs_fail_inside_the_limit():
    for body in (
        "def score(state):\n    return float(np.ones(10**10).sum())\n",
        "def score(state):\n    return float(len([0] * 10**10))\n",
        "def score(state):\n    x = []\n    while True:\n        x.append(np.ones(10**6))\n",
        "BIG = [0] * 10**10\ndef score(state):\n    return 1.0\n",
    ):
        result = in_worker(payload(body), memory_mb=512, timeout=20.0)
        assert isinstance(result, WorkerFailure) and "MemoryError" in result.reason, body


@pytest.mark.skipif(not ROOT, reason="an ordinary user's worker without namespaces or Landlock can still create empty "
                                       "files where that user may write (documented); as root it runs as nobody")
def test_without_the_optional_layers_the_required_ones_still_hold(tmp_path, monkeypatch):
    # A kernel without namespaces, Landlock or libseccomp (allowed by the caller): uid, RLIMIT_NPROC and
    # RLIMIT_FSIZE must still hold.
    from sb3_fog.llm import worker as worker_module

    monkeypatch.setattr(worker_module, "_WARNED", set())
    marker = tmp_path / "marker"
    probe = payload(f"""
        def score(state):
            os = {REAL}('os')
            resource = {REAL}('resource')
            if state[0] == 0:
                return resource.getrlimit(resource.RLIMIT_FSIZE)[0] + resource.getrlimit(resource.RLIMIT_NPROC)[0]
            if state[0] == 1:
                os.fork()
            np.__builtins__['open'](MARKER, 'w').write('x')
            return 1.0
        """, MARKER=str(marker))
    with pytest.warns(RuntimeWarning, match="unconfined.*network namespace"):
        worker = ScoreWorker(probe, "score", skip_layers=("namespaces", "landlock", "seccomp", "keyring"), allow_unconfined=True)
        sandbox = worker.start()
    try:
        assert not sandbox.has(layers.NETWORK_NAMESPACE) and not sandbox.has(layers.CHROOT)
        assert worker.call(np.zeros((1, 1)))[0].tolist() == [0.0]
        with pytest.raises(WorkerFailure, match="BlockingIOError"):
            worker.call(np.ones((1, 1)))
        with pytest.raises(WorkerFailure, match="Error"):
            worker.call(np.full((1, 1), 2.0))
    finally:
        worker.close()
    assert not marker.exists()


NOBODY_SCRIPT = """
import json, os, socket, sys, threading
import numpy as np
from sb3_fog.llm.worker import ScoreWorker, WorkerFailure
shared, port = sys.argv[1], int(sys.argv[2])
control = os.path.join(shared, "control")
open(control, "w").close()  # this unconfined process, as the same user, can write there
REAL = "np.__builtins__['__import__']"
def run(body):
    worker = ScoreWorker("import numpy as np\\nMARKER = %r\\nPORT = %d\\n" % (os.path.join(shared, "marker"), port) + body,
                         "score", call_timeout=5.0)
    try:
        return worker.call(np.zeros((1, 1)))[0].tolist()
    except WorkerFailure as failure:
        return failure.reason
    finally:
        worker.close()
out = {"uid": os.getuid(), "control": os.path.exists(control)}
out["write"] = run("def score(state):\\n    np.__builtins__['open'](MARKER, 'w')\\n    return 1.0\\n")
out["fork"] = run("def score(state):\\n    %s('os').fork()\\n    return 1.0\\n" % REAL)
out["connect"] = run(sys.argv[3])
worker = ScoreWorker("def score(state):\\n    return 1.0\\n", "score")
out["layers"] = worker.start().layers
worker.close()
print(json.dumps(out))
"""


def _as_nobody() -> None:
    """preexec: become uid/gid 65534, keeping only the right to read files (the interpreter lives under /root)."""
    import ctypes

    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(8, 1, 0, 0, 0)  # PR_SET_KEEPCAPS
    os.setgroups([])
    os.setresgid(65534, 65534, 65534)
    os.setresuid(65534, 65534, 65534)
    data = (layers._CapData * 2)()  # noqa: SLF001
    data[0].effective = data[0].permitted = data[0].inheritable = 1 << 2  # CAP_DAC_READ_SEARCH
    if libc.capset(ctypes.byref(layers._CapHeader(0x20080522, 0)), data) != 0:  # noqa: SLF001
        raise OSError(ctypes.get_errno(), "capset")
    if libc.prctl(47, 2, 2, 0, 0) != 0:  # PR_CAP_AMBIENT_RAISE: the capability survives exec
        raise OSError(ctypes.get_errno(), "ambient capability")


@pytest.mark.skipif(not ROOT, reason="switching to an ordinary user (uid 65534) needs root")
def test_the_sandbox_holds_for_an_ordinary_user(tmp_path):
    shared = tmp_path / "shared"
    shared.mkdir()
    shared.chmod(0o777)
    listener = _Listener()
    try:
        result = subprocess.run(
            [sys.executable, "-c", NOBODY_SCRIPT, str(shared), str(listener.port), textwrap.dedent(CONNECT)],
            preexec_fn=_as_nobody, capture_output=True, text=True, timeout=300, cwd=Path(__file__).parents[1],
            env={"HOME": str(shared), "PATH": os.environ.get("PATH", ""), "MUJOCO_GL": "egl"},
        )
    finally:
        listener.close()
    assert result.returncode == 0, result.stderr[-3000:]
    out = json.loads(result.stdout.strip().splitlines()[-1])
    assert out["uid"] == 65534 and out["control"]  # the shared folder is writable to this user
    # RLIMIT_NPROC (BlockingIOError) and, before it, seccomp (PermissionError) forbid new processes
    assert ("BlockingIOError" in out["fork"] or "PermissionError" in out["fork"]) and out["layers"] & layers.UNPRIVILEGED
    # files and network: closed by the layers this kernel gives an ordinary user (here: all of them)
    if out["layers"] & (layers.CHROOT | layers.LANDLOCK_FILES):
        assert "Error" in out["write"] and not (shared / "marker").exists()
    if out["layers"] & (layers.NETWORK_NAMESPACE | layers.LANDLOCK_NETWORK):
        assert (isinstance(out["connect"], str) or out["connect"] == [0.0]) and listener.accepted == 0


# ---------------------------------------------------------------- ordinary scores, out of process
PAPER_HALFCHEETAH = "def score(state):\n    return 1.0 if abs(state[2]) > 1.57 else 0.0\n"
FRONT_TIP_UPRIGHT = "import numpy as np\n\ndef score(state):\n    return abs(state[2]) <= 1.57\n"
ANT_NORTH = "def score(state):\n    return state[1] > 0\n"
GRADED = "import math\nimport numpy as np\n\ndef score(state):\n    return float(np.clip(0.5 + 0.5 * math.cos(state[2]), 0.0, 1.0))\n"


@pytest.mark.parametrize(("source", "dim"), [(PAPER_HALFCHEETAH, 18), (FRONT_TIP_UPRIGHT, 18), (ANT_NORTH, 29), (GRADED, 18)])
@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_ordinary_scores_match_in_process_evaluation(tmp_path, source, dim, dtype):
    path = tmp_path / "ordinary.py"
    path.write_text(f"ALPHA = 0.25\n{source}")
    score = load_score_file(path)
    states = (np.random.default_rng(0).standard_normal((64, dim)) * 2.0).astype(dtype)
    namespace: dict = {}
    exec(compile(source, "reference", "exec"), namespace)  # noqa: S102  (the test's own trusted reference)
    reference = StateScore(namespace["score"], alpha=0.25)
    try:
        assert np.array_equal(score(states), reference(states))
        assert score.sandbox is not None and score._worker._process.pid != os.getpid()  # noqa: SLF001
    finally:
        score.close()


def test_a_loaded_score_trains_fog_out_of_process(tmp_path):
    path = tmp_path / "north.py"
    path.write_text("SB3_FOG_SCORE_FUNCTION = 'north'\nALPHA = 0.0\n\ndef north(state):\n    return state[1] > 0.0\n")
    score = load_score_file(path)
    assert isinstance(score, SandboxedScore) and score.function_name == "north"
    env = FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, score=score, seed=0)
    model = tiny_fog(env)
    model.learn(300)
    assert score.sandbox is not None and score._worker._process.pid != os.getpid()  # noqa: SLF001  (it ran there)
    _, _, _, _, info = env.step(env.action_space.sample())
    assert info["score"] == (1.0 if info["state"][1] > 0 else 0.0)
    score.close()


def test_an_endless_loop_stops_training_with_a_score_error(tmp_path):
    path = tmp_path / "loops.py"
    path.write_text("def score(state):\n    while state[1] > -1000.0:\n        pass\n    return 1.0\n")
    score = load_score_file(path, timeout=1.0)
    score.start()
    model = tiny_fog(FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, score=score, seed=0))
    started = time.monotonic()
    with pytest.raises(ScoreError, match="score 'loops' did not finish a batch of 1 states within 1 s"):
        model.learn(200)
    assert time.monotonic() - started < 10.0
    score.close()


def test_a_dead_worker_is_a_score_error_and_the_next_call_restarts_it():
    # a crash (the worker's first process ends as the confined one did: by the same signal) and an exit
    source = payload(f"""
        def score(state):
            if state[0] == 1:
                {REAL}('ctypes').string_at(0)
            if state[0] == 2:
                {REAL}('os')._exit(7)
            return 1.0
        """)
    score = SandboxedScore(source, name="fragile")
    try:
        assert score(np.zeros((2, 3))).tolist() == [1.0, 1.0]
        first = score._worker._process.pid  # noqa: SLF001
        with pytest.raises(ScoreError, match="score 'fragile' its worker process died on a batch of 1 states .signal SIGSEGV"):
            score(np.ones((1, 3)))
        with pytest.raises(ScoreError, match="score 'fragile' its worker process died on a batch of 1 states .exit code 7"):
            score(np.full((1, 3), 2.0))
        assert score(np.zeros((1, 3))).tolist() == [1.0]
        os.kill(score._worker._process.pid, signal.SIGKILL)  # noqa: SLF001  (gone between calls)
        time.sleep(0.2)
        assert score(np.zeros((1, 3))).tolist() == [1.0] and score._worker._process.pid != first  # noqa: SLF001
    finally:
        score.close()


def test_errors_name_the_score_and_the_state():
    score = SandboxedScore("def score(state):\n    return state[5]\n", name="short", alpha=0.5)
    with pytest.raises(ScoreError, match=r"score 'short' raised IndexError \(line 2\) on state 0 of the batch: \[0\., 1\.\]"):
        score(np.array([[0.0, 1.0]]))
    with pytest.raises(ScoreError, match=r"score 'score' returned a value above 1 \(1 of 1 outside \[0, 1\]\) on state 0"):
        SandboxedScore("def score(state):\n    return 2.0\n")(np.zeros((1, 2)))
    with pytest.raises(ScoreError, match="returned NaN"):
        SandboxedScore("def score(state):\n    return float('nan')\n")(np.zeros((1, 2)))
    assert SandboxedScore("def score(state):\n    return 0\n", alpha=0.5)(np.zeros((2, 2))).tolist() == [0.5, 0.5]


def test_the_score_pickles_and_closes(tmp_path):
    path = tmp_path / "s.py"
    path.write_text("ALPHA = 0.5\n" + ANT_NORTH)
    score = load_score_file(path)
    states = np.array([[0.0, 1.0], [0.0, -1.0]])
    assert score(states).tolist() == [1.0, 0.5]
    pid = score._worker._process.pid  # noqa: SLF001
    clone = pickle.loads(pickle.dumps(score))
    assert clone._worker is None and clone.alpha == 0.5 and clone.path == str(path)  # noqa: SLF001
    assert clone(states).tolist() == [1.0, 0.5] and clone._worker._process.pid != pid  # noqa: SLF001
    clone_pid = clone._worker._process.pid  # noqa: SLF001
    score.close()
    del clone
    gc.collect()
    time.sleep(0.2)
    for gone in (pid, clone_pid):
        with pytest.raises(ProcessLookupError):
            os.kill(gone, 0)


def test_a_forked_process_starts_its_own_worker_and_exit_stops_it(tmp_path):
    from stable_baselines3.common.vec_env import SubprocVecEnv

    score = SandboxedScore(ANT_NORTH, alpha=0.5)
    score(np.zeros((1, 2)))  # the parent's worker runs before the fork
    parent_pid = score._worker._process.pid  # noqa: SLF001
    venv = SubprocVecEnv([lambda: FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, score=score)], start_method="fork")
    try:
        venv.reset()
        _, _, _, infos = venv.step(np.zeros((1, 2), dtype=np.float32))
        assert infos[0]["score"] in (0.5, 1.0)
    finally:
        venv.close()
    assert score(np.array([[0.0, 1.0]])).tolist() == [1.0] and score._worker._process.pid == parent_pid  # noqa: SLF001
    score.close()
    script = ("import numpy as np\nfrom sb3_fog.llm import SandboxedScore\ns = SandboxedScore('def score(state):\\n    return 1.0\\n')\n"
              "s(np.zeros((1, 1)))\nprint(s._worker._process.pid)\n")  # fmt: skip
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120, check=True)
    time.sleep(0.2)
    with pytest.raises(ProcessLookupError):
        os.kill(int(out.stdout.split()[-1]), 0)


def test_sb3_fog_train_with_an_llm_file_score_in_subprocess_envs(tmp_path):
    from sb3_fog.experiments.cli import main

    score_file = tmp_path / "north.py"
    score_file.write_text("ALPHA = 0.0\n\ndef score(state):\n    return 1.0 if state[1] > 0 else 0.5\n")
    tiny = Path(__file__).resolve().parents[1] / "configs" / "tiny_point.yaml"
    run = tmp_path / "run"
    overrides = ["--set", "epochs=1", "--set", f"score={{name: llm_file, kwargs: {{path: {score_file}, timeout: 5}}}}",
                 "--set", "env.n_envs=2", "--set", "env.vec_env=subproc", "--set", "algo_kwargs.train_freq=[50, step]"]  # fmt: skip
    assert main(["train", str(tiny), "--out", str(run), *overrides]) == 0
    metrics = json.loads((run / "metrics.json").read_text())
    assert 0.0 < metrics["metrics"]["mean_score"] <= 1.0


def test_the_registry_checks_the_timeout(tmp_path):
    from sb3_fog.experiments import ConfigError, load_config

    tiny = Path(__file__).resolve().parents[1] / "configs" / "tiny_point.yaml"
    score_file = tmp_path / "s.py"
    score_file.write_text(ANT_NORTH)
    with pytest.raises(ConfigError, match="timeout"):
        load_config(tiny, overrides=[f"score={{name: llm_file, kwargs: {{path: {score_file}, timeout: 0}}}}"])
    with pytest.raises(ConfigError, match="allow_unconfined"):
        load_config(tiny, overrides=[f"score={{name: llm_file, kwargs: {{path: {score_file}, allow_unconfined: 'yes'}}}}"])
    config = load_config(tiny, overrides=[f"score={{name: llm_file, kwargs: {{path: {score_file}, allow_unconfined: true}}}}"])
    from sb3_fog.experiments.registry import build_score

    built = build_score(config.score, seed=0)
    try:
        assert built.allow_unconfined is True
    finally:
        built.close()


def test_the_cli_batches_an_llm_score_over_its_envs(tmp_path):
    # one worker round trip per call: with several envs the CLI scores their states in one batch
    from sb3_fog.experiments import load_config
    from sb3_fog.experiments.builders import build_train_env
    from sb3_fog.experiments.registry import build_score
    from sb3_fog.wrappers import VecStateScoring

    score_file = tmp_path / "north.py"
    score_file.write_text("def score(state):\n    return state[1] > 0\n")
    tiny = Path(__file__).resolve().parents[1] / "configs" / "tiny_point.yaml"
    score = {"name": "llm_file", "kwargs": {"path": str(score_file)}}
    for n_envs, batched in ((2, True), (1, False)):
        config = load_config(tiny, overrides={"score": score, "env.n_envs": n_envs, "algo_kwargs.train_freq": [50, "step"]})
        built = build_score(config.score, seed=0)
        venv = build_train_env(config, built, seed=0)
        try:
            assert isinstance(venv, VecStateScoring) is batched
            venv.reset()
            _, _, _, infos = venv.step(np.zeros((n_envs, 2), dtype=np.float32))
            assert all(info["score"] in (0.0, 1.0) for info in infos)
        finally:
            venv.close()
            built.close()
