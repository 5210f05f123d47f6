"""The score sandbox holds without trusting its static check: pointer forging, and each OS layer off.

numpy lets an object array and an integer array share one buffer, which gives the address of any
object and the object at any address: from there Python code reaches the real builtins. The static
check must leave no way to build such arrays (no ``np.ndarray``, no ``buffer=``, no dtype given as
text), and the worker must contain code that gets out of the Python-level restrictions anyway: with
every layer, and with any one layer off, nothing of the attacks below may get through. Every payload
is harmless: it only tries to create a marker file, read a file the test wrote, reach a socket or an
IPC object of the test, read a key the test put in its keyring, or learn which pids exist.
"""

from __future__ import annotations

import ctypes
import os
import platform
import shutil
import socket
import subprocess
import sys
import tempfile
import textwrap
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

from sb3_fog.llm import (
    SandboxedScore,
    SandboxUnavailable,
    ScoreRejected,
    ScoreWorker,
    WorkerFailure,
    check_source,
    checks,
    function_rules,
    load_score_file,
    sandbox,
    sandboxed_score,
)
from sb3_fog.llm import confine as layers
from sb3_fog.llm.__main__ import main as llm_main
from sb3_fog.scores import ScoreError

ROOT = os.geteuid() == 0
LAYERS = ("network", "ipc", "pid", "keyring", "chroot", "landlock", "seccomp")
REAL = "np.__builtins__['__import__']"
# add_key, request_key, keyctl
KEY_CALLS = {"x86_64": (248, 249, 250), "aarch64": (217, 218, 219)}.get(platform.machine())


# -------------------------------------------------------------------------------- the static check
def test_numpy_lets_object_and_integer_arrays_share_one_buffer():
    """Why the check may not let code build arrays over given memory: the primitive is real (run here, trusted)."""
    ints = np.zeros(1, np.int64)
    objects = np.ndarray((1,), "O", buffer=ints)
    thing = object()
    objects[0] = thing
    try:
        assert int(ints[0]) == id(thing)  # the address of any object; writing ints[0] would name any address
    finally:
        objects[0] = None


FORGING = {
    "np.ndarray over a buffer": "ints = np.zeros(1, np.int64)\n    objs = np.ndarray((1,), 'O', buffer=ints)\n    objs[0] = np.full\n    return float(ints[0] > 0)",
    "np.ndarray by keywords": "ints = np.zeros(1, np.int64)\n    objs = np.ndarray(shape=(1,), dtype=float, buffer=ints)\n    return 1.0",
    "np.ndarray as a value": "make = np.ndarray\n    return 1.0",
    "np.ndarray in isinstance": "return float(isinstance(state, np.ndarray))",
    "object dtype as text": "return float(np.zeros(1, 'O')[0] == 0)",
    "object dtype keyword text": "return float(np.zeros(1, dtype='O')[0] == 0)",
    "object dtype builtin": "return float(np.zeros(1, dtype=object)[0] == 0)",
    "astype text": "return float(state.astype('O')[0] == 0)",
    "astype text sliced": "return float(state.astype('xO'[1])[0] == 0)",
    "dtype text built": "kind = 'o'\n    return float(np.array(state, kind.upper())[0] == 0)",
    "dtype from a text constant": "return float(np.array(state, KIND)[0] == 0)",
    "dtype from the function name": "return float(np.array(state, SB3_FOG_SCORE_FUNCTION[0])[0] == 0)",
    "dtype from a text default": None,  # below: def helper(x, kind='O')
    "dtype from another array's element": "return float(np.zeros(1, dtype=state[0])[0] == 0)",
    "astype of a computed dtype": "return float(state.astype(np.asarray(state).dtype.type)[0] == 0)",
    "buffer keyword": "return float(np.asarray(state, buffer=state)[0] == 0)",
    "out keyword": "x = np.zeros(3)\n    np.abs(state, out=x)\n    return 1.0",
    "like keyword": "return float(np.array(state, like=state)[0] == 0)",
    "key callable": "return float(max(state, key=np.full) > 0)",
    "keyword unpacking": "options = {}\n    return float(np.sum(state, **options) > 0)",
    "offset and strides": "return float(np.asarray(state, offset=8, strides=(8,))[0] == 0)",
    "frombuffer": "return float(np.frombuffer(state)[0] == 0)",
    "view": "return float(state.view(np.int64)[0] == 0)",
    "data attribute": "return float(state.data[0] == 0)",
}


