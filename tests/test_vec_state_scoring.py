import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.vec_env import DummyVecEnv

from sb3_fog import FoGWrapper
from sb3_fog.scores import StateScore, ant_north, halfcheetah_not_flipped
from sb3_fog.wrappers import VecStateScoring


class BatchCounter(StateScore):
    def __init__(self):
        super().__init__(lambda s: s[1] > 0, alpha=0.0, name="north")
        self.batches = []

    def score_batch(self, states):
        self.batches.append(len(states))
        return super().score_batch(states)


def make_venv(n=3):
    return DummyVecEnv([lambda: FoGWrapper(gym.make("sb3_fog/PointNav-v0", start_noise=0.0))] * n)


def test_one_batched_call_per_step_with_stride():
    score = BatchCounter()
    venv = VecStateScoring(make_venv(3), score, score_every=4)
    venv.reset()
    up = np.tile([0.0, 1.0], (3, 1)).astype(np.float32)
    scores = []
    for _ in range(9):
        infos = venv.step(up)[3]
        scores.append([info["score"] for info in infos])
    assert score.batches == [3, 3, 3]  # steps 0, 4, 8: all three envs at once
    assert all(row == [1.0, 1.0, 1.0] for row in scores)


def test_scores_reached_states_and_restarts_stride_after_done():
    score = BatchCounter()
    venv = VecStateScoring(make_venv(2), score, score_every=100)
    venv.reset()
    down = np.tile([0.0, -1.0], (2, 1)).astype(np.float32)
    for _ in range(50):  # episodes of 50 steps: the last step is done and restarts the stride
        _, _, dones, infos = venv.step(down)
        assert [info["score"] for info in infos] == [0.0, 0.0]
    assert dones.all() and score.batches == [2]
    venv.step(down)
    assert score.batches == [2, 2]  # the new episode's first state is scored


def test_needs_fog_wrapped_envs():
    venv = VecStateScoring(DummyVecEnv([lambda: gym.make("sb3_fog/PointNav-v0")]), BatchCounter())
    venv.reset()
    with pytest.raises(KeyError, match="FoGWrapper"):
        venv.step(np.zeros((1, 2), dtype=np.float32))
    with pytest.raises(ValueError, match="score_every"):
        VecStateScoring(make_venv(1), BatchCounter(), score_every=0)


def test_score_key_names_the_scored_info_entry():
    venv = VecStateScoring(make_venv(1), BatchCounter(), score_key="frames")
    venv.reset()
    with pytest.raises(KeyError, match="info\\['frames'\\].*puts 'frames' in info"):
        venv.step(np.zeros((1, 2), dtype=np.float32))


def test_a_ready_score_reads_the_envs_layout_or_refuses_it():
    # Gymnasium's HalfCheetah-v5 keeps no x: the pitch is obs[1] of info["state"]; Ant-v5 keeps no y at all.
    cheetahs = DummyVecEnv([lambda: FoGWrapper(gym.make("HalfCheetah-v5"), intrinsic_reward=False)] * 2)
    venv = VecStateScoring(cheetahs, halfcheetah_not_flipped())
    assert venv.score.coordinates.indices["pitch"] == 1
    venv.reset()
    for env in cheetahs.envs:
        qpos = env.unwrapped.init_qpos.copy()
        qpos[2] = np.pi  # upside down
        env.unwrapped.set_state(qpos, env.unwrapped.init_qvel.copy())
    assert [info["score"] for info in venv.step(np.zeros((2, 6), dtype=np.float32))[3]] == [0.0, 0.0]
    with pytest.raises(ValueError, match="'ant_north' reads the y.*Ant-v5"):
        VecStateScoring(DummyVecEnv([lambda: FoGWrapper(gym.make("Ant-v5"), intrinsic_reward=False)]), ant_north())
