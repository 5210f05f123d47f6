"""Scores computed by a Python function of the raw state (the paper's state-based tasks)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from sb3_fog.scores.base import Score, ScoreError


class StateScore(Score):
    """Score a raw state with a Python function, the paper's LLM-written ``f(s)``.

    The function returns, per state, either a *flag* (``bool`` or the integers 0 / 1: desirable or
    not) or a *float* in [0, 1]. Flags become the paper's binary score: 1 when desirable, ``alpha``
    otherwise (``alpha = 0`` forbids the undesirable states, ``alpha = 1`` is plain METRA). Floats are
    used as they are.

    Example::

        >>> score = StateScore(lambda s: s[1] > 0.0, alpha=0.1, name="north")
        >>> score(np.array([[0.0, 2.0], [0.0, -2.0]])).tolist()
        [1.0, 0.10000000149011612]

    :param fn: the function of one raw state (or of a batch, with ``batched=True``).
    :param alpha: the score of an undesirable state, in [0, 1].
    :param batched: ``fn`` takes the whole batch ``(B, state_dim)`` and returns ``(B,)`` values.
    :param name: shown in errors and logs; defaults to the function's name.
    """

    def __init__(
        self,
        fn: Callable[[np.ndarray], Any],
        alpha: float = 0.0,
        batched: bool = False,
        name: str | None = None,
    ) -> None:
        if not callable(fn):
            raise TypeError(f"StateScore needs a callable, got {type(fn).__name__}")
        if not (isinstance(alpha, (int, float)) and 0.0 <= float(alpha) <= 1.0):
            raise ValueError(f"alpha must be a number in [0, 1], got {alpha!r}")
        self.fn = fn
        self.alpha = float(alpha)
        self.batched = batched
        self.name = name or getattr(fn, "__name__", type(fn).__name__)

    def _to_score(self, value: Any) -> Any:
        if isinstance(value, (bool, np.bool_)) or (isinstance(value, (int, np.integer)) and value in (0, 1)):
            return 1.0 if value else self.alpha
        return value

    def score_batch(self, states: np.ndarray) -> np.ndarray:
        if self.batched:
            raw = np.asarray(self.fn(states))
            if raw.dtype == np.bool_ or np.issubdtype(raw.dtype, np.integer):
                if not np.isin(raw, (0, 1)).all():
                    raise ScoreError(f"score {self.name!r} returned integers other than 0 / 1: {raw}")
                return np.where(raw.astype(bool), 1.0, self.alpha)
            return raw
        return np.array([self._to_score(self.fn(state)) for state in states], dtype=object)
