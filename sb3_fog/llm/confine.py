"""OS confinement of a score worker, applied by the worker to itself before any untrusted code runs.

Standalone on purpose (the standard library, and libseccomp through ``pyseccomp``, only):
:mod:`sb3_fog.llm.runner` loads this file by path inside a ``python -I`` worker, which never
imports ``sb3_fog``. Two steps, with a ``fork`` between them (the runner's):

:func:`enter_namespaces`, in the process the parent started:

1. a fresh, empty **session keyring** (the caller's keys are no longer possessed);
2. new **network, IPC and PID namespaces** (no interfaces but a down loopback; no SysV IPC object
   or POSIX message queue of the host; no process of the host can be named): as root directly,
   otherwise inside a new user namespace, which also gives the capability to ``chroot``. A new PID
   namespace holds only the children made after it, hence the fork: the child is its first process.

:func:`confine`, in that child, which then runs the function:

3. ``chroot`` into the worker's empty, unwritable folder (no file, no binary, no socket path left);
4. **credentials**: root switches to ``nobody`` (65534; root would ignore ``RLIMIT_NPROC``), a
   user in a user namespace drops every capability;
5. **Landlock** where the kernel has it: no file access at all, no TCP bind / connect, no signals
   or abstract unix sockets outside the worker;
6. **rlimits**, soft and hard alike (a hard limit cannot be raised again): ``RLIMIT_NPROC`` 0 (no
   new process or thread), ``RLIMIT_FSIZE`` 0 (no byte written to any file), ``RLIMIT_CORE`` 0,
   ``RLIMIT_NOFILE``, ``RLIMIT_AS`` (memory) and ``RLIMIT_CPU`` (CPU seconds of the worker's life);
7. a **seccomp** filter (libseccomp): the system calls in :data:`DENIED_SYSCALLS` fail with
   ``EPERM`` (files, sockets, SysV / POSIX IPC, keyrings, ptrace and other processes' memory,
   signals, new processes and programs, namespaces, mounts, kernel modules and the like); calls of
   another architecture's ABI kill the worker.

Layers 3 (for root) and 6 are always applied: the worker stops if they cannot be. The others depend
on the kernel and on libseccomp, and are reported as a mask; the parent refuses to run the code
when one of :data:`REQUIRED` is missing, unless its caller allowed that.
"""

from __future__ import annotations

import ctypes
import os
import platform
import resource
import signal

try:  # a maintained binding of libseccomp (ctypes); without it the seccomp layer is reported missing
    import pyseccomp
except (ImportError, OSError, AttributeError):  # not installed, or libseccomp.so.2 missing or too old
    pyseccomp = None

NOBODY = 65534
_CLONE_NEWIPC, _CLONE_NEWUSER, _CLONE_NEWPID, _CLONE_NEWNET = 0x08000000, 0x10000000, 0x20000000, 0x40000000
_PR_SET_PDEATHSIG, _PR_SET_NO_NEW_PRIVS = 1, 38
_LANDLOCK_CREATE_RULESET, _LANDLOCK_RESTRICT_SELF = 444, 446  # the same numbers on every architecture
_CAPABILITY_VERSION_3 = 0x20080522
_KEYCTL = {"x86_64": 250, "aarch64": 219}  # keyctl(2)'s number where the worker can join a new session keyring
_KEYCTL_JOIN_SESSION_KEYRING = 1

#: The bits of the layer mask a worker reports.
(NETWORK_NAMESPACE, CHROOT, UNPRIVILEGED, LANDLOCK_FILES, LANDLOCK_NETWORK, LANDLOCK_SCOPE, IPC_NAMESPACE,
 PID_NAMESPACE, SESSION_KEYRING, SECCOMP) = (1 << i for i in range(10))  # fmt: skip
