"""Does a score see what you mean? Check it on episodes and labelled states before a long run.

The paper's Figure "scores on pre-collected episodes" plots the score of every frame of episodes
that follow the intention ("aligned") and of episodes that break it ("not aligned"): the two should
separate, even if single frames are noisy. :func:`score_episodes` and :func:`plot_episode_scores`
draw that figure for any :class:`~sb3_fog.scores.Score`; :func:`score_accuracy` measures a score
against states you labelled.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from sb3_fog.scores.base import Score, checked_scores


def score_episodes(score: Score, episodes: Sequence[np.ndarray], batch_size: int = 256) -> list[np.ndarray]:
    """The score of every state of every episode (each episode an array ``(T, *state_shape)``)."""
    results = []
    for episode in episodes:
        episode = np.asarray(episode)
        parts = [checked_scores(score, episode[i : i + batch_size]) for i in range(0, len(episode), batch_size)]
        results.append(np.concatenate(parts) if parts else np.zeros(0, dtype=np.float32))
    return results


def plot_episode_scores(
    scores: Mapping[str, Sequence[np.ndarray]],
    path: str | None = None,
    title: str | None = None,
    smooth: int = 1,
):
    """Plot score over time per group of episodes, e.g. ``{"aligned": [...], "not aligned": [...]}``.

    Each episode is a thin line; the group's mean over episodes a thick one. ``smooth > 1`` adds a
    moving average of that many steps to the mean. Returns the matplotlib figure (saved to ``path``).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axis = plt.subplots(figsize=(6, 3.5))
    for colour, (label, episodes) in zip(plt.cm.tab10.colors, scores.items()):
        for episode in episodes:
            axis.plot(episode, color=colour, alpha=0.25, lw=0.8)
        length = min(len(e) for e in episodes)
        mean = np.mean([e[:length] for e in episodes], axis=0)
        if smooth > 1 and length >= smooth:
            mean = np.convolve(mean, np.ones(smooth) / smooth, mode="valid")
        axis.plot(mean, color=colour, lw=2.5, label=f"{label} (mean of {len(episodes)})")
    axis.set_xlabel("step")
    axis.set_ylabel("score f(s)")
    axis.set_ylim(-0.05, 1.05)
    axis.legend(loc="best")
    if title:
        axis.set_title(title)
    figure.tight_layout()
    if path:
        figure.savefig(path, dpi=100)
    return figure


@dataclass
class ScoreAccuracy:
    """How a score agrees with labels (True = desirable)."""

    accuracy: float  #: share of states where (score > threshold) equals the label
    true_positive_rate: float  #: desirable states scored desirable
    true_negative_rate: float  #: undesirable states scored undesirable
    n_states: int
    mean_score_desirable: float
    mean_score_undesirable: float


def score_accuracy(score: Score, states: np.ndarray, labels: np.ndarray, threshold: float = 0.5) -> ScoreAccuracy:
    """Agreement of ``score(states) > threshold`` with boolean ``labels`` (True = desirable).

    Example::

        >>> from sb3_fog.scores import StateScore
        >>> result = score_accuracy(StateScore(lambda s: s[0] > 0), np.array([[1.0], [-1.0], [2.0]]),
        ...                         np.array([True, False, False]))
        >>> round(result.accuracy, 3), result.true_negative_rate
        (0.667, 0.5)
    """
    labels = np.asarray(labels, dtype=bool)
    states = np.asarray(states)
    if labels.shape != (len(states),):
        raise ValueError(f"need one label per state: {len(states)} states, labels of shape {labels.shape}")
    values = np.concatenate(score_episodes(score, [states]))
    predicted = values > threshold

    def rate(mask: np.ndarray, expected: bool) -> float:
        return float(np.mean(predicted[mask] == expected)) if mask.any() else float("nan")

    def mean(mask: np.ndarray) -> float:
        return float(values[mask].mean()) if mask.any() else float("nan")

    return ScoreAccuracy(
        accuracy=float(np.mean(predicted == labels)),
        true_positive_rate=rate(labels, True),
        true_negative_rate=rate(~labels, False),
        n_states=len(states),
        mean_score_desirable=mean(labels),
        mean_score_undesirable=mean(~labels),
    )
