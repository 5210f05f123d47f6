import numpy as np
import pytest

from sb3_fog.envs.pixel import PixelCheetahEnv
from sb3_fog.envs.pixel.floors import BLUE, GREEN, ORANGE, YELLOW
from sb3_fog.experiments.config import ScoreConfig
from sb3_fog.experiments.registry import build_score
from sb3_fog.scores import FloorColourScore, pixel_cheetah_left_floor, pixel_cheetah_right_floor
from sb3_fog.scores.floor_colour import _chromaticity


def frames_of(colour, brightness=1.0, rows=16):
    frames = np.zeros((1, 64, 64, 9), dtype=np.uint8)
    frames[0, -rows:, :, -3:] = np.round(np.asarray(colour) * 255 * brightness)
    return frames


def test_the_newest_frames_floor_colour_decides():
    score = FloorColourScore(desirable=(GREEN, BLUE), undesirable=(YELLOW, ORANGE), alpha=0.2)
    assert score(frames_of(GREEN))[0] == 1.0
    assert score(frames_of(ORANGE))[0] == pytest.approx(0.2)
    # darker floor (grid lines, shade) has the same chromaticity: same answer
    assert score(frames_of(YELLOW, brightness=0.5))[0] == pytest.approx(0.2)
    # an older stacked frame does not count
    frames = frames_of(GREEN)
    frames[0, :, :, :3] = 255
    frames[0, :, :, 0] = 250
    assert score(frames)[0] == 1.0


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="at least one desirable"):
        FloorColourScore(desirable=(), undesirable=(YELLOW,))
    with pytest.raises(ValueError, match="RGB triples in"):
        FloorColourScore(desirable=((0.0, 300.0, 0.0),), undesirable=(YELLOW,))
    with pytest.raises(ValueError, match="bottom_rows"):
        FloorColourScore(desirable=(GREEN,), undesirable=(YELLOW,), bottom_rows=0.0)
    with pytest.raises(ValueError, match="mode must be one of"):
        FloorColourScore(desirable=(GREEN,), undesirable=(YELLOW,), mode="graded")
    with pytest.raises(ValueError, match="temperature"):
        FloorColourScore(desirable=(GREEN,), undesirable=(YELLOW,), mode="softmax", temperature=0.0)


def test_softmax_is_graded_across_a_blend_and_one_half_between():
    score = FloorColourScore(desirable=(GREEN,), undesirable=(YELLOW,), mode="softmax", temperature=0.1)
    blend = [tuple(np.asarray(GREEN) * (1 - t) + np.asarray(YELLOW) * t) for t in np.linspace(0, 1, 11)]
    values = np.array([score(frames_of(colour))[0] for colour in blend])
    # strictly falling from the desirable to the undesirable colour, never the binary 0 / 1
    assert (np.diff(values) < 0).all()
    assert 0.0 < values[-1] < 0.1 < 0.9 < values[0] < 1.0
    # equally far from both colours: 1/2 (chromaticity is linear along the blend only per brightness)
    mid = (_chromaticity(np.asarray(GREEN)) + _chromaticity(np.asarray(YELLOW))) / 2
    assert score(frames_of(tuple(mid / mid.max())))[0] == pytest.approx(0.5, abs=0.02)
    # a lower temperature sharpens it towards the binary score
    sharp = FloorColourScore(desirable=(GREEN,), undesirable=(YELLOW,), mode="softmax", temperature=0.01)
    assert sharp(frames_of(blend[2]))[0] > values[2] and sharp(frames_of(blend[8]))[0] < values[8]


@pytest.mark.parametrize(("x", "expected"), [(-30.0, 1.0), (-10.0, 1.0), (15.0, 0.0), (35.0, 0.0)])
def test_pixel_cheetah_frames_left_of_the_middle_are_desirable(x, expected):
    env = PixelCheetahEnv()
    env.reset(seed=0)
    qpos = env.data.qpos.copy()
    qpos[0] = x
    env.set_state(qpos, env.data.qvel)
    obs, *_ = env.step(np.zeros(env.action_space.shape, dtype=np.float32))
    env.close()
    assert pixel_cheetah_left_floor()(obs[None])[0] == expected
    assert pixel_cheetah_right_floor(alpha=0.2)(obs[None])[0] == pytest.approx(0.2 if expected == 1.0 else 1.0)


@pytest.mark.parametrize("name", ["pixel_cheetah_left_floor", "pixel_cheetah_right_floor"])
def test_configs_can_name_it(name):
    score = build_score(ScoreConfig(name=name, kwargs={"alpha": 0.1}))
    assert isinstance(score, FloorColourScore) and score.alpha == pytest.approx(0.1) and score.name == name
    graded = build_score(ScoreConfig(name=name, kwargs={"mode": "softmax", "temperature": 0.2}))
    assert graded.mode == "softmax" and graded.temperature == pytest.approx(0.2)
