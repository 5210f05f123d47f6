"""Headless MuJoCo rendering: pick and check the GL backend, and render small frames fast.

MuJoCo reads ``MUJOCO_GL`` once, when ``mujoco`` is first imported, so the backend has to be chosen
before anything imports ``mujoco`` (Gymnasium's MuJoCo envs do). :func:`configure_gl_backend` does
that: it defaults to ``egl`` on a Linux machine without a display, checks that the backend's system
libraries are there, and raises :class:`RenderingBackendError` with the packages to install when they
are not. :func:`import_mujoco` configures, then imports. The pixel envs call it before they build
anything, so ``import sb3_fog`` never needs a GL library.

On a CPU, Mesa renders in software. MuJoCo's defaults (shadows, reflections, 4x multisampling, the
skybox, finely tessellated primitives) are slow in software; :func:`make_fast_renderer` turns
them down.

Example::

    >>> from sb3_fog.envs.rendering import CameraRenderer, import_mujoco
    >>> mujoco = import_mujoco()
    >>> model = mujoco.MjModel.from_xml_string(
    ...     '<mujoco><worldbody><geom type="sphere" size="1"/><camera name="c" pos="0 -5 0" xyaxes="1 0 0 0 0 1"/>'
    ...     '</worldbody></mujoco>')
    >>> data = mujoco.MjData(model)
    >>> mujoco.mj_forward(model, data)
    >>> with CameraRenderer(model, camera="c", width=64, height=64) as renderer:
    ...     frame = renderer.render(data)
    >>> frame.shape, frame.dtype.name, bool(frame.max() > frame.min())
    ((64, 64, 3), 'uint8', True)
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import importlib.util
import os
import sys
from collections.abc import Iterator
from functools import cache
from types import ModuleType, TracebackType
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np

if TYPE_CHECKING:  # mujoco is imported lazily (see the module docstring)
    import mujoco

#: The headless backends this module knows how to check, with the apt packages each needs.
INSTALL_HINTS: dict[str, str] = {
    "egl": "apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri",
    "osmesa": "apt-get install libosmesa6",
}
#: The shared libraries (as ``ctypes.util.find_library`` names them) that each backend loads; every
#: inner tuple is a set of alternatives of which one is enough.
_BACKEND_LIBRARIES: dict[str, tuple[tuple[str, ...], ...]] = {
    "egl": (("EGL",), ("OpenGL", "GL")),
    "osmesa": (("OSMesa",),),
}
#: Values of MUJOCO_GL that MuJoCo accepts on Linux (``""`` and the "enable" words mean GLFW).
_VALID_LINUX_VALUES = ("egl", "osmesa", "glfw", "glx", "enable", "enabled", "on", "true", "1")
_DISABLED_VALUES = ("disable", "disabled", "off", "false", "0")


class RenderingBackendError(RuntimeError):
    """The OpenGL backend that MuJoCo needs for offscreen rendering cannot start.

    The message says which backend was tried, why it failed, what to install and how to pick another
    one with ``MUJOCO_GL``.
    """


def _how_to_fix() -> str:
    lines = [f"  MUJOCO_GL={backend}: {hint}" for backend, hint in INSTALL_HINTS.items()]
    return (
        "Headless rendering needs one of these OpenGL backends (Debian/Ubuntu packages):\n"
        + "\n".join(lines)
        + "\nthen set MUJOCO_GL to it before mujoco is imported, e.g. `export MUJOCO_GL=egl` "
        "(or os.environ['MUJOCO_GL'] = 'egl' at the top of your script)."
    )


@cache
def _library_available(name: str) -> bool:
    """Whether the shared library ``lib<name>`` can be found or loaded."""
    if ctypes.util.find_library(name) is not None:
        return True
    # find_library relies on ldconfig, which misses libraries found only through LD_LIBRARY_PATH.
    for filename in (f"lib{name}.so", f"lib{name}.so.1", f"lib{name}.so.0"):
        try:
            ctypes.CDLL(filename)
            return True
        except OSError:
            continue
    return False


def backend_available(backend: str) -> bool:
    """Whether the system libraries of a headless backend (``"egl"`` or ``"osmesa"``) are installed.

    It only looks for the libraries; a driver that is present but broken shows when the first
    renderer is made (:func:`make_fast_renderer` raises :class:`RenderingBackendError` then).

    :param backend: ``"egl"`` or ``"osmesa"``.
    :return: ``True`` if every library the backend loads was found.
    """
    if backend not in _BACKEND_LIBRARIES:
        raise ValueError(f"unknown headless backend {backend!r}; expected one of {sorted(_BACKEND_LIBRARIES)}")
    return all(any(_library_available(name) for name in options) for options in _BACKEND_LIBRARIES[backend])


@cache
def load_triton_before_gl() -> None:
    """Import triton (if installed) before the first GL context; call before rendering starts.

    CUDA builds of torch import triton lazily, at the first optimizer step or compile. triton's bundled
    LLVM segfaults when it loads after Mesa's software renderer (llvmpipe, behind EGL and osmesa) is
    in the process; loaded first, both work. Where triton is not installed this does nothing. Cached:
    only the first call looks.
    """
    if importlib.util.find_spec("triton") is not None:
        import triton  # noqa: F401


class TritonBeforeRendering:
    """Mixin for a Gymnasium MuJoCo env: :func:`load_triton_before_gl` before its first ``render()``,
    whose GL context Gymnasium's own renderer opens. Without it, ``gym.make(id, render_mode="rgb_array")``,
    a render, and then a model's first Adam step (torch imports triton there) crash the process."""

    def render(self) -> Any:
        load_triton_before_gl()
        return super().render()  # type: ignore[misc]


