"""sb3_fog.applications.notebook: the notebooks' shared set-up."""

import warnings

import numpy as np
import pytest
import torch

from sb3_fog.applications.notebook import TINY_VARIABLE, Notebook, is_tiny, setup_notebook


@pytest.fixture
def restore_threads():
    threads = torch.get_num_threads()
    with warnings.catch_warnings():  # setup_notebook adds warnings filters
        yield
    torch.set_num_threads(threads)


@pytest.mark.parametrize(("value", "tiny"), [("1", True), ("0", False), ("", False), (" 1 ", True)])
def test_is_tiny_reads_the_variable(monkeypatch, value, tiny):
    monkeypatch.setenv(TINY_VARIABLE, value)
    assert is_tiny() is tiny


def test_is_tiny_without_the_variable(monkeypatch):
    monkeypatch.delenv(TINY_VARIABLE, raising=False)
    assert is_tiny() is False


def test_budget_picks_by_the_flag():
    assert Notebook(tiny=True, gl_backend="egl").budget(full=48_000, tiny=1_600) == 1_600
    assert Notebook(tiny=False, gl_backend="egl").budget(full=48_000, tiny=1_600) == 48_000


def test_setup_notebook(monkeypatch, restore_threads):
    monkeypatch.setenv(TINY_VARIABLE, "1")
    monkeypatch.setenv("MUJOCO_GL", "egl")
    monkeypatch.setattr("sb3_fog.envs.rendering.backend_available", lambda backend: True)
    torch.set_num_threads(2)
    nb = setup_notebook()
    assert nb == Notebook(tiny=True, gl_backend="egl")
    assert torch.get_num_threads() == 1
    import gymnasium as gym

    assert "sb3_fog/HalfCheetah-v0" in gym.registry  # the env ids are registered


def test_setup_notebook_quiets_tqdm_without_ipywidgets(restore_threads):
    setup_notebook()
    with warnings.catch_warnings(record=True) as caught:
        warnings.warn("IProgress not found. Please update jupyter and ipywidgets.", UserWarning, stacklevel=1)
        warnings.warn("something else", UserWarning, stacklevel=1)
    assert [str(warning.message) for warning in caught] == ["something else"]


def test_setup_notebook_reports_a_backend_that_cannot_load(monkeypatch, capsys, restore_threads):
    monkeypatch.setenv("MUJOCO_GL", "no-such-backend")
    nb = setup_notebook()  # only the cells that render need a backend: no error here
    assert nb.gl_backend is None
    assert "MuJoCo cannot render here" in capsys.readouterr().out


def test_setup_notebook_checks_threads():
    with pytest.raises(ValueError, match="threads"):
        setup_notebook(threads=0)


def test_show_and_show_gif(tmp_path):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(2, 2))
    FigureCanvasAgg(figure)
    figure.add_subplot().plot([0, 1], [1, 0])
    image = Notebook.show(figure)
    assert image.format == "png" and image.data.startswith(b"\x89PNG")

    import imageio.v2 as imageio

    path = tmp_path / "frames.gif"
    frames = [np.full((8, 8, 3), value, dtype=np.uint8) for value in (0, 255)]
    imageio.mimsave(path, frames, format="GIF", duration=100)
    for source in (path, str(path), path.read_bytes()):
        gif = Notebook.show_gif(source)
        assert gif.format == "gif" and gif.data.startswith(b"GIF8")