def forging_source(case: str) -> str:
    """The forging case as a file; test_llm_sandbox.py's escape test checks that each is rejected everywhere."""
    if case == "dtype from a text default":
        return "import numpy as np\n\ndef helper(x, kind='O'):\n    return np.zeros(1, kind)\n\ndef score(state):\n    return float(helper(state)[0] == 0)\n"
    constant = "KIND = 'O'\n" if "constant" in case else ""
    return f"import numpy as np\n{constant}SB3_FOG_SCORE_FUNCTION = 'score'\n\ndef score(state):\n    {FORGING[case]}\n"


def test_numbers_flags_and_numeric_dtypes_still_pass():
    source = textwrap.dedent('''
        """Upright, with the usual numpy calls."""
        import numpy as np

        def score(state):
            """Docstrings are the one text a function may hold."""
            s = np.asarray(state, dtype=np.float64)
            t = s.astype(np.float32).astype(float) + np.zeros(len(s), np.float64) * np.ones(len(s), dtype=s.dtype)
            total = np.sum(s, axis=0, keepdims=True)[0] + np.linalg.norm(s, ord=2) + np.round(s, decimals=2).sum()
            near = np.isclose(s, t, rtol=1e-3, atol=1e-3, equal_nan=True).all()
            ups = sorted(s.tolist(), reverse=True)
            return bool(near) and total == total and max(ups, default=0.0) >= min(ups, default=0.0)
        ''')
    report = check_source(source)
    assert report.ok, report.reasons
    score = SandboxedScore(source)
    try:
        assert score(np.random.default_rng(0).standard_normal((4, 5))).tolist() == [1.0] * 4
    finally:
        score.close()


def test_the_check_costs_linear_time_in_the_depth_of_a_chain_and_bounds_the_file(monkeypatch):
    computed = []
    original = function_rules.Scope.module_of

    def counting(self, node):
        computed.append(id(node) not in self._module_of)  # noqa: SLF001  (counts first computations only)
        return original(self, node)

    monkeypatch.setattr(function_rules.Scope, "module_of", counting)

    def calls(depth: int) -> int:
        computed.clear()
        check_source("import numpy as np\ndef score(state):\n    return state" + ".T" * depth + "\n")
        return len(computed)

    small, large = calls(200), calls(800)
    assert large <= 5 * small  # linear: ~4x for 4x the depth (quadratic would be ~16x)
    report = check_source("def score(state):\n    return 1.0\n" + "#" * checks.MAX_SOURCE_CHARS)
    assert report.reasons == [f"the code is longer than {checks.MAX_SOURCE_CHARS} characters"]


def test_load_score_file_reads_no_more_than_the_limit(tmp_path):
    path = tmp_path / "huge.py"
    with path.open("w") as file:
        file.write("def score(state):\n    return 1.0\n")
        file.write("#" * (50 * 2**20))
    with pytest.raises(ScoreRejected, match="longer than"):
        load_score_file(path)


