"""SkillEnv: the env side of every skill method, with no phi."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from sb3_fog import FoGWrapper
from sb3_fog.envs.statistics import StateStatistics
from sb3_fog.scores import point_north
from sb3_fog.skills import DiscreteSkills
from sb3_fog.wrappers import SkillEnv


def test_passes_the_env_checkers_and_holds_no_phi():
    env = SkillEnv(gym.make("sb3_fog/PointNav-v0"), skill_dim=3)
    gym_check_env(env, skip_render_check=True)
    sb3_check_env(SkillEnv(gym.make("sb3_fog/PointNav-v0"), skill_dim=3, discrete=True), warn=False)
    with pytest.raises(AttributeError):
        env.get_wrapper_attr("phi")


def test_keeps_the_task_reward_and_scores_the_raw_state():
    env = SkillEnv(
        gym.make("sb3_fog/PointNav-v0"),
        skill_dim=2,
        score=point_north(alpha=0.25),
        state_normalization=StateStatistics((0.0, 0.0), (2.0, 2.0)),
    )
    env.reset(seed=0)
    obs, reward, _, _, info = env.step(np.array([0.0, -1.0], dtype=np.float32))
    assert reward == info["task_reward"]  # the env's own reward passes through
    assert info["state"][1] < 0 and info["score"] == 0.25  # scored on the raw state, in the south
    np.testing.assert_allclose(obs[:2], info["state"] / 2.0)  # the observation is normalised


def test_gives_the_same_observations_and_infos_as_a_fog_wrapper():
    def rollout(env):
        env.set_skill(np.array([0.6, 0.8]))
        observations = [env.reset(seed=1)[0]]
        infos = []
        for _ in range(5):
            obs, _, _, _, info = env.step(np.array([0.3, 0.2], dtype=np.float32))
            observations.append(obs)
            infos.append({key: info[key] for key in ("state", "skill", "score", "task_reward")})
        return np.stack(observations), infos

    make = dict(skill_dim=2, score=point_north(), state_normalization={"mean": [0.0, 1.0], "std": [2.0, 2.0]})
    skill_obs, skill_infos = rollout(SkillEnv(gym.make("sb3_fog/PointNav-v0"), **make))
    fog_obs, fog_infos = rollout(FoGWrapper(gym.make("sb3_fog/PointNav-v0"), phi_net_arch=(8,), **make))
    np.testing.assert_array_equal(skill_obs, fog_obs)
    for a, b in zip(skill_infos, fog_infos):
        assert a.keys() == b.keys() and all(np.array_equal(a[key], b[key]) for key in a)


def test_spec_rebuilds_the_stack_and_goes_to_json():
    from gymnasium.envs.registration import EnvSpec

    env = SkillEnv(
        gym.make("sb3_fog/PointNav-v0"), skills=DiscreteSkills(3), state_normalization=StateStatistics((0.0, 1.0), (2.0, 4.0))
    )
    assert [wrapper.name for wrapper in env.spec.additional_wrappers] == ["SkillEnv"]
    rebuilt = gym.make(EnvSpec.from_json(env.spec.to_json()))
    assert rebuilt.observation_space == env.observation_space
    assert rebuilt.get_wrapper_attr("skill_space") == env.skill_space
    assert rebuilt.get_wrapper_attr("state_normalization") == env.state_normalization


def test_reports_what_methods_and_evaluation_ask_for():
    env = SkillEnv(gym.make("sb3_fog/PointNav-v0", max_episode_steps=30), skill_dim=4)
    assert env.max_episode_steps == 30 and env.state_dim == 2 and env.state_shape == (2,)
    assert env.state_normalization is None and env.skill_space.dim == 4 and env.score is None


def test_careless_inputs_are_refused_with_the_fix():
    with pytest.raises(TypeError, match="FlattenObservation"):
        SkillEnv(_dict_env())
    with pytest.raises(ValueError, match="'preset', a StateStatistics or None"):
        SkillEnv(gym.make("sb3_fog/PointNav-v0"), state_normalization="running")
    with pytest.raises(ValueError, match="'mean' and 'std'"):
        SkillEnv(gym.make("sb3_fog/PointNav-v0"), state_normalization={"mean": [0.0, 0.0], "sd": [1.0, 1.0]})
    with pytest.raises(TypeError, match="Score"):
        SkillEnv(gym.make("sb3_fog/PointNav-v0"), score=lambda state: 1.0)


def _dict_env():
    from gymnasium import spaces

    class DictEnv(gym.Env):
        observation_space = spaces.Dict({"a": spaces.Box(-1, 1, (2,))})
        action_space = spaces.Box(-1, 1, (2,))

    return DictEnv()


def test_a_method_trains_and_is_evaluated_on_skill_envs_alone(tmp_path):
    from sb3_fog import METRA, evaluate_skills
    from sb3_fog.evaluation.callbacks import SkillEvaluationCallback

    env = SkillEnv(gym.make("sb3_fog/PointNav-v0", max_episode_steps=20), skill_dim=2, score=point_north())
    eval_env = SkillEnv(gym.make("sb3_fog/PointNav-v0", max_episode_steps=20), skill_dim=2, score=point_north())
    model = METRA(
        "MlpPolicy",
        env,
        learning_starts=40,
        batch_size=16,
        gradient_steps=1,
        train_freq=(20, "step"),
        policy_kwargs={"net_arch": [16]},
        phi_net_arch=(16,),
        seed=0,
    )
    callback = SkillEvaluationCallback(eval_env, eval_freq=40, n_skills=2, log_dir=tmp_path)
    model.learn(80, callback=callback)
    assert callback.last_evaluation is not None and model.num_timesteps == 80
    result = evaluate_skills(model, eval_env, n_skills=3)
    assert len(result.trajectories) == 3 and result.mean_score is not None
