"""OverheadFloorColourScore / pixel_point_north_floor: the floor colour around the agent, read from the frame alone."""

import numpy as np
import pytest

from sb3_fog.envs.pixel.floors import BLUE, ORANGE, TEAL
from sb3_fog.envs.point import PixelPointNavEnv
from sb3_fog.experiments.registry import SCORES
from sb3_fog.scores import OverheadFloorColourScore, ScoreError, pixel_point_north_floor


def frames_at(positions, floor=(TEAL, ORANGE), **env_kwargs):
    env = PixelPointNavEnv(floor=floor, **env_kwargs)
    env.reset(seed=0)
    frames = []
    for position in positions:
        env._position = np.asarray(position, np.float32)  # place the point; the frame is drawn from it
        frames.append(env.frame())
    return np.stack(frames)


def test_agrees_with_the_true_half_away_from_the_border():
    rng = np.random.default_rng(0)
    positions = rng.uniform(-24.0, 24.0, size=(600, 2))
    positions = positions[np.abs(positions[:, 1]) > 2.0]  # a ring's width from the border
    scores = pixel_point_north_floor()(frames_at(positions))
    assert scores.dtype == np.float32
    assert np.array_equal(scores == 1.0, positions[:, 1] > 0)


def test_reads_the_floor_not_the_position():
    # the same positions on a floor with the colours swapped: the score follows the colour
    positions = [(3.0, 10.0), (-8.0, -12.0)]
    assert pixel_point_north_floor()(frames_at(positions)).tolist() == [1.0, 0.0]
    assert pixel_point_north_floor()(frames_at(positions, floor=(ORANGE, TEAL))).tolist() == [0.0, 1.0]


def test_an_agent_out_of_sight_scores_as_undesirable():
    frames = frames_at([(0.0, 40.0), (0.0, 10.0)])  # the first is past the frame's north edge: no agent drawn
    assert pixel_point_north_floor(alpha=0.3)(frames).tolist() == pytest.approx([0.3, 1.0])
    softmax = pixel_point_north_floor(mode="softmax")(frames)
    assert softmax[0] == 0.0 and softmax[1] > 0.9
    # a plain teal frame (no white pixel) too, even though its colour is the desirable one
    teal = np.broadcast_to(np.round(255 * np.asarray(TEAL)).astype(np.uint8), (1, 32, 32, 3))
    assert pixel_point_north_floor()(teal).tolist() == [0.0]


def test_softmax_is_graded_across_the_border():
    ys = [-6.0, -1.0, 1.0, 6.0]
    scores = pixel_point_north_floor(mode="softmax")(frames_at([(0.0, y) for y in ys]))
    assert np.all(np.diff(scores) > 0) and scores[0] < 0.1 and scores[-1] > 0.9


def test_stacked_frames_score_the_newest_and_an_agent_at_the_edge_is_found():
    frames = frames_at([(0.0, -10.0), (24.9, 24.9)])
    stacked = np.concatenate([frames[::-1], frames], axis=-1)  # (2, H, W, 6): newest last
    assert pixel_point_north_floor()(stacked).tolist() == [0.0, 1.0]


@pytest.mark.parametrize(
    "frames",
    [np.zeros((32, 32, 3), np.uint8), np.zeros((2, 32, 32, 4), np.uint8), np.zeros((2, 6), np.float32)],
    ids=["one frame without batch", "four channels", "a state vector"],
)
def test_inputs_that_are_not_frames_are_refused(frames):
    with pytest.raises(ScoreError, match=r"frames of shape \(B, H, W, 3k\)"):
        pixel_point_north_floor()(frames)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"ring": (3.0, 2.0)}, "ring"),
        ({"ring": (0.0, 0.5)}, "ring"),
        ({"ring": (-1.0, 2.0)}, "ring"),
        ({"min_whiteness": 300}, "min_whiteness"),
        ({"mode": "cosine"}, "mode"),
        ({"alpha": 1.5}, "alpha"),
        ({"desirable": ()}, "at least one"),
        ({"desirable": ((2.0, 0.0, 0.0),)}, "RGB"),
    ],
)
def test_bad_arguments_are_refused(kwargs, match):
    arguments = {"desirable": (TEAL,), "undesirable": (ORANGE,), **kwargs}
    with pytest.raises(ValueError, match=match):
        OverheadFloorColourScore(**arguments)


def test_a_config_can_name_it():
    entry = SCORES["pixel_point_north_floor"]
    assert set(entry.parameters()) == {"alpha", "mode", "temperature"}
    score = entry.factory(alpha=0.2, mode="binary")
    assert score.name == "pixel_point_north_floor" and score.alpha == 0.2
    # the floor reference is teal, not blue: a blue floor is still nearer teal than orange
    assert pixel_point_north_floor()(frames_at([(0.0, 10.0)], floor=(BLUE, ORANGE))).tolist() == [1.0]
