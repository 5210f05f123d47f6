"""The score protocol: states (or frames) in, desirability in [0, 1] out (paper section 3.1).

FoG multiplies METRA's reward by ``f(s')`` (paper eq. 6). Anything that maps a batch of reached
states to a batch of floats in [0, 1] can be a score. :func:`checked_scores` is the one place that
calls a score during training: it turns every way a score can misbehave (raise, NaN, values out of
range, wrong shape) into a :class:`ScoreError` that names the score and shows the offending state,
so a bad LLM-written function stops a run at once instead of silently corrupting the reward.
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np


class ScoreError(RuntimeError):
    """A score returned something that is not a desirability in [0, 1], or raised."""


class Score(ABC):
    """Maps a batch of states of shape ``(B, *state_shape)`` to scores of shape ``(B,)`` in [0, 1].

    Subclasses implement :meth:`score_batch`; :attr:`name` appears in error messages and logs.
    """

    name: str = "score"
    #: A call costs far more than a state (e.g. a round trip to a worker process): the experiment
    #: CLI then scores the states of all its envs in one batch (``VecStateScoring``) by itself.
    prefers_batches: bool = False

    @abstractmethod
    def score_batch(self, states: np.ndarray) -> np.ndarray:
        """Score a batch of raw states."""

    def __call__(self, states: np.ndarray) -> np.ndarray:
        return checked_scores(self, states)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r})"


def _show(state: np.ndarray) -> str:
    return np.array2string(np.asarray(state), precision=4, separator=", ", max_line_width=120)


def checked_scores(score: Score, states: np.ndarray) -> np.ndarray:
    """Call ``score`` on a batch and validate the result.

    :param score: the score to call.
    :param states: raw states, shape ``(B, *state_shape)``.
    :return: float32 scores of shape ``(B,)``, each in [0, 1].
    :raises ScoreError: if the score raises, or returns NaN, values outside [0, 1] or a wrong shape.
    """
    states = np.asarray(states)
    batch = states.shape[0]
    try:
        raw = score.score_batch(states)
    except ScoreError:
        raise
    except Exception as error:  # a user's function can raise anything: report which state broke it
        raise ScoreError(
            f"score {score.name!r} raised {type(error).__name__}: {error}; "
            f"on the batch of {batch} states starting with state {_show(states[0])}"
        ) from error
    try:
        values = np.asarray(raw, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise ScoreError(
            f"score {score.name!r} returned {type(raw).__name__} {raw!r}, which is not a number per state"
        ) from error
    if values.shape != (batch,):
        raise ScoreError(
            f"score {score.name!r} returned shape {values.shape} for {batch} states; expected ({batch},)"
            f"\nfirst state: {_show(states[0])}"
        )
    bad = ~np.isfinite(values) | (values < 0.0) | (values > 1.0)
    if bad.any():
        index = int(np.flatnonzero(bad)[0])
        raise ScoreError(
            f"score {score.name!r} returned {float(values[index])!r} for state {_show(states[index])}; "
            "scores must be finite and in [0, 1]"
        )
    return values.astype(np.float32)
