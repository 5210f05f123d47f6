"""OS confinement of a score worker, applied by the worker to itself before any untrusted code runs.

Standalone on purpose (the standard library only): :mod:`sb3_fog.llm.runner` loads this file by
path inside a ``python -I`` worker, which never imports ``sb3_fog``. The layers, in order:

1. a new **network namespace** (no interfaces but a down loopback): as root directly, otherwise
   inside a new user namespace, which also gives the capability to ``chroot``;
2. ``chroot`` into the worker's empty, unwritable folder (no file, no binary, no socket path left);
3. **credentials**: root switches to ``nobody`` (65534; root would ignore ``RLIMIT_NPROC``), a
   user in a user namespace drops every capability;
4. **Landlock** where the kernel has it: no file access at all, no TCP bind / connect, no signals
   or abstract unix sockets outside the worker;
5. **rlimits**: ``RLIMIT_NPROC`` 0 (no new process or thread), ``RLIMIT_FSIZE`` 0 (no byte written
   to any file), ``RLIMIT_CORE`` 0, ``RLIMIT_AS`` (memory) and a small ``RLIMIT_NOFILE``.

Layers 1, 2 and 4 depend on the kernel and are reported, not required; 3 (for root) and 5 are
required: the worker stops if they cannot be applied.
"""

from __future__ import annotations

import ctypes
import os
import resource
import signal

NOBODY = 65534
_CLONE_NEWNET, _CLONE_NEWUSER = 0x40000000, 0x10000000
_PR_SET_PDEATHSIG, _PR_SET_NO_NEW_PRIVS = 1, 38
_LANDLOCK_CREATE_RULESET, _LANDLOCK_RESTRICT_SELF = 444, 446  # the same numbers on every architecture
_CAPABILITY_VERSION_3 = 0x20080522

#: The bits of the layer mask a worker reports.
NETWORK_NAMESPACE, CHROOT, UNPRIVILEGED, LANDLOCK_FILES, LANDLOCK_NETWORK, LANDLOCK_SCOPE = (1 << i for i in range(6))
LAYER_NAMES = {
    NETWORK_NAMESPACE: "network namespace",
    CHROOT: "chroot into an empty folder",
    UNPRIVILEGED: "unprivileged user",
    LANDLOCK_FILES: "Landlock: no file access",
    LANDLOCK_NETWORK: "Landlock: no TCP bind / connect",
    LANDLOCK_SCOPE: "Landlock: no signals or abstract sockets outside",
}


class _RulesetAttr(ctypes.Structure):
    _fields_ = [("handled_access_fs", ctypes.c_uint64), ("handled_access_net", ctypes.c_uint64), ("scoped", ctypes.c_uint64)]


class _CapHeader(ctypes.Structure):
    _fields_ = [("version", ctypes.c_uint32), ("pid", ctypes.c_int)]


class _CapData(ctypes.Structure):
    _fields_ = [("effective", ctypes.c_uint32), ("permitted", ctypes.c_uint32), ("inheritable", ctypes.c_uint32)]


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
    libc = libc or ctypes.CDLL(None, use_errno=True)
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


def confine(folder: str, memory_bytes: int, skip: frozenset[str] = frozenset()) -> tuple[int, int]:
    """Confine the calling process (single-threaded, everything it needs already imported).

    :param folder: an empty folder the process cannot write: its new root.
    :param memory_bytes: the address-space limit (0: none).
    :param skip: optional layers to leave out, as on a kernel without them (for tests):
        ``"namespaces"`` (network namespace and chroot), ``"landlock"``.
    :return: the mask of applied layers and the kernel's Landlock ABI version.
    :raises OSError: when a required layer cannot be applied.
    """
    libc = ctypes.CDLL(None, use_errno=True)
    root = os.geteuid() == 0
    layers = 0
    # unshare(2) of a user namespace needs a single-threaded process: the worker starts no threads
    flags = _CLONE_NEWNET if root else _CLONE_NEWUSER | _CLONE_NEWNET
    if "namespaces" not in skip and libc.unshare(flags) == 0:
        layers |= NETWORK_NAMESPACE
    try:
        if "namespaces" in skip:
            raise PermissionError
        os.chroot(folder)
        os.chdir("/")
        layers |= CHROOT
    except OSError:
        os.chdir(folder)
    if root:
        _drop_root()
    elif layers & NETWORK_NAMESPACE:
        _drop_capabilities(libc)
    if os.geteuid() != 0 and os.getuid() != 0:
        layers |= UNPRIVILEGED
    else:
        raise OSError("the worker still runs as root")
    # set after the credentials change, which clears it: the worker dies with its parent
    libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    if libc.prctl(_PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0:
        raise OSError(ctypes.get_errno(), "PR_SET_NO_NEW_PRIVS failed")
    landlock_layers, abi = (0, landlock_abi(libc)) if "landlock" in skip else _landlock(libc)
    layers |= landlock_layers
    for limit, value in ((resource.RLIMIT_NPROC, 0), (resource.RLIMIT_FSIZE, 0), (resource.RLIMIT_CORE, 0),
                         (resource.RLIMIT_NOFILE, 16)):  # fmt: skip
        resource.setrlimit(limit, (value, value))
    if memory_bytes > 0:
        resource.setrlimit(resource.RLIMIT_AS, (memory_bytes, memory_bytes))
    return layers, abi
