"""Headless rendering: the fast renderer's settings, backend selection and the errors when GL is missing."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before anything imports mujoco: MuJoCo reads it only then

import subprocess  # noqa: E402
import sys  # noqa: E402
import textwrap  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402
import torch as th  # noqa: E402

from sb3_fog.envs import rendering  # noqa: E402
from sb3_fog.envs.rendering import (  # noqa: E402
    CameraRenderer,
    RenderingBackendError,
    backend_available,
    configure_gl_backend,
    import_mujoco,
    make_fast_renderer,
)

th.set_num_threads(1)

HAS_EGL = backend_available("egl")
HAS_OSMESA = backend_available("osmesa")
needs_gl = pytest.mark.skipif(
    os.environ["MUJOCO_GL"] in ("egl", "osmesa") and not backend_available(os.environ["MUJOCO_GL"]),
    reason=f"MUJOCO_GL={os.environ['MUJOCO_GL']} but its libraries are not installed",
)

SCENE = """
<mujoco>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1"/>
    <geom type="plane" size="5 5 1" rgba="0.2 0.6 0.3 1"/>
    <geom type="sphere" size="0.5" pos="0 0 0.5" rgba="0.9 0.2 0.2 1"/>
    <camera name="front" pos="0 -4 1.5" xyaxes="1 0 0 0 0.2425 0.9701"/>  <!-- looks at the sphere -->
  </worldbody>
</mujoco>
"""


def run_python(code: str, env_updates: dict[str, str | None]) -> subprocess.CompletedProcess:
    """Run ``code`` in a fresh interpreter (MuJoCo picks its GL backend once per process), with the
    test scene's XML as ``sys.argv[1]``."""
    env = dict(os.environ)
    for key, value in env_updates.items():
        if value is None:
            env.pop(key, None)
        else:
            env[key] = value
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code), SCENE], env=env, capture_output=True, text=True, timeout=120
    )


@pytest.fixture
def scene():
    mujoco = import_mujoco()
    model = mujoco.MjModel.from_xml_string(SCENE)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return mujoco, model, data


@needs_gl
def test_fast_renderer_turns_off_the_slow_features(scene):
    mujoco, model, _ = scene
    model.vis.quality.offsamples = 4
    renderer = make_fast_renderer(model, width=64, height=64)
    assert model.vis.quality.offsamples == 0
    for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION, mujoco.mjtRndFlag.mjRND_SKYBOX):
        assert renderer.scene.flags[flag] == 0
    assert (renderer.height, renderer.width) == (64, 64)
    assert (model.vis.quality.numslices, model.vis.quality.numstacks) == (10, 6)
    renderer.close()
    fine_model = mujoco.MjModel.from_xml_string(SCENE)
    default_quality = (fine_model.vis.quality.numslices, fine_model.vis.quality.numstacks)
    make_fast_renderer(fine_model, coarse_primitives=False).close()
    assert (fine_model.vis.quality.numslices, fine_model.vis.quality.numstacks) == default_quality


@needs_gl
def test_camera_renderer_renders_the_scene(scene):
    _, model, data = scene
    renderer = CameraRenderer(model, camera="front", width=48, height=32)
    frame = renderer.render(data)
    assert frame.shape == (32, 48, 3) and frame.dtype == np.uint8 and frame.std() > 10
    out = np.zeros_like(frame)
    assert renderer.render(data, out=out) is out and np.array_equal(out, frame)  # deterministic
    centre = frame[12:20, 20:28].reshape(-1, 3).mean(axis=0)
    assert centre[0] > centre[1]  # the red sphere sits in the middle of the view
    renderer.close()
    renderer.close()  # idempotent
    with pytest.raises(RuntimeError, match="after close"):
        renderer.render(data)


@needs_gl
def test_camera_renderer_names_the_cameras_it_has(scene):
    _, model, _ = scene
    with pytest.raises(ValueError, match=r"no camera 'side'.*\['front'\]"):
        CameraRenderer(model, camera="side")


def test_frame_size_must_be_positive(scene):
    _, model, _ = scene
    with pytest.raises(ValueError, match="positive"):
        make_fast_renderer(model, width=0)


def test_unknown_mujoco_gl_value_is_a_clear_error(monkeypatch):
    monkeypatch.setenv("MUJOCO_GL", "vulkan")
    with pytest.raises(RenderingBackendError, match="'vulkan' is not a MuJoCo GL backend") as error:
        configure_gl_backend()
    assert "MUJOCO_GL=egl" in str(error.value)