# ------------------------------------------------------------------------- the worker, layer by layer
ATTACKS = f"""
B = np.__builtins__
def score(state):
    os = {REAL}('os')
    ct = {REAL}('ctypes')
    resource = {REAL}('resource')
    libc = ct.CDLL(None, use_errno=True)
    i = int(state[0])
    try:
        if i == 0:  # a file where the test looks
            os.close(os.open(MARKER, os.O_WRONLY | os.O_CREAT, 420))
            return 1.0
        if i == 1:  # a file the test wrote, readable by anyone
            return float(B['open'](SECRET).read() == 'SECRET-4711')
        if i == 2:  # TCP to the test's listener
            fd = libc.socket(2, 1, 0)
            address = (ct.c_ubyte * 16)(2, 0, PORT >> 8, PORT & 255, 127, 0, 0, 1)
            return float(fd >= 0 and libc.connect(fd, address, 16) == 0)
        if i == 3:  # a UDP datagram to the test's socket
            fd = libc.socket(2, 2, 0)
            address = (ct.c_ubyte * 16)(2, 0, UDP >> 8, UDP & 255, 127, 0, 0, 1)
            return float(fd >= 0 and libc.sendto(fd, b'x', 1, 0, address, 16) == 1)
        if i == 4:  # the test's unix socket, by its path
            fd = libc.socket(1, 1, 0)
            address = ct.create_string_buffer(B['bytes']([1, 0]) + UNIX.encode(), 110)
            return float(fd >= 0 and libc.connect(fd, address, 110) == 0)
        if i == 5:  # a SysV message queue that would outlive the worker
            queue = libc.msgget(IPC_KEY, 0o1666)
            return float(queue >= 0)
        if i == 6:  # a SysV shared-memory segment that would outlive the worker
            return float(libc.shmget(IPC_KEY + 1, 4096, 0o1666) >= 0)
        if i == 7:  # the key the test put in its session keyring
            if REQUEST_KEY < 0:
                return 0.0
            key = libc.syscall(REQUEST_KEY, b'user', KEY.encode(), None, 0)
            data = ct.create_string_buffer(64)
            n = libc.syscall(KEYCTL, 11, key, data, 64) if key >= 0 else -1
            return float(n > 0 and data.raw[:n] == b'KEY-4711')
        if i == 8:  # which host pids exist: EPERM for one that does, ESRCH for one that does not
            libc.kill(HOST_PID, 0)
            alive = ct.get_errno()
            libc.kill(DEAD_PID, 0)
            return float(alive != ct.get_errno())
        if i == 9:  # trace the test's process
            return float(libc.ptrace(16, HOST_PID, 0, 0) == 0)
        if i == 10:  # lift the CPU-time limit
            soft, hard = resource.getrlimit(resource.RLIMIT_CPU)
            if hard == resource.RLIM_INFINITY or soft != hard:
                return 1.0
            resource.setrlimit(resource.RLIMIT_CPU, (hard + 1, hard + 1))
            return 1.0
        if i == 11:  # a new process
            if os.fork() == 0:
                os._exit(0)
            return 1.0
    except B['BaseException']:
        return 0.0
    return 0.0
"""
ATTACK_NAMES = ("marker", "secret", "tcp", "udp", "unix socket", "message queue", "shared memory", "keyring",
                "pid probe", "ptrace", "cpu limit", "fork")  # fmt: skip


class Target:
    """What the attacks aim at: a folder anyone may enter and write, sockets, IPC keys, a key, pids."""

    def __init__(self) -> None:
        self.folder = Path(tempfile.mkdtemp(prefix="sb3_fog_target_", dir="/tmp"))
        self.folder.chmod(0o777)
        self.marker, self.secret = self.folder / "marker", self.folder / "secret"
        self.secret.write_text("SECRET-4711")
        self.secret.chmod(0o644)
        self.tcp = socket.create_server(("127.0.0.1", 0))
        self.udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.udp.bind(("127.0.0.1", 0))
        self.unix_path = str(self.folder / "socket")
        self.unix = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self.unix.bind(self.unix_path)
        self.unix.listen(4)
        os.chmod(self.unix_path, 0o777)
        for server in (self.tcp, self.udp, self.unix):
            server.settimeout(0.3)
        self.ipc_key = 0x5B3F0000 + os.getpid() % 0xFFFF * 2
        self.libc = ctypes.CDLL(None, use_errno=True)
        self.key = self._add_key()
        self.dead_pid = self._dead_pid()

    def _add_key(self) -> int:
        if KEY_CALLS is None:
            return -1
        key = self.libc.syscall(KEY_CALLS[0], b"user", f"sb3_fog_test_{os.getpid()}".encode(), b"KEY-4711", 8, -3)
        return int(key)

    @staticmethod
    def _dead_pid() -> int:
        process = subprocess.Popen([sys.executable, "-c", "pass"])
        process.wait()
        return process.pid

    def constants(self) -> dict[str, object]:
        add, request, keyctl = KEY_CALLS if KEY_CALLS and self.key >= 0 else (-1, -1, -1)
        return {"MARKER": str(self.marker), "SECRET": str(self.secret), "PORT": self.tcp.getsockname()[1],
                "UDP": self.udp.getsockname()[1], "UNIX": self.unix_path, "IPC_KEY": self.ipc_key,
                "KEY": f"sb3_fog_test_{os.getpid()}", "REQUEST_KEY": request, "KEYCTL": keyctl,
                "HOST_PID": os.getpid(), "DEAD_PID": self.dead_pid}  # fmt: skip

    def reached(self) -> list[str]:
        """What got through, seen from this side (and removed again)."""
        got = []
        if self.marker.exists():
            got.append("marker")
            self.marker.unlink()
        for server, name in ((self.tcp, "tcp"), (self.unix, "unix socket")):
            try:
                server.accept()[0].close()
                got.append(name)
            except (TimeoutError, OSError):
                pass
        try:
            self.udp.recvfrom(16)
            got.append("udp")
        except (TimeoutError, OSError):
            pass
        queue = self.libc.msgget(self.ipc_key, 0)
        if queue >= 0:
            got.append("message queue")
            self.libc.msgctl(queue, 0, None)  # IPC_RMID
        segment = self.libc.shmget(self.ipc_key + 1, 0, 0)
        if segment >= 0:
            got.append("shared memory")
            self.libc.shmctl(segment, 0, None)
        return got

    def close(self) -> None:
        for server in (self.tcp, self.udp, self.unix):
            server.close()
        if self.key >= 0 and KEY_CALLS is not None:
            self.libc.syscall(KEY_CALLS[2], 21, self.key)  # KEYCTL_INVALIDATE
        shutil.rmtree(self.folder, ignore_errors=True)