def _has_display() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def configure_gl_backend(default: str = "egl") -> str:
    """Choose MuJoCo's GL backend (``MUJOCO_GL``) and check that it can load.

    When ``MUJOCO_GL`` is unset on Linux without a display, it is set to ``default``. A headless
    backend (``egl``, ``osmesa``) is checked for its system libraries. Call it before ``mujoco`` is
    imported: MuJoCo reads ``MUJOCO_GL`` only then.

    Example::

        >>> configure_gl_backend() in ("egl", "osmesa", "glfw", "glx", "")
        True

    :param default: the headless backend to use when ``MUJOCO_GL`` is unset and there is no display.
    :return: the backend in effect, lower case (``""`` means MuJoCo's default, GLFW).
    :raises RenderingBackendError: when ``MUJOCO_GL`` names an unknown value or a backend whose
        libraries are missing.
    """
    if default not in INSTALL_HINTS:
        raise ValueError(f"default must be one of {sorted(INSTALL_HINTS)}, got {default!r}")
    value = os.environ.get("MUJOCO_GL", "").strip().lower()
    if not value and sys.platform.startswith("linux") and not _has_display() and "mujoco" not in sys.modules:
        # Without a display GLFW cannot open a window, so MuJoCo's default would fail at the first frame.
        os.environ["MUJOCO_GL"] = value = default
    if sys.platform.startswith("linux") and value and value not in _VALID_LINUX_VALUES + _DISABLED_VALUES:
        raise RenderingBackendError(f"MUJOCO_GL={value!r} is not a MuJoCo GL backend.\n{_how_to_fix()}")
    if value in INSTALL_HINTS and not backend_available(value):
        raise RenderingBackendError(
            f"MUJOCO_GL={value!r}, but the {value} libraries are not installed "
            f"(install them with `{INSTALL_HINTS[value]}`).\n{_how_to_fix()}"
        )
    return value


def import_mujoco() -> ModuleType:
    """Configure the GL backend (:func:`configure_gl_backend`), then import and return ``mujoco``.

    :raises RenderingBackendError: when the backend is unusable, including when importing ``mujoco``
        itself fails in its GL setup (PyOpenGL raises there when a backend's library is missing).
    """
    configure_gl_backend()
    try:
        import mujoco
    except ImportError as error:
        if error.name == "mujoco":  # mujoco itself is not installed: not a rendering problem
            raise
        backend_error = error
    except Exception as error:  # PyOpenGL fails with AttributeError or OSError when it finds no GL library
        backend_error = error
    else:
        return mujoco
    raise RenderingBackendError(
        f"importing mujoco failed while setting up MUJOCO_GL={os.environ.get('MUJOCO_GL', '')!r}: "
        f"{type(backend_error).__name__}: {backend_error}\n{_how_to_fix()}"
    ) from backend_error


def backend_failure(error: BaseException, doing: str) -> RenderingBackendError:
    """A :class:`RenderingBackendError` for a GL error met while ``doing`` something (e.g. rendering an env).

    :param error: what MuJoCo or PyOpenGL raised (FatalError, NullFunctionError, AttributeError, ...).
    :param doing: what failed, for the message ("rendering sb3_fog/HalfCheetah-v0").
    """
    requested = os.environ.get("MUJOCO_GL", "")
    return RenderingBackendError(
        f"{doing} failed with MUJOCO_GL={requested!r}: {type(error).__name__}: {error}\n{_how_to_fix()}"
    )


