import numpy as np
import pytest

from sb3_fog.evaluation.diagnostics import plot_episode_scores, score_accuracy, score_episodes
from sb3_fog.scores import StateScore, halfcheetah_not_flipped


def cheetah_episode(flip_at=None, length=100):
    states = np.zeros((length, 18))
    if flip_at is not None:
        states[flip_at:, 2] = np.pi  # upside down from flip_at on
    return states


def test_scores_along_episodes_and_the_figure(tmp_path):
    score = halfcheetah_not_flipped()
    aligned = [cheetah_episode() for _ in range(3)]
    not_aligned = [cheetah_episode(flip_at=50) for _ in range(3)]
    values = score_episodes(score, aligned + not_aligned, batch_size=7)
    assert all(v.shape == (100,) for v in values)
    assert values[0].min() == 1.0 and values[3][:50].min() == 1.0 and values[3][50:].max() == 0.0
    path = tmp_path / "scores.png"
    figure = plot_episode_scores({"aligned": values[:3], "not aligned": values[3:]}, path=str(path), smooth=5)
    assert path.stat().st_size > 1000 and len(figure.axes[0].lines) == 8


def test_accuracy_against_labels():
    states = np.array([[1.0], [2.0], [-1.0], [-2.0], [3.0]])
    labels = np.array([True, True, False, False, False])
    result = score_accuracy(StateScore(lambda s: s[0] > 0, alpha=0.0), states, labels)
    assert result.accuracy == pytest.approx(0.8)
    assert result.true_positive_rate == 1.0 and result.true_negative_rate == pytest.approx(2 / 3)
    assert result.mean_score_desirable == 1.0 and result.mean_score_undesirable == pytest.approx(1 / 3)
    with pytest.raises(ValueError, match="one label per state"):
        score_accuracy(StateScore(lambda s: True), states, labels[:2])
