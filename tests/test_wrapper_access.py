"""sb3_fog.wrappers.access: typed readers of a skill env's wrappers, for gym envs and VecEnvs."""

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.env_util import make_vec_env

from sb3_fog import FoGWrapper
from sb3_fog.skills import ContinuousSkills, DiscreteSkills
from sb3_fog.wrappers import SkillEnv, SkillFreeObservation
from sb3_fog.wrappers.access import (
    computes_intrinsic_reward,
    intrinsic_reward_of,
    is_skill_env,
    pass_task_reward,
    set_skill,
    skill_space_of,
    state_shape_of,
)


def point(**kwargs):
    return SkillEnv(gym.make("sb3_fog/PointNav-v0"), **kwargs)


def test_reads_through_other_wrappers_and_vec_envs():
    env = SkillFreeObservation(point(skill_dim=3), gym.make("sb3_fog/PointNav-v0").observation_space)
    assert skill_space_of(env) == ContinuousSkills(3) and state_shape_of(env) == (2,) and is_skill_env(env)
    venv = make_vec_env(lambda: point(skill_dim=3), n_envs=2)
    assert skill_space_of(venv) == ContinuousSkills(3) and is_skill_env(venv)
    set_skill(env, np.array([0.0, 0.0, 1.0]))
    assert env.reset(seed=0)[1]["skill"].tolist() == [0.0, 0.0, 1.0]


def test_a_plain_env_is_refused_with_the_fix():
    plain = gym.make("sb3_fog/PointNav-v0")
    assert not is_skill_env(plain) and not is_skill_env(make_vec_env("sb3_fog/PointNav-v0", n_envs=1))
    with pytest.raises(TypeError, match="SkillEnv"):
        skill_space_of(plain)
    with pytest.raises(TypeError, match="SkillEnv"):
        skill_space_of(make_vec_env("sb3_fog/PointNav-v0", n_envs=1))


def test_envs_with_different_skills_are_refused():
    makers = iter([lambda: point(skill_dim=2), lambda: point(skills=DiscreteSkills(2))])
    venv = make_vec_env(lambda: next(makers)(), n_envs=2)
    with pytest.raises(ValueError, match="share one skill space"):
        skill_space_of(venv)


def test_pass_task_reward_switches_only_reward_layers_off():
    fog = FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, phi_net_arch=(8,))
    assert computes_intrinsic_reward(fog) and intrinsic_reward_of(fog) is fog
    pass_task_reward(fog)
    assert not computes_intrinsic_reward(fog)
    skill_only = point(skill_dim=2)
    pass_task_reward(skill_only)  # nothing to switch off: left as it is
    assert intrinsic_reward_of(skill_only) is None and not computes_intrinsic_reward(skill_only)
    makers = iter([lambda: FoGWrapper(gym.make("sb3_fog/PointNav-v0"), phi_net_arch=(8,)), lambda: point()])
    venv = make_vec_env(lambda: next(makers)(), n_envs=2)
    assert not computes_intrinsic_reward(venv)  # not every env computes it
    pass_task_reward(venv)
    assert venv.get_attr("intrinsic_reward", indices=[0]) == [False]
