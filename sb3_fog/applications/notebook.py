"""The shared set-up of the notebooks in ``notebooks/``: one call instead of a copied cell.

Every notebook starts with::

    from sb3_fog.applications.notebook import setup_notebook

    nb = setup_notebook()

:func:`setup_notebook` uses one torch thread, picks a headless MuJoCo GL backend, quiets warnings
that say nothing about the notebook, registers sb3_fog's env ids and reads the tiny-budget flag.
The :class:`Notebook` it returns has what the cells need::

    model.learn(nb.budget(full=48_000, tiny=3_200))  # the test suite runs the tiny budget
    nb.show(figure)                                  # a matplotlib Figure, inline as a PNG
    nb.show_gif("skill.gif")                         # an animation, inline

The test suite (``tests/test_notebooks.py``) runs every notebook with ``SB3_FOG_NOTEBOOK_TINY=1``
so that all of them finish in about two minutes; the outputs committed with the notebooks are those
of a normal run.
"""

from __future__ import annotations

import io
import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

#: The environment variable that asks for the tiny budget (``"1"``: tiny).
TINY_VARIABLE = "SB3_FOG_NOTEBOOK_TINY"

#: Warnings that say nothing about a notebook's cells, as ``(message regex, category)`` filters:
#: tqdm's "IProgress not found" (no ipywidgets: progress bars print as text, which is fine).
QUIET_WARNINGS: tuple[tuple[str, type[Warning]], ...] = (("IProgress not found", Warning),)

T = TypeVar("T")


def is_tiny() -> bool:
    """Whether ``SB3_FOG_NOTEBOOK_TINY`` asks for the tiny budget (set to ``1``)."""
    return os.environ.get(TINY_VARIABLE, "").strip() == "1"


@dataclass(frozen=True)
class Notebook:
    """What :func:`setup_notebook` hands the cells.

    :ivar tiny: the test suite's tiny budget is on (``SB3_FOG_NOTEBOOK_TINY=1``).
    :ivar gl_backend: MuJoCo's GL backend in effect (``MUJOCO_GL``; ``""``: MuJoCo's default), or
        ``None`` where none can render (the notebooks that render say so; the others run anyway).
    """

    tiny: bool
    gl_backend: str | None

    def budget(self, full: T, tiny: T) -> T:
        """``tiny`` under the test suite's tiny budget, else ``full`` (any value: steps, epochs, skills)."""
        return tiny if self.tiny else full

    @staticmethod
    def show(figure: Any, dpi: int = 80) -> Any:
        """A matplotlib figure as an inline PNG (sb3_fog draws off-screen, without pyplot)."""
        from IPython.display import Image

        buffer = io.BytesIO()
        figure.savefig(buffer, format="png", dpi=dpi)
        return Image(data=buffer.getvalue(), format="png")

    @staticmethod
    def show_gif(path_or_bytes: str | Path | bytes) -> Any:
        """A GIF (a file or its bytes, e.g. from :func:`sb3_fog.evaluation.video.record_skill_video`) inline.

        The bytes are embedded in the notebook: keep animations small (a few hundred kB).
        """
        from IPython.display import Image

        data = path_or_bytes if isinstance(path_or_bytes, bytes) else Path(path_or_bytes).read_bytes()
        return Image(data=data, format="gif")


def setup_notebook(threads: int = 1) -> Notebook:
    """Set a notebook up as all of ``notebooks/`` need, and return what its cells use.

    - ``torch.set_num_threads(threads)``: the small MLPs train much faster on one thread of a small
      CPU than on several;
    - MuJoCo's GL backend: ``MUJOCO_GL=egl`` on Linux without a display
      (:func:`sb3_fog.envs.rendering.configure_gl_backend`), before MuJoCo is first imported; a
      backend that cannot load is reported (``gl_backend=None``), not raised: only the cells that
      render need one;
    - warnings filters for :data:`QUIET_WARNINGS`;
    - the ``sb3_fog/`` env ids are registered (importing :mod:`sb3_fog` does it);
    - the tiny-budget flag, ``SB3_FOG_NOTEBOOK_TINY=1`` (:func:`is_tiny`).

    Example::

        >>> nb = setup_notebook()
        >>> nb.budget(full=48, tiny=8) == (8 if is_tiny() else 48)
        True

    :param threads: torch's intra-op threads.
    :return: the :class:`Notebook` (``tiny``, ``budget``, ``show``, ``show_gif``).
    """
    if threads < 1:
        raise ValueError(f"threads must be at least 1, got {threads}")
    for message, category in QUIET_WARNINGS:
        warnings.filterwarnings("ignore", message=message, category=category)
    import torch

    import sb3_fog  # noqa: F401  (registers the sb3_fog/ env ids)
    from sb3_fog.envs.rendering import RenderingBackendError, configure_gl_backend

    torch.set_num_threads(threads)
    gl_backend: str | None
    try:
        gl_backend = configure_gl_backend()
    except RenderingBackendError as error:
        first_line = str(error).splitlines()[0] if str(error) else type(error).__name__
        print(f"MuJoCo cannot render here ({first_line}); the cells that render frames will fail")
        gl_backend = None
    return Notebook(tiny=is_tiny(), gl_backend=gl_backend)