LAYER_NAMES = {
    NETWORK_NAMESPACE: "network namespace",
    IPC_NAMESPACE: "IPC namespace",
    PID_NAMESPACE: "PID namespace",
    SESSION_KEYRING: "a new session keyring",
    CHROOT: "chroot into an empty folder",
    UNPRIVILEGED: "unprivileged user",
    LANDLOCK_FILES: "Landlock: no file access",
    LANDLOCK_NETWORK: "Landlock: no TCP bind / connect",
    LANDLOCK_SCOPE: "Landlock: no signals or abstract sockets outside",
    SECCOMP: "seccomp: no files, sockets, IPC, keyrings, ptrace, signals or new processes",
}
#: The layers LLM-written code runs with unless the caller allows less; files are closed by chroot
#: or by Landlock (either).
REQUIRED = UNPRIVILEGED | NETWORK_NAMESPACE | IPC_NAMESPACE | PID_NAMESPACE | SESSION_KEYRING | SECCOMP
FILE_LAYERS = CHROOT | LANDLOCK_FILES
#: Names of layers that :func:`enter_namespaces` and :func:`confine` can leave out, as on a kernel
#: without them (for tests); ``namespaces`` stands for the three namespaces and the chroot.
SKIPPABLE = frozenset({"network", "ipc", "pid", "keyring", "chroot", "landlock", "seccomp", "namespaces"})

#: System calls the worker may not make once its filter is loaded (numpy's arithmetic needs none).
DENIED_SYSCALLS = (
    # files by path: open, create, change, delete (reading metadata, stat, stays allowed)
    "open", "openat", "openat2", "creat", "open_by_handle_at", "name_to_handle_at", "truncate", "mknod", "mknodat",
    "link", "linkat", "symlink", "symlinkat", "unlink", "unlinkat", "rename", "renameat", "renameat2", "mkdir",
    "mkdirat", "rmdir", "chmod", "fchmodat", "fchmodat2", "chown", "lchown", "fchownat", "utime", "utimes",
    "utimensat", "futimesat", "setxattr", "lsetxattr", "removexattr", "lremovexattr", "memfd_create",
    "memfd_secret", "inotify_init", "inotify_init1", "fanotify_init", "chdir", "chroot", "pivot_root",
    # sockets
    "socket", "socketpair", "connect", "bind", "listen", "accept", "accept4", "sendto", "sendmsg", "sendmmsg",
    "recvfrom", "recvmsg", "recvmmsg", "socketcall",
    # SysV and POSIX IPC, keyrings
    "msgget", "msgsnd", "msgrcv", "msgctl", "semget", "semop", "semtimedop", "semctl", "shmget", "shmat", "shmdt",
    "shmctl", "ipc", "mq_open", "mq_unlink", "mq_timedsend", "mq_timedreceive", "mq_notify", "mq_getsetattr",
    "keyctl", "add_key", "request_key",
    # other processes: memory, tracing, signals, handles, scheduling of their pages
    "ptrace", "process_vm_readv", "process_vm_writev", "kcmp", "pidfd_open", "pidfd_getfd", "pidfd_send_signal",
    "kill", "tkill", "tgkill", "rt_sigqueueinfo", "rt_tgsigqueueinfo", "move_pages", "migrate_pages",
    "process_madvise", "process_mrelease",
    # new processes and programs, sessions, the death signal and other process attributes
    "fork", "vfork", "clone", "clone3", "execve", "execveat", "setsid", "setpgid", "prctl", "personality",
    "setuid", "setgid", "setreuid", "setregid", "setresuid", "setresgid", "setgroups", "setfsuid", "setfsgid",
    "capset",
    # namespaces, mounts, the kernel
    "unshare", "setns", "mount", "umount2", "fsopen", "fsmount", "fsconfig", "fspick", "move_mount", "open_tree",
    "mount_setattr", "bpf", "perf_event_open", "userfaultfd", "io_uring_setup", "io_uring_enter",
    "io_uring_register", "init_module", "finit_module", "delete_module", "kexec_load", "kexec_file_load",
    "reboot", "swapon", "swapoff", "sethostname", "setdomainname", "acct", "quotactl", "syslog", "iopl",
    "ioperm", "modify_ldt", "vhangup", "lookup_dcookie", "landlock_create_ruleset", "landlock_add_rule",
    "landlock_restrict_self",
)  # fmt: skip


class _RulesetAttr(ctypes.Structure):
    _fields_ = [("handled_access_fs", ctypes.c_uint64), ("handled_access_net", ctypes.c_uint64), ("scoped", ctypes.c_uint64)]


class _CapHeader(ctypes.Structure):
    _fields_ = [("version", ctypes.c_uint32), ("pid", ctypes.c_int)]


class _CapData(ctypes.Structure):
    _fields_ = [("effective", ctypes.c_uint32), ("permitted", ctypes.c_uint32), ("inheritable", ctypes.c_uint32)]


