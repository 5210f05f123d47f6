import copy
import pickle

import numpy as np
import pytest

from sb3_fog.scores import (
    ScoreError,
    StateScore,
    ant_north,
    halfcheetah_front_tip_upright,
    halfcheetah_not_flipped,
    point_north,
)


def test_flags_become_one_or_alpha_and_floats_pass():
    states = np.array([[1.0], [-1.0]])
    assert StateScore(lambda s: s[0] > 0, alpha=0.2)(states).tolist() == pytest.approx([1.0, 0.2])
    assert StateScore(lambda s: int(s[0] > 0), alpha=0.5)(states).tolist() == pytest.approx([1.0, 0.5])
    assert StateScore(lambda s: 0.25, alpha=0.0)(states).tolist() == pytest.approx([0.25, 0.25])
    batched = StateScore(lambda b: b[:, 0] > 0, alpha=0.1, batched=True)
    assert batched(states).tolist() == pytest.approx([1.0, 0.1])


def test_halfcheetah_score_uses_the_cosine_of_the_pitch():
    score = halfcheetah_not_flipped(alpha=0.0)
    states = np.zeros((4, 18))
    states[:, 2] = [0.3, 2.0, -2.0, 2 * np.pi - 0.1]  # upright, flipped, flipped, upright after a full roll
    assert score(states).tolist() == [1.0, 0.0, 0.0, 1.0]


def test_paper_halfcheetah_score_compares_the_raw_angle_so_a_roll_stays_undesirable():
    # The paper's LLM-written function: flipped when the front tip's angle is past 1.57 rad (either way).
    score = halfcheetah_front_tip_upright(alpha=0.0)
    states = np.zeros((6, 18))
    states[:, 2] = [0.3, 1.56, 1.58, -1.58, 2.0, 2 * np.pi - 0.1]  # the last is upright again after a full roll
    assert score(states).tolist() == [1.0, 1.0, 0.0, 0.0, 0.0, 0.0]
    assert halfcheetah_not_flipped()(states[-1:]).tolist() == [1.0]  # the cosine variant forgives the roll
    assert halfcheetah_front_tip_upright(alpha=0.1)(states[2:3]).tolist() == pytest.approx([0.1])


def test_ant_and_point_north():
    ant = np.zeros((2, 29))
    ant[:, 1] = [3.0, -3.0]
    assert ant_north()(ant).tolist() == [1.0, 0.0]
    assert point_north(alpha=0.5)(np.array([[0.0, 1.0], [0.0, -1.0]])).tolist() == [1.0, 0.5]


def nan_score(state):
    return float("nan")


@pytest.mark.parametrize(
    ("fn", "batched", "message"),
    [
        (nan_score, False, r"'nan_score' returned nan for state \[0.5, 7."),
        (lambda s: 2.0, False, r"returned 2.0 for state"),
        (lambda s: -0.1, False, r"returned -0.1"),
        (lambda b: np.ones((len(b), 2)), True, r"returned shape \(2, 2\) for 2 states"),
        (lambda s: 1 / 0, False, r"raised ZeroDivisionError.*state \[0.5, 7."),
        (lambda s: "yes", False, r"not a number"),
        (lambda b: np.array([0, 3]), True, r"integers other than 0 / 1"),
    ],
)
def test_bad_scores_stop_with_a_named_error(fn, batched, message):
    score = StateScore(fn, batched=batched)
    with pytest.raises(ScoreError, match=message):
        score(np.array([[0.5, 7.0], [1.0, 2.0]]))


def test_score_error_names_the_score():
    with pytest.raises(ScoreError, match="'my_intention'"):
        StateScore(lambda s: 3.0, name="my_intention")(np.zeros((1, 2)))


def test_bad_constructor_arguments():
    with pytest.raises(ValueError, match="alpha"):
        StateScore(lambda s: True, alpha=1.5)
    with pytest.raises(TypeError, match="callable"):
        StateScore("not a function")  # type: ignore[arg-type]


def test_a_lambda_or_closure_score_survives_plain_pickle_and_deepcopy_keeps_it():
    # SubprocVecEnv's answers (get_attr, env.spec) come back through plain pickle, which refuses lambdas.
    threshold = 0.5
    closure = StateScore(lambda s: s[0] > threshold, alpha=0.25, name="east")
    states = np.array([[1.0], [0.0]])
    restored = pickle.loads(pickle.dumps(closure))
    assert (restored.name, restored.alpha) == ("east", 0.25)
    assert restored(states).tolist() == [1.0, 0.25]
    assert copy.deepcopy(closure).fn is closure.fn and copy.copy(closure).fn is closure.fn  # as before


def test_metra_plus_halfcheetah_score():
    from sb3_fog.scores import halfcheetah_run_minus_flip

    states = np.zeros((4, 18))
    states[:, 9] = [0.0, 5.0, -20.0, 20.0]  # x velocity
    states[:, 2] = [0.0, 0.0, 0.0, np.pi]  # the last one is upside down
    # the paper's r_run - r_flip clipped to [0, 1], DMC's forward-only run reward
    np.testing.assert_allclose(halfcheetah_run_minus_flip()(states), [0.0, 0.5, 0.0, 0.0])
    # the old rescaled score the committed METRA+ results trained with
    np.testing.assert_allclose(halfcheetah_run_minus_flip(rescaled=True)(states), [0.5, 0.75, 1.0, 0.5])


def test_metra_plus_score_pays_a_fast_flip_nothing_and_running_upright_most():
    from sb3_fog.scores import halfcheetah_run_minus_flip

    still_upright, flipped_fast, running_upright = np.zeros((3, 18))
    flipped_fast[[2, 9]] = [np.pi, 10.0]
    running_upright[9] = 10.0
    score = halfcheetah_run_minus_flip()
    assert score(flipped_fast[None])[0] == 0.0  # the rescaled score paid it 0.5, as much as standing upright
    assert score(still_upright[None])[0] == 0.0 < score(running_upright[None])[0] == 1.0
    assert score.name == "halfcheetah_run_minus_flip"
