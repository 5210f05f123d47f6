"""sb3_fog.info_keys: the info protocol between the wrappers, the buffers, the phi trainers and evaluation."""

import gymnasium as gym
import numpy as np
import pytest

from sb3_fog import info_keys
from sb3_fog.buffers import SkillReplayBuffer
from sb3_fog.scores import point_north
from sb3_fog.wrappers import SkillEnv


def test_a_skill_env_step_writes_every_key_and_the_readers_read_them():
    env = SkillEnv(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, score=point_north(alpha=0.0))
    env.reset(seed=0)
    *_, info = env.step(np.array([0.0, 1.0], dtype=np.float32))
    assert set(info_keys.STEP_KEYS) <= set(info)
    assert info_keys.score_of(info) == 1.0 and info_keys.raw_observation_of(info).shape == (2,)
    assert info_keys.skill_of(info).shape == (2,) and info_keys.task_reward_of(info) == info[info_keys.TASK_REWARD]


def test_defaults_where_a_writer_is_absent_and_clear_errors_where_none_can_be():
    assert info_keys.score_of({}) == info_keys.UNSCORED == 1.0  # no score: METRA's reward
    assert info_keys.task_reward_of({}) == 0.0
    np.testing.assert_array_equal(info_keys.scores_of([{"score": 0.5}, {}]), np.array([0.5, 1.0], dtype=np.float32))
    with pytest.raises(KeyError, match="SkillEnv"):
        info_keys.skill_of({"TimeLimit.truncated": False})
    with pytest.raises(KeyError, match="'true_state'"):
        info_keys.raw_observation_of({}, key="true_state")


def test_the_replay_buffer_stores_the_scores_it_reads():
    env = SkillEnv(gym.make("sb3_fog/PointNav-v0"), skill_dim=2)
    buffer = SkillReplayBuffer(4, env.observation_space, env.action_space, device="cpu", n_envs=2)
    obs = np.zeros((2, 4), dtype=np.float32)
    buffer.add(obs, obs, np.zeros((2, 2)), np.zeros(2), np.zeros(2), [{"score": 0.25}, {}])
    np.testing.assert_array_equal(buffer.scores[0], [0.25, 1.0])
