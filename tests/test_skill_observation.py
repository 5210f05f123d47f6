import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env

from sb3_fog.skills import ContinuousSkills, DiscreteSkills
from sb3_fog.wrappers import SkillObservation


def test_skill_is_appended_and_drawn_per_episode():
    env = SkillObservation(gym.make("sb3_fog/PointNav-v0"), ContinuousSkills(3))
    obs, info = env.reset(seed=1)
    assert obs.shape == (5,) and env.observation_space.contains(obs)
    np.testing.assert_array_equal(obs[:2], info["state"])
    np.testing.assert_array_equal(obs[2:], info["skill"])
    first = info["skill"].copy()
    obs, _, _, _, info = env.step(env.action_space.sample())
    np.testing.assert_array_equal(obs[2:], first)  # fixed within the episode
    skills = {tuple(env.reset()[1]["skill"].round(6)) for _ in range(5)}
    assert len(skills) == 5


def test_same_seed_same_skill():
    env = SkillObservation(gym.make("sb3_fog/PointNav-v0"), DiscreteSkills(8))
    a = [env.reset(seed=3)[0] for _ in range(2)]
    np.testing.assert_array_equal(a[0], a[1])


def test_set_skill_fixes_the_skill_until_cleared():
    env = SkillObservation(gym.make("sb3_fog/PointNav-v0"), DiscreteSkills(4))
    env.set_skill(np.eye(4)[2])
    for _ in range(3):
        assert env.reset()[1]["skill"].argmax() == 2
    env.set_skill(None)
    assert len({int(env.reset()[1]["skill"].argmax()) for _ in range(30)}) > 1
    with pytest.raises(ValueError, match="one-hot"):
        env.set_skill(np.ones(4))


def test_passes_gymnasium_env_checker():
    gym_check_env(SkillObservation(gym.make("sb3_fog/PointNav-v0"), ContinuousSkills(2)), skip_render_check=True)


@pytest.mark.parametrize(
    ("space", "message"),
    [
        (gym.spaces.Discrete(4), "needs a Box observation"),
        (gym.spaces.Box(0, 1, (8, 8, 3), np.float32), "uint8, channels last"),
        (gym.spaces.Box(0, 255, (3, 8, 8), np.uint8), "uint8, channels last"),
        (gym.spaces.Box(-1, 1, (4, 4)), "1-D Box"),
        (gym.spaces.Dict({"a": gym.spaces.Box(-1, 1, (2,))}), "FlattenObservation"),
    ],
)
def test_unsupported_observation_spaces_raise_clear_errors(space, message):
    class Env(gym.Env):
        observation_space = space
        action_space = gym.spaces.Box(-1, 1, (1,))

    with pytest.raises(TypeError, match=message):
        SkillObservation(Env(), ContinuousSkills(2))