def _libc() -> ctypes.CDLL:
    return ctypes.CDLL(None, use_errno=True)


def _skipped(skip: frozenset[str], name: str) -> bool:
    return name in skip or (name in ("network", "ipc", "pid", "chroot") and "namespaces" in skip)


def missing(layers: int) -> list[str]:
    """The names of the :data:`REQUIRED` layers (and of file confinement) that ``layers`` lacks."""
    names = [name for bit, name in LAYER_NAMES.items() if bit & REQUIRED and not layers & bit]
    if not layers & FILE_LAYERS:
        names.append(f"{LAYER_NAMES[CHROOT]} or {LAYER_NAMES[LANDLOCK_FILES]}")
    return names


def _new_session_keyring(libc: ctypes.CDLL) -> int:
    """Join a new anonymous session keyring: keys of the caller's session are no longer possessed."""
    number = _KEYCTL.get(platform.machine())
    if number is None or libc.syscall(number, _KEYCTL_JOIN_SESSION_KEYRING, None) < 0:
        return 0
    return SESSION_KEYRING


def enter_namespaces(skip: frozenset[str] = frozenset()) -> int:
    """Steps 1-2: a new session keyring and new network, IPC and PID namespaces (the latter for children).

    The process must be single-threaded (``unshare`` of a user namespace requires it).

    :param skip: layers to leave out (:data:`SKIPPABLE`), as on a kernel without them.
    :return: the mask of the layers entered; :data:`PID_NAMESPACE` holds for the next child.
    """
    libc = _libc()
    layers = 0 if _skipped(skip, "keyring") else _new_session_keyring(libc)
    root = os.geteuid() == 0
    wanted = [(bit, flag) for name, bit, flag in (
        ("network", NETWORK_NAMESPACE, _CLONE_NEWNET), ("ipc", IPC_NAMESPACE, _CLONE_NEWIPC),
        ("pid", PID_NAMESPACE, _CLONE_NEWPID)) if not _skipped(skip, name)]  # fmt: skip
    if wanted:
        flags = sum(flag for _, flag in wanted) | (0 if root else _CLONE_NEWUSER)
        if libc.unshare(flags) == 0:
            layers |= sum(bit for bit, _ in wanted)
    return layers


def _drop_root() -> None:
    os.setgroups([])
    os.setresgid(NOBODY, NOBODY, NOBODY)
    os.setresuid(NOBODY, NOBODY, NOBODY)  # clears every capability


def _drop_capabilities(libc: ctypes.CDLL) -> None:
    """In a user namespace the worker holds all capabilities there (it needed them to chroot): drop them."""
    data = (_CapData * 2)()
    if libc.capset(ctypes.byref(_CapHeader(_CAPABILITY_VERSION_3, 0)), data) != 0:
        raise OSError(ctypes.get_errno(), "capset failed")


def landlock_abi(libc: ctypes.CDLL | None = None) -> int:
    """The kernel's Landlock ABI version, 0 where there is none."""
    libc = libc or _libc()
    return max(0, int(libc.syscall(_LANDLOCK_CREATE_RULESET, None, ctypes.c_size_t(0), ctypes.c_uint32(1))))


def _landlock(libc: ctypes.CDLL) -> tuple[int, int]:
    """Forbid every file access, TCP bind / connect and outside signals; a ruleset without rules allows nothing."""
    abi = landlock_abi(libc)
    if abi < 1:
        return 0, 0
    # file rights: 13 in ABI 1, REFER in 2, TRUNCATE in 3, IOCTL_DEV in 5
    files = (1 << 13) - 1 | (1 << 13 if abi >= 2 else 0) | (1 << 14 if abi >= 3 else 0) | (1 << 15 if abi >= 5 else 0)
    attr = _RulesetAttr(files, 0b11 if abi >= 4 else 0, 0b11 if abi >= 6 else 0)
    size = 8 if abi < 4 else 16 if abi < 6 else 24  # older kernels reject the fields they do not know
    fd = int(libc.syscall(_LANDLOCK_CREATE_RULESET, ctypes.byref(attr), ctypes.c_size_t(size), ctypes.c_uint32(0)))
    if fd < 0:
        return 0, abi
    try:
        if libc.syscall(_LANDLOCK_RESTRICT_SELF, ctypes.c_int(fd), ctypes.c_uint32(0)) != 0:
            return 0, abi
    finally:
        os.close(fd)
    return LANDLOCK_FILES | (LANDLOCK_NETWORK if abi >= 4 else 0) | (LANDLOCK_SCOPE if abi >= 6 else 0), abi


