import gymnasium as gym
import numpy as np
import pytest
from conftest import every_state_desirable, tiny_fog

from sb3_fog import FoG, FoGWrapper
from sb3_fog.applications.saved_models import load_model
from sb3_fog.envs.statistics import STATE_STATISTICS, StateStatistics, compute_state_statistics, preset_statistics
from sb3_fog.scores import StateScore
from sb3_fog.skills import ContinuousSkills
from sb3_fog.wrappers import SkillObservation, StateNormalization

HALF = StateStatistics(mean=(1.0, -1.0), std=(2.0, 0.5))


def test_normalises_the_state_keeps_the_skill_and_the_raw_state():
    env = StateNormalization(SkillObservation(gym.make("sb3_fog/PointNav-v0"), ContinuousSkills(2)), HALF)
    obs, info = env.reset(seed=0)
    for _ in range(3):
        obs, _, _, _, info = env.step(env.action_space.sample())
        np.testing.assert_allclose(obs[:2], (info["state"] - np.array([1.0, -1.0])) / np.array([2.0, 0.5]), rtol=1e-6)
        np.testing.assert_array_equal(obs[2:], info["skill"])
    assert env.observation_space.contains(obs)


def test_observation_bounds_follow_the_normalisation():
    inner = SkillObservation(gym.make("sb3_fog/PointNav-v0"), ContinuousSkills(2))
    env = StateNormalization(inner, HALF)
    np.testing.assert_allclose(env.observation_space.high[:2], (inner.observation_space.high[:2] - [1.0, -1.0]) / [2.0, 0.5])
    np.testing.assert_array_equal(env.observation_space.high[2:], inner.observation_space.high[2:])


def test_bad_statistics_and_envs_are_refused():
    inner = SkillObservation(gym.make("sb3_fog/PointNav-v0"), ContinuousSkills(2))
    with pytest.raises(ValueError, match="3 dims but the states have 2"):
        StateNormalization(inner, StateStatistics((0.0,) * 3, (1.0,) * 3))
    with pytest.raises(ValueError, match="std > 0"):
        StateStatistics((0.0,), (0.0,))
    with pytest.raises(ValueError, match="mean has 1 dims but std has 2"):
        StateStatistics((0.0,), (1.0, 1.0))


def test_scores_see_the_raw_state():
    seen = []

    def record(state):
        seen.append(np.array(state, copy=True))
        return 1.0

    env = FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, score=StateScore(record), state_normalization=HALF)
    env.reset(seed=0)
    _, _, _, _, info = env.step(env.action_space.sample())
    np.testing.assert_array_equal(np.ravel(seen[-1]), info["state"])
    assert env.state_normalization == HALF


def test_preset_statistics_match_fresh_random_rollouts():
    # A small rerun of the computation behind the stored preset: the x position (random rollouts
    # barely move) and a joint velocity (large) land close to the stored values.
    fresh = compute_state_statistics("sb3_fog/HalfCheetah-v0", n_rollouts=40, rollout_length=50, seed=3)
    stored = preset_statistics("sb3_fog/HalfCheetah-v0")
    assert fresh.dim == stored.dim == 18
    np.testing.assert_allclose(fresh.std, stored.std, rtol=0.35)
    assert {"sb3_fog/HalfCheetah-v0", "sb3_fog/Ant-v0"} <= set(STATE_STATISTICS)
    with pytest.raises(KeyError, match="no preset state statistics"):
        FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, state_normalization="preset")
    with pytest.raises(ValueError, match="'preset', a StateStatistics or None"):
        FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, state_normalization="running")


def test_the_model_saves_its_statistics_and_refuses_another_env(tmp_path):
    env = FoGWrapper(
        gym.make("sb3_fog/PointNav-v0"),
        skill_dim=2,
        state_normalization=HALF,
        phi_net_arch=(8,),
        score=every_state_desirable(),
    )
    model = tiny_fog(env).learn(100)
    assert model.state_normalization == HALF
    model.save(tmp_path / "model.zip")
    loaded = load_model(tmp_path / "model.zip")
    assert isinstance(loaded, FoG) and loaded.state_normalization == HALF
    with pytest.raises(ValueError, match="normalises states with None"):
        loaded.set_env(FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, phi_net_arch=(8,)))


def test_evaluation_of_a_file_without_statistics_takes_the_preset(tmp_path):
    from sb3_fog.applications.saved_models import evaluate_saved_model

    env = FoGWrapper(
        gym.make("sb3_fog/HalfCheetah-v0", max_episode_steps=20),
        skill_dim=2,
        state_normalization="preset",
        phi_net_arch=(8,),
        score=every_state_desirable(),
    )
    model = tiny_fog(env).learn(100)
    model.save(tmp_path / "new.zip")
    del model.state_normalization  # as in files saved before the model kept its statistics
    model.save(tmp_path / "old.zip")
    common = {"env_id": "sb3_fog/HalfCheetah-v0", "n_skills": 3, "video_skills": 0, "max_episode_steps": 20}
    new = evaluate_saved_model(tmp_path / "new.zip", out_dir=tmp_path / "a", **common)
    old_as_preset = evaluate_saved_model(tmp_path / "old.zip", out_dir=tmp_path / "b", state_normalization="preset", **common)
    assert new["metrics"] == old_as_preset["metrics"]
    assert new["settings"]["state_normalization"] is not None
    other = FoGWrapper(
        gym.make("sb3_fog/HalfCheetah-v0", max_episode_steps=20),
        skill_dim=2,
        phi_net_arch=(8,),
        state_normalization=StateStatistics((0.0,) * 18, (2.0,) * 18),
        score=every_state_desirable(),
    )
    tiny_fog(other).learn(100).save(tmp_path / "other.zip")
    with pytest.raises(ValueError, match="other state statistics"):
        evaluate_saved_model(tmp_path / "other.zip", out_dir=tmp_path / "c", state_normalization="preset", **common)


def test_load_with_an_env_checks_its_normalisation_as_set_env_does(tmp_path):
    # A preset-trained model loaded onto raw states would train on them without a word (SB3's load
    # attaches the env without set_env); load must refuse it, and still work without an env.
    def cheetah(state_normalization):
        return FoGWrapper(
            gym.make("sb3_fog/HalfCheetah-v0", max_episode_steps=20),
            skill_dim=2,
            state_normalization=state_normalization,
            phi_net_arch=(8,),
        )

    tiny_fog(cheetah("preset")).save(tmp_path / "preset.zip")
    with pytest.raises(ValueError, match="the model was trained with StateStatistics"):
        FoG.load(tmp_path / "preset.zip", env=cheetah(None), device="cpu")
    assert FoG.load(tmp_path / "preset.zip", device="cpu").state_normalization == preset_statistics("sb3_fog/HalfCheetah-v0")
    same = FoG.load(tmp_path / "preset.zip", env=cheetah("preset"), device="cpu")
    assert same.state_normalization == preset_statistics("sb3_fog/HalfCheetah-v0") and same.get_env() is not None
    tiny_fog(cheetah(None)).save(tmp_path / "raw.zip")
    with pytest.raises(ValueError, match="normalises states with StateStatistics"):
        FoG.load(tmp_path / "raw.zip", env=cheetah("preset"), device="cpu")