def make_env(env_id: Any, **kwargs: Any) -> Any:
    """``gym.make(env_id, **kwargs)``, where a MuJoCo import that fails on ``MUJOCO_GL`` raises
    :class:`RenderingBackendError` (naming the backend and the fix) instead of MuJoCo's own error.

    MuJoCo checks ``MUJOCO_GL`` when it is imported, which a MuJoCo env's ``gym.make`` does first:
    a bogus value stops even an env that never renders.

    :param env_id: a registered id or ``EnvSpec``.
    :param kwargs: ``gym.make`` arguments.
    """
    with gl_errors_as_backend_errors():
        return gym.make(env_id, **kwargs)


@contextlib.contextmanager
def gl_errors_as_backend_errors() -> Iterator[None]:
    """Re-raise a failure of MuJoCo's import inside the block (``MUJOCO_GL`` bogus, its libraries
    missing) as :class:`RenderingBackendError`; any other error passes unchanged."""
    try:
        yield
    except Exception as error:
        if "mujoco" in sys.modules or not _raised_in_mujoco(error):
            raise  # mujoco imported fine, or the failure is not its import: not the GL set-up
        try:
            import_mujoco()
        except RenderingBackendError as backend_error:
            raise backend_error from error
        except ImportError:  # mujoco is not installed: the block's own error says more
            pass
        raise


def _raised_in_mujoco(error: BaseException) -> bool:
    """Whether ``error`` (or an error it was raised from) came out of a mujoco module's code."""
    seen: set[int] = set()
    current: BaseException | None = error
    while current is not None and id(current) not in seen:
        seen.add(id(current))
        trace = current.__traceback__
        while trace is not None:
            if "mujoco" in trace.tb_frame.f_code.co_filename:
                return True
            trace = trace.tb_next
        current = current.__cause__ or current.__context__
    return False


def _context_module_of(value: str) -> str:
    """The mujoco GL context module that a MUJOCO_GL value selects on Linux (GLFW unless egl/osmesa)."""
    return value if value in ("egl", "osmesa") else "glfw"


def _loaded_backend(mujoco_module: ModuleType) -> str:
    """The GL backend that the imported mujoco uses (``MUJOCO_GL`` may have changed since the import)."""
    module = getattr(getattr(mujoco_module, "GLContext", None), "__module__", "") or ""
    name = module.rsplit(".", 1)[-1]
    return name if name in ("egl", "osmesa", "glfw", "cgl") else "none"


#: The scene flags that cost most in software rendering and add nothing at 64x64.
_SLOW_SCENE_FLAGS = ("mjRND_SHADOW", "mjRND_REFLECTION", "mjRND_SKYBOX")
#: Tessellation of the built-in primitives with ``coarse_primitives`` (MuJoCo's defaults: 28 and 16).
_COARSE_SLICES, _COARSE_STACKS = 10, 6


