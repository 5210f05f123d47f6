import gymnasium as gym
import numpy as np
import pytest

from sb3_fog.scores import (
    NoisyScore,
    ScoreError,
    StateScore,
    ant_north,
    halfcheetah_front_tip_upright,
    halfcheetah_not_flipped,
    halfcheetah_run_minus_flip,
    point_north,
)
from sb3_fog.wrappers import StateScoring


class CountingScore(StateScore):
    def __init__(self):
        super().__init__(lambda s: s[1] > 0, alpha=0.0, name="counting")
        self.calls = 0

    def score_batch(self, states):
        self.calls += 1
        return super().score_batch(states)


def point():
    return gym.make("sb3_fog/PointNav-v0", start_noise=0.0)


def walk(env, actions):
    env.reset(seed=0)
    return [env.step(np.asarray(a, dtype=np.float32))[4]["score"] for a in actions]


def test_scores_each_reached_state():
    env = StateScoring(point(), point_north(alpha=0.25))
    # y after each step: 1, 0, -1, 0, 1 (north means y > 0)
    assert walk(env, [[0, 1], [0, -1], [0, -1], [0, 1], [0, 1]]) == [1.0, 0.25, 0.25, 0.25, 1.0]


def test_every_nth_state_is_scored_and_held():
    score = CountingScore()
    env = StateScoring(point(), score, score_every=3)
    # y after each step: 1, 0, -1 | -2, -1, 0 | 1: scored at steps 0, 3, 6 only
    scores = walk(env, [[0, 1], [0, -1], [0, -1], [0, -1], [0, 1], [0, 1], [0, 1]])
    assert scores == [1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    assert score.calls == 3
    # the stride restarts at every reset
    assert walk(env, [[0, -1]]) == [0.0]


def test_observation_and_reward_pass_through():
    base = gym.make("sb3_fog/PointNav-v0")
    env = StateScoring(gym.make("sb3_fog/PointNav-v0"), point_north())
    np.testing.assert_array_equal(env.reset(seed=4)[0], base.reset(seed=4)[0])
    action = np.array([0.3, 0.2], dtype=np.float32)
    assert env.step(action)[:2][1] == base.step(action)[1]


def test_bad_score_stops_the_episode_with_the_state():
    env = StateScoring(gym.make("sb3_fog/PointNav-v0"), StateScore(lambda s: np.nan, name="broken"))
    env.reset(seed=0)
    with pytest.raises(ScoreError, match="'broken' returned nan for state"):
        env.step(np.zeros(2, dtype=np.float32))


def test_bad_arguments():
    with pytest.raises(ValueError, match="score_every"):
        StateScoring(gym.make("sb3_fog/PointNav-v0"), point_north(), score_every=0)
    with pytest.raises(TypeError, match="StateScore"):
        StateScoring(gym.make("sb3_fog/PointNav-v0"), lambda s: 1.0)  # type: ignore[arg-type]


def test_score_key_scores_an_info_entry_instead_of_the_observation():
    from sb3_fog.envs.pixel import StateWithFrames
    from sb3_fog.envs.pixel.state_with_frames import make_halfcheetah_with_frames
    from sb3_fog.scores import pixel_cheetah_left_floor

    env = StateScoring(make_halfcheetah_with_frames(), pixel_cheetah_left_floor(alpha=0.3), score_key="frames")
    obs, _ = env.reset(seed=0)
    assert obs.shape == (18,) and isinstance(env.env, StateWithFrames)
    env.unwrapped.set_state(np.r_[30.0, env.unwrapped.data.qpos[1:]], env.unwrapped.data.qvel)  # onto the orange floor
    _, _, _, _, info = env.step(np.zeros(6, dtype=np.float32))
    assert info["frames"].shape == (64, 64, 6) and info["score"] == pytest.approx(0.3)
    missing = StateScoring(gym.make("sb3_fog/PointNav-v0"), StateScore(lambda frames: 1.0), score_key="frames")
    missing.reset(seed=0)
    with pytest.raises(KeyError, match="scores info\\['frames'\\]"):
        missing.step(np.zeros(2, dtype=np.float32))


def upside_down_step(env, pitch_dim_in_qpos=2):
    """Reset, set the cheetah upside down (pitch pi, the rest as at the start) and step once: the info."""
    env.reset(seed=0)
    cheetah = env.unwrapped
    qpos = cheetah.init_qpos.copy()
    qpos[pitch_dim_in_qpos] = np.pi
    cheetah.set_state(qpos, cheetah.init_qvel.copy())
    return env.step(np.zeros(6, dtype=np.float32))


@pytest.mark.parametrize("make_score", [halfcheetah_front_tip_upright, halfcheetah_not_flipped])
def test_halfcheetah_scores_read_the_pitch_where_gymnasiums_halfcheetah_keeps_it(make_score):
    # HalfCheetah-v5 leaves x out of the observation: the pitch is obs[1], and obs[2] a joint angle (~0),
    # which read as the pitch would call an upside-down cheetah upright (score 1).
    env = StateScoring(gym.make("HalfCheetah-v5"), make_score(alpha=0.0))
    obs, _, _, _, info = upside_down_step(env)
    assert obs.shape == (17,) and abs(obs[1]) > 3.0 and abs(obs[2]) < 0.5
    assert info["score"] == 0.0
    assert env.score.coordinates.indices["pitch"] == 1 and "exclude_current_positions" in env.score.coordinates.layout
    # with x in the observation (sb3_fog/HalfCheetah-v0, or the kwarg) it reads obs[2], the score unchanged
    for kept in (gym.make("sb3_fog/HalfCheetah-v0"), gym.make("HalfCheetah-v5", exclude_current_positions_from_observation=False)):
        kept_env = StateScoring(kept, make_score(alpha=0.0))
        assert upside_down_step(kept_env)[4]["score"] == 0.0 and kept_env.score.coordinates.indices["pitch"] == 2


def test_metra_plus_score_reads_the_x_velocity_where_gymnasiums_halfcheetah_keeps_it():
    env = StateScoring(gym.make("HalfCheetah-v5"), halfcheetah_run_minus_flip())
    env.reset(seed=0)
    cheetah = env.unwrapped
    qvel = cheetah.init_qvel.copy()
    qvel[0] = 20.0  # running forward fast, upright: r_run - r_flip = 1 - 0
    cheetah.set_state(cheetah.init_qpos.copy(), qvel)
    obs, _, _, _, info = env.step(np.zeros(6, dtype=np.float32))
    assert abs(obs[8]) > 10.0 and info["score"] == pytest.approx(1.0)


def test_ready_scores_refuse_an_env_without_their_coordinates_or_of_unknown_layout():
    with pytest.raises(ValueError, match=r"'ant_north' reads the y.*Ant-v5.*exclude_current_positions_from_observation"):
        StateScoring(gym.make("Ant-v5"), ant_north())
    with pytest.raises(ValueError, match=r"'halfcheetah_not_flipped' reads the pitch.*Hopper-v5.*unknown.*pitch_dim="):
        StateScoring(gym.make("Hopper-v5"), halfcheetah_not_flipped())
    # a wrapper that reshapes the observation hides where the pitch went
    with pytest.raises(ValueError, match="HalfCheetah-v5.*unknown"):
        StateScoring(gym.wrappers.FlattenObservation(gym.wrappers.FrameStackObservation(gym.make("HalfCheetah-v5"), 2)),
                     halfcheetah_not_flipped())
    with pytest.raises(ValueError, match=r"'point_north' reads the y.*PointNav-v0.*unknown"):
        StateScoring(gym.make("sb3_fog/PointNav-v0"), point_north(), score_key="frames")  # frames hold no y
    with pytest.raises(ValueError, match=r"'halfcheetah_run_minus_flip' reads the x_velocity and the pitch.*PointNav-v0"):
        StateScoring(point(), halfcheetah_run_minus_flip())
    # wrapped in noise, a ready score is adapted and checked all the same
    with pytest.raises(ValueError, match="'ant_north' reads the y"):
        StateScoring(gym.make("Ant-v5"), NoisyScore(ant_north(), flip_probability=0.1))
    noisy = StateScoring(gym.make("HalfCheetah-v5"), NoisyScore(halfcheetah_not_flipped(), flip_probability=0.0))
    assert upside_down_step(noisy)[4]["score"] == 0.0


def test_a_ready_score_reads_the_true_state_of_a_pixel_env_where_its_layout_says():
    from sb3_fog.envs.coordinates import state_coordinates_of

    coordinates = state_coordinates_of(gym.make("sb3_fog/PixelCheetah-v0"), score_key="true_state")  # [x, z, pitch]
    assert coordinates.indices == {"x": 0, "pitch": 2}
    score = halfcheetah_not_flipped()
    assert score.for_coordinates(coordinates) is score  # the same indices: the score itself
    with pytest.raises(ValueError, match="reads the x_velocity"):
        halfcheetah_run_minus_flip().for_coordinates(coordinates)
    # the frames env's observation is the cheetah's whole state, HalfCheetah-v0's layout
    assert state_coordinates_of(gym.make("sb3_fog/HalfCheetahFrames-v0")).indices == {"x": 0, "pitch": 2, "x_velocity": 9}
