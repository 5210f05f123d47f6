import gymnasium as gym
import numpy as np
import pytest

from sb3_fog import FRSAC
from sb3_fog.scores import point_north
from sb3_fog.wrappers import ScoreReward


def test_reward_is_the_score_and_task_reward_is_kept():
    env = ScoreReward(gym.make("sb3_fog/PointNav-v0", start_noise=0.0), point_north(alpha=0.25))
    env.reset(seed=0)
    rewards = [env.step(np.array(a, dtype=np.float32))[1:5:3] for a in ([0, 1], [0, -1], [0, -1])]
    assert [reward for reward, _ in rewards] == [1.0, 0.25, 0.25]
    assert all(info["score"] == reward and info["task_reward"] == 0.0 for reward, info in rewards)


def test_fr_sac_learns_on_the_score_and_saves(tmp_path):
    env = ScoreReward(gym.make("sb3_fog/PointNav-v0"), point_north())
    model = FRSAC("MlpPolicy", env, learning_starts=50, batch_size=32, policy_kwargs={"net_arch": [16]}, device="cpu", seed=0)
    assert model.target_entropy == -1.0 and model.learning_rate == 1e-4
    model.learn(150)
    stored = model.replay_buffer.rewards[:150, 0]
    north = model.replay_buffer.next_observations[:150, 0, 1] > 0
    np.testing.assert_array_equal(stored, north.astype(np.float32))
    model.save(tmp_path / "frsac")
    assert isinstance(FRSAC.load(tmp_path / "frsac", device="cpu"), FRSAC)


def test_fr_sac_needs_the_score_as_reward():
    with pytest.raises(TypeError, match="ScoreReward"):
        FRSAC("MlpPolicy", gym.make("sb3_fog/PointNav-v0"), device="cpu")