def make_fast_renderer(
    model: mujoco.MjModel, width: int = 64, height: int = 64, coarse_primitives: bool = True
) -> mujoco.Renderer:
    """A ``mujoco.Renderer`` set up for small frames on a CPU: no shadows, reflections, skybox or
    multisampling, and (by default) coarser spheres, capsules and cylinders.

    It sets ``model.vis.quality.offsamples = 0`` (the multisampling of the offscreen buffer) and, with
    ``coarse_primitives``, draws the built-in primitives with at most 10 slices and 6 stacks instead of
    MuJoCo's 28 x 16: at 64x64 that changes a pixel by a fraction of a grey level on average, and the
    humanoid renders about three times faster in software. The renderer reads these model settings when
    it is made. The model's offscreen buffer is grown if it is smaller than the frame.

    Example::

        >>> mujoco = import_mujoco()
        >>> model = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom size='1'/></worldbody></mujoco>")
        >>> renderer = make_fast_renderer(model)
        >>> int(renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW]), model.vis.quality.offsamples
        (0, 0)
        >>> model.vis.quality.numslices, model.vis.quality.numstacks
        (10, 6)
        >>> renderer.close()

    :param model: the compiled model; its visual settings are changed in place.
    :param width: frame width in pixels.
    :param height: frame height in pixels.
    :param coarse_primitives: tessellate spheres, capsules and cylinders coarsely (see above).
    :return: the renderer; close it (``renderer.close()``) to free its GL context.
    :raises RenderingBackendError: when the GL context cannot be created.
    """
    load_triton_before_gl()
    if width <= 0 or height <= 0:
        raise ValueError(f"frame size must be positive, got width={width}, height={height}")
    mujoco_module = import_mujoco()
    model.vis.quality.offsamples = 0
    if coarse_primitives:
        model.vis.quality.numslices = min(model.vis.quality.numslices, _COARSE_SLICES)
        model.vis.quality.numstacks = min(model.vis.quality.numstacks, _COARSE_STACKS)
    model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
    model.vis.global_.offheight = max(model.vis.global_.offheight, height)
    try:
        renderer = mujoco_module.Renderer(model, height=height, width=width)
    except Exception as error:  # FatalError, ImportError or RuntimeError, depending on the backend
        requested = os.environ.get("MUJOCO_GL", "").strip().lower()
        loaded = _loaded_backend(mujoco_module)
        mismatch = (
            f" mujoco picked the {loaded!r} backend when it was imported (it reads MUJOCO_GL only then):"
            " set MUJOCO_GL before anything imports mujoco (gymnasium's MuJoCo envs do)."
            if loaded != "none" and _context_module_of(requested) != loaded
            else ""
        )
        raise RenderingBackendError(
            f"could not create an OpenGL context for MuJoCo (MUJOCO_GL={requested!r}): "
            f"{type(error).__name__}: {error}.{mismatch}\n{_how_to_fix()}"
        ) from error
    for flag in _SLOW_SCENE_FLAGS:
        renderer.scene.flags[getattr(mujoco_module.mjtRndFlag, flag)] = 0
    return renderer


class CameraRenderer:
    """Renders RGB frames of one model from one camera with :func:`make_fast_renderer`.

    :param model: the compiled model (its visual settings are changed, see :func:`make_fast_renderer`).
    :param camera: the name or id of one of the model's cameras, or a ``mujoco.MjvCamera`` of its own
        (e.g. a free camera; used as it is).
    :param width: frame width in pixels.
    :param height: frame height in pixels.
    :param coarse_primitives: see :func:`make_fast_renderer`.
    :raises ValueError: when the model has no such camera.
    :raises RenderingBackendError: when the GL context cannot be created.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        camera: str | int | mujoco.MjvCamera,
        width: int = 64,
        height: int = 64,
        coarse_primitives: bool = True,
    ) -> None:
        mujoco_module = import_mujoco()
        self.width, self.height = int(width), int(height)
        if isinstance(camera, mujoco_module.MjvCamera):
            self._camera = camera
        else:
            camera_id = (
                mujoco_module.mj_name2id(model, mujoco_module.mjtObj.mjOBJ_CAMERA, camera)
                if isinstance(camera, str)
                else int(camera)
            )
            if not 0 <= camera_id < model.ncam:
                cameras = [model.camera(i).name for i in range(model.ncam)]
                raise ValueError(f"the model has no camera {camera!r}; its cameras are {cameras}")
            # One MjvCamera made up front, so that each frame skips the name lookup of update_scene.
            self._camera = mujoco_module.MjvCamera()
            self._camera.type = mujoco_module.mjtCamera.mjCAMERA_FIXED
            self._camera.fixedcamid = camera_id
        self._renderer: mujoco.Renderer | None = make_fast_renderer(
            model, width=self.width, height=self.height, coarse_primitives=coarse_primitives
        )

    def render(self, data: mujoco.MjData, out: np.ndarray | None = None) -> np.ndarray:
        """Render the current state of ``data`` (its kinematics must be up to date).

        :param data: the simulation state.
        :param out: an optional ``(height, width, 3)`` uint8 array to write the frame into.
        :return: the frame, ``(height, width, 3)`` uint8 (``out`` when given).
        """
        if self._renderer is None:
            raise RuntimeError("render() called after close()")
        self._renderer.update_scene(data, camera=self._camera)
        return self._renderer.render(out=out)

    def close(self) -> None:
        """Free the GL context (idempotent)."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __enter__(self) -> CameraRenderer:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, traceback: TracebackType | None
    ) -> None:
        self.close()


__all__ = [
    "INSTALL_HINTS",
    "CameraRenderer",
    "RenderingBackendError",
    "backend_available",
    "backend_failure",
    "configure_gl_backend",
    "import_mujoco",
    "make_env",
    "make_fast_renderer",
]
