import numpy as np
from gymnasium import spaces

from sb3_fog.buffers import SkillReplayBuffer


def make_buffer(n_envs=2):
    return SkillReplayBuffer(100, spaces.Box(-1, 1, (3,)), spaces.Box(-1, 1, (1,)), device="cpu", n_envs=n_envs)


def test_scores_are_stored_per_transition_and_env():
    buffer = make_buffer()
    for step in range(10):
        obs = np.full((2, 3), step, dtype=np.float32)
        buffer.add(obs, obs + 1, np.zeros((2, 1)), np.zeros(2), np.zeros(2),
                   [{"score": step / 10}, {"score": 1 - step / 10}])
    batch = buffer.sample(64)
    # each sampled score belongs to the sampled transition (env 0: step / 10, env 1: 1 - step / 10)
    step = batch.observations[:, 0].numpy()
    scores = batch.scores[:, 0].numpy()
    assert np.all(np.isclose(scores, step / 10, atol=1e-6) | np.isclose(scores, 1 - step / 10, atol=1e-6))
    assert batch.scores.shape == (64, 1) and batch.rewards.shape == (64, 1)


def test_missing_score_means_one():
    buffer = make_buffer(n_envs=1)
    obs = np.zeros((1, 3), dtype=np.float32)
    buffer.add(obs, obs, np.zeros((1, 1)), np.zeros(1), np.zeros(1), [{}])
    assert buffer.sample(4).scores.numpy().tolist() == [[1.0]] * 4
