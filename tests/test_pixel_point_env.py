"""sb3_fog/PixelPointNav-v0: the point env as frames, for cheap pixel tests and the pixel learning check."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from sb3_fog import FoGWrapper, evaluate_skills
from sb3_fog.envs import LAYOUTS, PIXEL_POINT_ID, PixelPointNavEnv


def blob_centre(frame):
    """Row and column of the brightest pixel."""
    return np.unravel_index(frame[:, :, 0].argmax(), frame.shape[:2])


def test_frames_show_where_the_point_is_with_up_as_north():
    env = PixelPointNavEnv(size=32, extent=16.0, start_noise=0.0)  # one pixel per unit
    frame, info = env.reset(seed=0)
    assert frame.shape == (32, 32, 3) and frame.dtype == np.uint8 and env.observation_space.contains(frame)
    assert np.array_equal(info["true_state"], [0.0, 0.0])
    for _ in range(8):
        frame, _, _, _, info = env.step(np.array([1.0, 1.0], np.float32))  # north-east
    row, column = blob_centre(frame)
    assert info["true_state"].tolist() == [8.0, 8.0]
    assert column in (23, 24) and row in (7, 8)  # right of centre, above it (row 0 is the top)
    assert np.array_equal(frame[..., 0], frame[..., 2])  # gray


def test_a_sub_pixel_move_changes_the_frame():
    env = PixelPointNavEnv(size=32, extent=25.0, start_noise=0.0)  # 1.56 units per pixel
    before, _ = env.reset(seed=0)
    after, *_ = env.step(np.array([0.2, 0.0], np.float32))  # a fifth of a pixel
    assert not np.array_equal(before, after)


def test_outside_the_square_the_blob_is_cut_off_and_the_position_kept():
    env = PixelPointNavEnv(size=16, extent=5.0, start_noise=0.0)
    env.reset(seed=0)
    for _ in range(20):
        frame, _, _, _, info = env.step(np.array([1.0, 0.0], np.float32))
    assert info["true_state"][0] == pytest.approx(20.0)
    assert frame.max() == 0  # 15 units past the edge: nothing to see


def test_registered_env_passes_gymnasiums_checks_and_evaluates_on_true_positions():
    env = gym.make(PIXEL_POINT_ID)
    check_env(env.unwrapped, skip_render_check=True)
    assert env.spec.max_episode_steps == 50 and LAYOUTS[PIXEL_POINT_ID].state_key == "true_state"
    wrapped = FoGWrapper(gym.make(PIXEL_POINT_ID), skill_dim=2, phi_cnn_channels=(8,), seed=0)
    obs, _ = wrapped.reset(seed=0)
    assert obs["pixels"].shape == (3, 32, 32)
    result = evaluate_skills(None, wrapped, n_skills=4, seed=0)
    assert result.trajectories[0].states.shape == (51, 2) and result.state_coverage > 4


@pytest.mark.parametrize("kwargs", [{"size": 4}, {"extent": 0.0}, {"blob_sigma": -1.0}, {"max_step": 0.0}])
def test_bad_parameters_are_refused(kwargs):
    with pytest.raises(ValueError):
        PixelPointNavEnv(**kwargs)


def test_the_floor_colours_the_halves_and_the_blob_is_blended_over_it():
    from sb3_fog.envs import PIXEL_POINT_FLOOR_ID
    from sb3_fog.envs.pixel.floors import ORANGE, TEAL

    env = gym.make(PIXEL_POINT_FLOOR_ID)
    check_env(env.unwrapped, skip_render_check=True)
    assert LAYOUTS[PIXEL_POINT_FLOOR_ID].state_key == "true_state"
    frame, _ = env.reset(seed=0)
    teal, orange = np.round(255 * np.asarray(TEAL)), np.round(255 * np.asarray(ORANGE))
    assert np.array_equal(frame[0, 0], teal) and np.array_equal(frame[15, 0], teal)  # rows 0-15: y > 0
    assert np.array_equal(frame[16, 0], orange) and np.array_equal(frame[31, 31], orange)
    assert frame[16, 16].min() > 200  # the white blob at the origin, over the floor
    for _ in range(20):
        frame, *_ = env.step(np.array([0.0, -1.0], np.float32))
    row, column = np.unravel_index(frame.min(axis=-1).argmax(), frame.shape[:2])
    assert row > 16 and frame[row, column].min() > 200


def test_a_black_floor_is_the_plain_env_pixel_for_pixel():
    plain, floored = PixelPointNavEnv(), PixelPointNavEnv(floor=((0.0, 0.0, 0.0), (0.0, 0.0, 0.0)))
    a, _ = plain.reset(seed=3)
    b, _ = floored.reset(seed=3)
    assert np.array_equal(a, b)
    for action in ([0.3, 0.7], [1.0, -1.0], [-0.2, 0.0]):
        a, *_ = plain.step(np.array(action, np.float32))
        b, *_ = floored.step(np.array(action, np.float32))
        assert np.array_equal(a, b)


@pytest.mark.parametrize("floor", [((1.0, 0.0, 0.0),), ((0.0, 0.0, 2.0), (0.0, 0.0, 0.0)), ((0.0, 0.0), (0.0, 0.0)), "red"])
def test_bad_floors_are_refused(floor):
    with pytest.raises(ValueError, match="floor must be two RGB colours"):
        PixelPointNavEnv(floor=floor)


def test_walls_keep_the_point_where_the_frame_and_the_score_see_it():
    from sb3_fog.envs import PIXEL_POINT_FLOOR_ID
    from sb3_fog.scores import pixel_point_north_floor

    env = gym.make(PIXEL_POINT_FLOOR_ID)
    env.reset(seed=0)
    for _ in range(49):
        frame, _, _, _, info = env.step(np.array([1.0, 1.0], np.float32))  # 49 units north-east: into the corner
    bound = 25.0 * (1 - 1 / 32)
    assert info["true_state"].tolist() == pytest.approx([bound, bound])
    row, column = np.unravel_index(frame.min(axis=-1).argmax(), frame.shape[:2])
    assert (row, column) == (0, 31) and frame[row, column].min() > 200  # seen, in the top-right pixel
    assert pixel_point_north_floor()(frame[None]).tolist() == [1.0]
    open_plane = PixelPointNavEnv(extent=25.0)
    open_plane.reset(seed=0)
    for _ in range(49):
        _, _, _, _, info = open_plane.step(np.array([1.0, 1.0], np.float32))
    assert info["true_state"][0] > 48.0  # no walls by default: the frame loses the point


def test_a_bound_inside_the_start_noise_is_refused():
    from sb3_fog.envs.point import PointNavEnv

    with pytest.raises(ValueError, match="bound must be larger than start_noise"):
        PointNavEnv(bound=0.05)
