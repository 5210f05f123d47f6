"""Scores computed by a Python function of the raw state (the paper's state-based tasks)."""

from __future__ import annotations

import copy
import pickle
from collections.abc import Callable
from typing import Any

import cloudpickle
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

    A StateScore pickles whatever its function is: a module-level function goes by name, a lambda or a
    closure by value (with cloudpickle), so the score crosses to and from subprocess envs
    (``SubprocVecEnv``'s ``get_attr``, ``env.spec``) with plain pickle on the other side.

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

    def __getstate__(self) -> dict[str, Any]:
        # Plain pickle (what SubprocVecEnv's answers to get_attr use) refuses lambdas and closures:
        # the function travels as cloudpickle's bytes, which plain pickle carries.
        return {**self.__dict__, "fn": cloudpickle.dumps(self.fn)}

    def __setstate__(self, state: dict[str, Any]) -> None:
        fn = state["fn"]  # a score pickled by an older sb3_fog holds the function itself
        self.__dict__.update(state, fn=pickle.loads(fn) if isinstance(fn, bytes) else fn)

    def __copy__(self) -> StateScore:
        clone = object.__new__(type(self))
        clone.__dict__.update(self.__dict__)
        return clone

    def __deepcopy__(self, memo: dict[int, Any]) -> StateScore:
        # Not through __getstate__: copy.deepcopy keeps a function itself, as it did before.
        clone = object.__new__(type(self))
        memo[id(self)] = clone
        clone.__dict__.update(copy.deepcopy(self.__dict__, memo))
        return clone
