import gymnasium as gym
import numpy as np
import pytest

from sb3_fog import FRSAC
from sb3_fog.scores import StateScore, point_north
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


def test_fr_sac_on_frames_uses_metras_cnn_in_every_network():
    # the paper's FR-SAC is the FoG code with one skill: METRA's CNN, not SB3's NatureCNN
    from test_pixel_fog import MovingSquare

    from sb3_fog.metra.policies import MetraCnnPolicy
    from sb3_fog.networks import MetraCNN

    env = ScoreReward(MovingSquare(episode_length=10), StateScore(lambda frames: frames.mean() > 0.0, alpha=0.0))
    model = FRSAC("CnnPolicy", env, learning_starts=20, batch_size=8, gradient_steps=2, buffer_size=200,
                  policy_kwargs={"net_arch": [16]}, device="cpu", seed=0)
    assert isinstance(model.policy, MetraCnnPolicy)
    encoders = [model.actor.features_extractor, model.critic.features_extractor, *model.critic.extra_extractors]
    assert all(isinstance(encoder.cnn, MetraCNN) for encoder in encoders)
    assert len({id(encoder) for encoder in encoders}) == 3  # one per network, as METRA's
    model.learn(40)
    assert model._n_updates == 2  # SB3 finishes the 8 trajectories (80 steps) it began: one training of 2 steps


def test_fr_sac_trains_on_metras_schedule_with_metras_last_step_and_warm_up(monkeypatch):
    env = ScoreReward(gym.make("sb3_fog/PointNav-v0"), point_north())
    model = FRSAC("MlpPolicy", env, policy_kwargs={"net_arch": [16]}, device="cpu", seed=0)
    assert (model.train_freq.frequency, model.train_freq.unit.value, model.gradient_steps) == (8, "episode", 50)
    assert model.learning_starts == 10_000 and model.sample_policy_at_warmup
    # the last transition of a trajectory is terminal (METRA's code): SB3's timeout handling is off
    assert model.replay_buffer.handle_timeout_termination is False
    marker = np.array([0.123, -0.456], dtype=np.float32)
    monkeypatch.setattr(model, "predict", lambda obs, state=None, episode_start=None, deterministic=False: (np.tile(marker, (len(obs), 1)), None))
    model.learn(100)
    np.testing.assert_allclose(model.replay_buffer.actions[:100, 0], np.tile(marker, (100, 1)), rtol=1e-5)  # no uniform actions
    dones = model.replay_buffer.dones[:100, 0]
    assert dones.tolist() == [float(step % 50 == 49) for step in range(100)]  # PointNav's 50-step time limit
    old = FRSAC("MlpPolicy", env, sample_policy_at_warmup=False, terminal_on_timeout=False, policy_kwargs={"net_arch": [16]},
                device="cpu")
    assert old.replay_buffer.handle_timeout_termination is True and not old.sample_policy_at_warmup


def test_pixel_fr_sac_config_has_metras_schedule():
    from pathlib import Path

    from sb3_fog.experiments.loading import load_config

    configs = Path(__file__).parent.parent / "configs"
    fr_sac = load_config(configs / "pixel_cheetah_noflip_fr_sac.yaml", profile="paper")
    fog = load_config(configs / "pixel_cheetah_noflip.yaml", profile="paper")
    assert fr_sac.policy == "CnnPolicy" and FRSAC.policy_aliases["CnnPolicy"].__name__ == "MetraCnnPolicy"
    # METRA's epoch: 8 trajectories of 200 steps (FoG: 200 steps in each of 8 envs), then 200 gradient steps
    assert fr_sac.algo_kwargs["gradient_steps"] == fog.algo_kwargs["gradient_steps"] == 200
    assert list(fr_sac.algo_kwargs["train_freq"]) == [8, "episode"] and fr_sac.env.n_envs == 1
    assert list(fog.algo_kwargs["train_freq"]) == [200, "step"] and fog.env.n_envs == 8
    assert fr_sac.algo_kwargs["learning_starts"] == fog.algo_kwargs["learning_starts"]