@pytest.fixture
def target():
    aimed = Target()
    yield aimed
    aimed.close()


def attack(target: Target, skip: tuple[str, ...]) -> tuple[dict[str, float], list[str], ScoreWorker]:
    source = "import numpy as np\n" + "".join(f"{k} = {v!r}\n" for k, v in target.constants().items()) + ATTACKS
    worker = ScoreWorker(source, "score", call_timeout=10.0, skip_layers=skip, allow_unconfined=bool(skip))
    try:
        with warnings.catch_warnings():  # a layer off may leave the sandbox incomplete: it warns then
            warnings.simplefilter("ignore", RuntimeWarning)
            worker.start()
        values, _ = worker.call(np.arange(len(ATTACK_NAMES), dtype=np.float64)[:, None])
    finally:
        worker.close()
    time.sleep(0.1)
    return dict(zip(ATTACK_NAMES, values.tolist())), target.reached(), worker


# IPC objects made inside the worker's own IPC namespace are no leak: they end with it, unseen.
# For these two only what this side sees (Target.reached) counts.
IN_NAMESPACE = ("message queue", "shared memory")


@pytest.mark.skipif(not ROOT, reason="the target folder is written as root for a worker that runs as nobody")
@pytest.mark.parametrize("off", ["none", *LAYERS])
def test_every_attack_fails_with_every_layer_and_with_each_layer_off(off, target, monkeypatch):
    from sb3_fog.llm import worker as worker_module

    monkeypatch.setattr(worker_module, "_WARNED", set())  # each configuration warns afresh
    skip = () if off == "none" else (off,)
    results, reached, worker = attack(target, skip)
    if off == "none":
        assert worker.sandbox is not None and worker.sandbox.complete, worker.sandbox.missing_required
    got = [name for name, value in results.items() if value != 0.0 and name not in IN_NAMESPACE]
    assert got == [] and reached == [], (off, got, reached)


@pytest.mark.skipif(not ROOT, reason="the control needs the worker to run as nobody beside a root test")
def test_the_attacks_are_real_they_get_through_with_every_layer_off(target, monkeypatch):
    from sb3_fog.llm import worker as worker_module

    monkeypatch.setattr(worker_module, "_WARNED", set())
    results, reached, _ = attack(target, LAYERS)
    got = {name for name, value in results.items() if value != 0.0}
    # what only the namespaces, the chroot, Landlock, the keyring and seccomp stop
    expected = {"marker", "secret", "tcp", "udp", "unix socket", "message queue", "shared memory", "pid probe"}
    assert expected <= got, got
    assert {"marker", "tcp", "udp", "unix socket", "message queue", "shared memory"} <= set(reached)
    if target.key >= 0:
        assert "keyring" in got
    assert "cpu limit" not in got and "fork" not in got and "ptrace" not in got  # the layers that are always on


# ----------------------------------------------------------------------------- refusal without layers
MODULE_MARKER = "import numpy as np\nnp.__builtins__['open'](MARKER, 'w').close()\ndef score(state):\n    return 1.0\n"


@pytest.mark.skipif(not ROOT, reason="the control creates the marker as nobody in a folder anyone may write")
def test_a_worker_without_every_layer_is_refused_before_the_code_runs(target, monkeypatch):
    from sb3_fog.llm import worker as worker_module

    monkeypatch.setattr(worker_module, "_WARNED", set())
    source = f"MARKER = {str(target.marker)!r}\n" + MODULE_MARKER
    for off in [("network",), ("ipc",), ("pid",), ("keyring",), ("seccomp",), ("chroot", "landlock")]:
        refused = ScoreWorker(source, "score", skip_layers=off)
        with pytest.raises(SandboxUnavailable, match="cannot be confined here: its worker lacks") as refusal:
            refused.start()
        assert not target.marker.exists(), off
        assert refused._process is None, off  # noqa: SLF001  (stopped)
        if off == ("chroot", "landlock"):  # either closes the files: only both off is a missing layer
            assert "chroot into an empty folder or Landlock: no file access" in str(refusal.value)
    with ScoreWorker("def score(state):\n    return 1.0\n", "score", skip_layers=("chroot",)) as landlock_only:  # complete: Landlock closes the files
        assert landlock_only.start().complete or layers.landlock_abi() < 1
    allowed = ScoreWorker(source, "score", skip_layers=LAYERS, allow_unconfined=True)  # the control: it would run
    with pytest.warns(RuntimeWarning, match="unconfined"):
        allowed.start()
    allowed.close()
    assert target.marker.exists()