def seccomp_available() -> bool:
    """Whether libseccomp and its binding load here (the seccomp layer can be applied)."""
    return pyseccomp is not None


def _seccomp() -> int:
    """Load the filter: :data:`DENIED_SYSCALLS` fail with EPERM, another architecture's calls kill."""
    if pyseccomp is None:
        return 0
    rules = pyseccomp.SyscallFilter(pyseccomp.ALLOW)  # its default for a foreign architecture: kill
    for name in DENIED_SYSCALLS:
        number = pyseccomp.resolve_syscall(pyseccomp.Arch.NATIVE, name)
        if number != -1:  # -1: no such call on this architecture (e.g. open on aarch64)
            rules.add_rule(pyseccomp.ERRNO(1), number)
    rules.load()
    return SECCOMP


def confine(
    folder: str, memory_bytes: int, cpu_seconds: int, layers: int = 0, skip: frozenset[str] = frozenset()
) -> tuple[int, int]:
    """Steps 3-7: confine the calling process (single-threaded, everything it needs already imported).

    :param folder: an empty folder the process cannot write: its new root.
    :param memory_bytes: the address-space limit (0: none).
    :param cpu_seconds: the CPU-time limit of the process's whole life (soft and hard).
    :param layers: the mask :func:`enter_namespaces` returned (before the fork).
    :param skip: layers to leave out (:data:`SKIPPABLE`), as on a kernel without them.
    :return: the mask of applied layers and the kernel's Landlock ABI version.
    :raises OSError: when a required layer cannot be applied.
    """
    libc = _libc()
    root = os.geteuid() == 0
    try:
        if _skipped(skip, "chroot"):
            raise PermissionError
        os.chroot(folder)
        os.chdir("/")
        layers |= CHROOT
    except OSError:
        os.chdir(folder)
    if root:
        _drop_root()
    elif layers & (NETWORK_NAMESPACE | IPC_NAMESPACE | PID_NAMESPACE):  # in a user namespace
        _drop_capabilities(libc)
    if os.geteuid() != 0 and os.getuid() != 0:
        layers |= UNPRIVILEGED
    else:
        raise OSError("the worker still runs as root")
    # set after the credentials change, which clears it: the worker dies with its parent
    libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    if libc.prctl(_PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0:
        raise OSError(ctypes.get_errno(), "PR_SET_NO_NEW_PRIVS failed")
    landlock_layers, abi = (0, landlock_abi(libc)) if _skipped(skip, "landlock") else _landlock(libc)
    layers |= landlock_layers
    for limit, value in ((resource.RLIMIT_NPROC, 0), (resource.RLIMIT_FSIZE, 0), (resource.RLIMIT_CORE, 0),
                         (resource.RLIMIT_NOFILE, 16), (resource.RLIMIT_CPU, cpu_seconds)):  # fmt: skip
        resource.setrlimit(limit, (value, value))
    if memory_bytes > 0:
        resource.setrlimit(resource.RLIMIT_AS, (memory_bytes, memory_bytes))
    if not _skipped(skip, "seccomp"):
        layers |= _seccomp()  # last: the steps above make calls it denies
    return layers, abi


def hold(child: int) -> None:
    """Wait for the confined child, then end as it ended (the parent reads this process's exit status).

    Runs in the process the parent started, which runs none of the function's code. ``SIGTERM``
    (the parent's way to stop a worker) kills the child and reaps it first, so that no exited worker
    is left for the system's init to reap. This process dies with its parent, and the child dies with
    it (the child's parent-death signal; the child is also the first process of its PID namespace,
    whose end ends every process in it).
    """

    def stop(*_: object) -> None:
        os.kill(child, signal.SIGKILL)
        os.waitpid(child, 0)
        os._exit(0)

    signal.signal(signal.SIGTERM, stop)
    _libc().prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))  # ending as the child did writes no core file
    _, status = os.waitpid(child, 0)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if os.WIFSIGNALED(status):
        number = os.WTERMSIG(status)
        signal.signal(number, signal.SIG_DFL)
        os.kill(os.getpid(), number)
    os._exit(os.waitstatus_to_exitcode(status) if os.WIFEXITED(status) else 1)
