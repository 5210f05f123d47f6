"""The errors a command line reports as one line on stderr with a non-zero exit, not as a traceback.

They are the errors a user acts on: a score that misbehaves (:class:`~sb3_fog.scores.ScoreError`),
a score file that fails its checks (``ScoreRejected``), CLIP weights that cannot be loaded, an env
that cannot render, a GL backend that cannot start, or a feature whose extra is not installed
(:class:`~sb3_fog.extras.MissingExtra`). Every ``main`` of sb3_fog wraps its work in
:func:`reported_errors`.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager

#: Exit status of a run that failed on such an error (argparse uses 2 for bad arguments).
EXIT_FAILED = 1


def runtime_errors() -> tuple[type[BaseException], ...]:
    """The error classes :func:`reported_errors` turns into one line (imported when one is raised)."""
    from sb3_fog.envs.rendering import RenderingBackendError
    from sb3_fog.evaluation.video import RenderingUnavailable
    from sb3_fog.extras import MissingExtra
    from sb3_fog.scores.base import ScoreError
    from sb3_fog.scores.clip import CLIPWeightsError

    errors: tuple[type[BaseException], ...] = (
        ScoreError,
        CLIPWeightsError,
        RenderingUnavailable,
        RenderingBackendError,
        MissingExtra,
    )
    try:
        from sb3_fog.llm.score_files import ScoreRejected
    except ImportError:  # the LLM package's own dependencies are missing: it raised nothing then
        return errors
    return (*errors, ScoreRejected)


def one_line(error: BaseException) -> str:
    """``error`` as one line: its class and message, lines joined (a rejected score: its reasons, not its code)."""
    reasons = getattr(error, "reasons", None)
    if isinstance(reasons, list) and reasons:
        text = "the score function was rejected: " + "; ".join(map(str, reasons))
    else:
        text = " ".join(line.strip() for line in str(error).splitlines() if line.strip())
    return f"{type(error).__name__}: {text}"


@contextmanager
def reported_errors(prog: str) -> Iterator[None]:
    """Inside the block, an error of :func:`runtime_errors` prints ``prog: error: ...`` and exits with 1.

    Example::

        with reported_errors("sb3-fog judge"):
            export_questionnaire(...)

    :param prog: the command's name, the start of the line.
    :raises SystemExit: with :data:`EXIT_FAILED`, after printing the line.
    """
    try:
        yield
    except Exception as error:
        if not isinstance(error, runtime_errors()):
            raise
        print(f"{prog}: error: {one_line(error)}", file=sys.stderr)
        raise SystemExit(EXIT_FAILED) from None