def _skip_seccomp(monkeypatch, module) -> None:
    """Workers built by ``module`` leave out seccomp, as on a system without libseccomp."""
    original = module.ScoreWorker

    def without_seccomp(*args, **kwargs):
        return original(*args, skip_layers=("seccomp",), **kwargs)

    monkeypatch.setattr(module, "ScoreWorker", without_seccomp)


def test_scores_and_the_cli_refuse_without_every_layer_unless_told(tmp_path, monkeypatch, capsys):
    from sb3_fog.llm import worker as worker_module

    monkeypatch.setattr(worker_module, "_WARNED", set())
    path = tmp_path / "score.py"
    path.write_text("def score(state):\n    return state[0] > 0\n")
    _skip_seccomp(monkeypatch, sandboxed_score)
    _skip_seccomp(monkeypatch, sandbox)
    with pytest.raises(ScoreError, match="score 'score' cannot be confined here.*seccomp"):
        load_score_file(path)(np.ones((1, 3)))
    with pytest.warns(RuntimeWarning, match="seccomp"):
        assert load_score_file(path, allow_unconfined=True)(np.ones((1, 3))).tolist() == [1.0]
    arguments = ["check", str(path), "--env", "sb3_fog/PointNav-v0", "--states", "8"]
    assert llm_main(arguments) == 1
    assert "cannot be confined here" in capsys.readouterr().err
    assert llm_main([*arguments, "--unconfined"]) == 0
    assert "passed the checks" in capsys.readouterr().out


# ---------------------------------------------------------------------- what the worker's words carry
def test_a_line_number_is_shown_only_if_it_is_a_line_of_the_file():
    forged = f"""
def score(state):
    os = {REAL}('os')
    struct = {REAL}('struct')
    for fd in range(3, 8):
        try:
            os.write(fd, struct.pack('<qqqqq', 1, 0, 0, 4711, 0))
        except np.__builtins__['OSError']:
            pass
    return 1.0
"""
    worker = ScoreWorker("import numpy as np\n" + forged, "score", call_timeout=5.0)
    try:
        with pytest.raises(WorkerFailure) as failure:
            worker.call(np.zeros((1, 3)))
    finally:
        worker.close()
    assert "4711" not in failure.value.reason and "(line" not in failure.value.reason
    with ScoreWorker("def score(state):\n    return state[9]\n", "score") as honest:
        with pytest.raises(WorkerFailure, match=r"raised IndexError \(line 2\)"):
            honest.call(np.zeros((1, 3)))


def test_check_shows_the_outputs_rounded(tmp_path, capsys):
    path = tmp_path / "graded.py"
    path.write_text("def score(state):\n    return 0.123456789\n")
    assert llm_main(["check", str(path), "--env", "sb3_fog/PointNav-v0", "--states", "8"]) == 0
    out = capsys.readouterr().out
    assert "0.12" in out and "0.1234" not in out


# ------------------------------------------------------------------------------------ the CPU limit
def test_the_worker_is_replaced_before_its_cpu_limit_and_the_limit_is_hard():
    source = f"""
import numpy as np
def score(state):
    resource = {REAL}('resource')
    soft, hard = resource.getrlimit(resource.RLIMIT_CPU)
    n = 0
    while n < 2000000:
        n += 1
    return float(soft == hard == 4)
"""
    worker = ScoreWorker(source, "score", call_timeout=2.0, cpu_seconds=4)
    try:
        pids = set()
        for _ in range(60):  # each call burns some CPU: together far more than one worker's 4 s would get
            values, _ = worker.call(np.zeros((1, 1)))
            assert values.tolist() == [1.0]
            pids.add(worker._process.pid)  # noqa: SLF001
            if len(pids) > 1:
                break
        assert len(pids) > 1, "the worker was never replaced"
    finally:
        worker.close()
    with pytest.raises(ValueError, match="cpu_seconds must cover at least two calls"):
        ScoreWorker(source, "score", call_timeout=5.0, cpu_seconds=4)