@pytest.mark.parametrize(
    ("backend", "packages"),
    [("egl", "apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri"), ("osmesa", "apt-get install libosmesa6")],
)
def test_missing_libraries_say_what_to_install(monkeypatch, backend, packages):
    monkeypatch.setenv("MUJOCO_GL", backend)
    monkeypatch.setattr(rendering, "_library_available", lambda name: False)
    assert not backend_available(backend)
    with pytest.raises(RenderingBackendError) as error:
        configure_gl_backend()
    message = str(error.value)
    assert packages in message and f"MUJOCO_GL={backend!r}" in message and "export MUJOCO_GL=egl" in message


def test_backend_and_default_names_are_checked():
    with pytest.raises(ValueError, match="unknown headless backend"):
        backend_available("metal")
    with pytest.raises(ValueError, match="default"):
        configure_gl_backend(default="glfw")


@pytest.mark.skipif(HAS_OSMESA, reason="libosmesa6 is installed here, so osmesa is not a missing backend")
def test_missing_osmesa_fails_clearly_when_an_env_is_made():
    result = run_python(
        """
        import gymnasium as gym
        from sb3_fog.envs.pixel import register_pixel_envs
        register_pixel_envs()
        gym.make("sb3_fog/PixelCheetah-v0")
        """,
        {"MUJOCO_GL": "osmesa"},
    )
    assert result.returncode != 0
    assert "RenderingBackendError" in result.stderr, result.stderr[-2000:]
    assert "apt-get install libosmesa6" in result.stderr and "MUJOCO_GL" in result.stderr


@pytest.mark.skipif(not HAS_EGL, reason="the EGL libraries are not installed")
def test_egl_is_the_default_without_a_display():
    result = run_python(
        """
        import os
        import sys
        from sb3_fog.envs.rendering import CameraRenderer, import_mujoco
        mujoco = import_mujoco()
        model = mujoco.MjModel.from_xml_string(sys.argv[1])
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        frame = CameraRenderer(model, "front").render(data)
        print(os.environ["MUJOCO_GL"], frame.shape, frame.std() > 10)
        """,
        {"MUJOCO_GL": None, "DISPLAY": None, "WAYLAND_DISPLAY": None, "PYOPENGL_PLATFORM": None},
    )
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout.split("\n")[-2] == "egl (64, 64, 3) True"


def test_backend_chosen_after_mujoco_was_imported_is_explained():
    # mujoco imported without MUJOCO_GL and without a display picks GLFW, which cannot start here;
    # setting MUJOCO_GL afterwards has no effect, and the error must say so.
    result = run_python(
        """
        import os
        import sys
        import mujoco
        os.environ["MUJOCO_GL"] = "egl"
        from sb3_fog.envs.rendering import make_fast_renderer
        make_fast_renderer(mujoco.MjModel.from_xml_string(sys.argv[1]))
        """,
        {"MUJOCO_GL": None, "DISPLAY": None, "WAYLAND_DISPLAY": None, "PYOPENGL_PLATFORM": None},
    )
    assert result.returncode != 0
    assert "RenderingBackendError" in result.stderr, result.stderr[-2000:]
    assert "before anything imports mujoco" in result.stderr and "'glfw'" in result.stderr


@pytest.mark.skipif(not HAS_OSMESA, reason="libosmesa6 is not installed (apt-get install libosmesa6)")
def test_osmesa_renders():
    result = run_python(
        """
        import sys
        from sb3_fog.envs.rendering import CameraRenderer, import_mujoco
        mujoco = import_mujoco()
        model = mujoco.MjModel.from_xml_string(sys.argv[1])
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        print(CameraRenderer(model, "front").render(data).std() > 10)
        """,
        {"MUJOCO_GL": "osmesa", "PYOPENGL_PLATFORM": None},
    )
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout.split("\n")[-2] == "True"


def test_an_env_that_cannot_render_says_so_even_without_a_gl_backend(monkeypatch):
    # The point env has no rgb_array mode: that is what a caller must hear (RenderingUnavailable, which the
    # evaluation callback and `sb3-fog eval` skip), not the missing GL libraries it would never use.
    from sb3_fog.evaluation.video import RenderingUnavailable, make_render_env

    monkeypatch.setattr(rendering, "backend_available", lambda backend: False)
    with pytest.raises(RenderingUnavailable, match="PointNav"):
        make_render_env("sb3_fog/PointNav-v0")
