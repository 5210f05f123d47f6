import gymnasium as gym
import numpy as np
import pytest

from sb3_fog.scores import ScoreError, StateScore, point_north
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
    missing = StateScoring(gym.make("sb3_fog/PointNav-v0"), point_north(), score_key="frames")
    missing.reset(seed=0)
    with pytest.raises(KeyError, match="scores info\\['frames'\\]"):
        missing.step(np.zeros(2, dtype=np.float32))
