"""Noise on a score: the paper's robustness ablation (flip the score with probability b)."""

from __future__ import annotations

import copy

import numpy as np

from sb3_fog.envs.coordinates import StateCoordinates
from sb3_fog.scores.base import Score, checked_scores


class NoisyScore(Score):
    """Flips another score's output with probability ``flip_probability`` (paper: b = 0.1, 0.3, 0.5).

    A flip maps the binary values onto each other, ``1 <-> alpha``, as ``(1 + alpha) - f``; for a
    non-binary score in [alpha, 1] the same map mirrors it (with ``alpha = 0``: ``f -> 1 - f``).

    Example::

        >>> from sb3_fog.scores import StateScore
        >>> noisy = NoisyScore(StateScore(lambda s: True, alpha=0.0), flip_probability=1.0, seed=0)
        >>> noisy(np.zeros((3, 1))).tolist()
        [0.0, 0.0, 0.0]

    :param score: the score to corrupt.
    :param flip_probability: b, the chance that each output is flipped.
    :param alpha: the low value of the binary score; by default ``score.alpha`` (0 if it has none).
    :param seed: seed of the flips.
    """

    def __init__(self, score: Score, flip_probability: float, alpha: float | None = None, seed: int | None = None) -> None:
        if not 0.0 <= flip_probability <= 1.0:
            raise ValueError(f"flip_probability must be in [0, 1], got {flip_probability}")
        self.score = score
        self.flip_probability = float(flip_probability)
        self.alpha = float(getattr(score, "alpha", 0.0) if alpha is None else alpha)
        self.name = f"noisy({score.name}, b={flip_probability:g})"
        self._rng = np.random.default_rng(seed)

    def score_batch(self, states: np.ndarray) -> np.ndarray:
        values = checked_scores(self.score, states)
        flips = self._rng.random(len(values)) < self.flip_probability
        return np.where(flips, (1.0 + self.alpha) - values, values)

    def for_coordinates(self, coordinates: StateCoordinates) -> NoisyScore:
        """This noise on the wrapped score as it reads ``coordinates`` (a ready score adapts or refuses)."""
        adapt = getattr(self.score, "for_coordinates", None)
        inner = self.score if adapt is None else adapt(coordinates)
        if inner is self.score:
            return self
        noisy = copy.copy(self)  # the same flips: the generator is shared
        noisy.score = inner
        return noisy
