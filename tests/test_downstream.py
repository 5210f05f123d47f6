import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import SAC

from sb3_fog.applications.downstream import GoalReaching, SkillSelection
from sb3_fog.skills import ContinuousSkills, DiscreteSkills


class RecordingSkillPolicy:
    """A 'skill policy' that moves the point along its skill and records what it was asked."""

    def __init__(self, skills):
        self.skill_space = skills
        self.calls = []

    def predict(self, observation, deterministic=True):
        skill = observation[-self.skill_space.dim :]
        self.calls.append(skill.copy())
        self.states = getattr(self, "states", []) + [observation[: -self.skill_space.dim].copy()]
        direction = skill[:2] if len(skill) >= 2 else np.array([skill[0], 0.0])
        return direction.astype(np.float32), None


def point_task(**kwargs):
    return GoalReaching(gym.make("sb3_fog/PointNav-v0", start_noise=0.0), **kwargs)


def test_skills_change_only_every_k_steps():
    policy = RecordingSkillPolicy(ContinuousSkills(2))
    env = SkillSelection(point_task(low=20.0, high=30.0), policy, every=5)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (5,) and obs[-1] == 1.0  # [x, y, goal x, goal y, time left]
    for action in ([1.0, 0.0], [0.0, 3.0], [-1.0, -1.0]):
        env.step(np.array(action, dtype=np.float32))
    calls = np.array(policy.calls)
    assert len(calls) == 15
    for block, expected in enumerate(([1, 0], [0, 1], [-0.7071, -0.7071])):
        np.testing.assert_allclose(calls[5 * block : 5 * block + 5], np.tile(expected, (5, 1)), atol=1e-4)


def test_goal_reward_and_discrete_selection():
    policy = RecordingSkillPolicy(DiscreteSkills(3))
    env = SkillSelection(point_task(low=3.0, high=3.0 + 1e-6, radius=0.5), policy, every=2)
    env.reset(seed=0)
    # the argmax picks skill 0, one-hot (1, 0, 0): it moves along +x only, so the goal at (3, 3) is not reached
    _, reward, terminated, _, info = env.step(np.array([5.0, -1.0, 0.0], dtype=np.float32))
    assert reward == 0.0 and not terminated and info["skill"].tolist() == [1.0, 0.0, 0.0]
    with pytest.raises(ValueError, match="low < high"):
        point_task(low=1.0, high=1.0)


def test_reaching_the_goal_pays_10_and_ends():
    env = point_task(low=2.0, high=2.0 + 1e-6, radius=0.5)
    env.reset(seed=0)
    rewards = [env.step(np.array([1.0, 1.0], dtype=np.float32))[1:3] for _ in range(2)]
    assert rewards == [(0.0, False), (10.0, True)]


def test_a_sac_controller_trains_on_frozen_skills():
    env = SkillSelection(point_task(low=-5.0, high=5.0), RecordingSkillPolicy(ContinuousSkills(2)), every=10)
    controller = SAC("MlpPolicy", env, learning_starts=10, batch_size=16, policy_kwargs={"net_arch": [16]}, seed=0)
    controller.learn(40)
    assert controller.num_timesteps == 40


def test_the_skill_policy_sees_states_normalised_as_in_its_training():
    from sb3_fog.envs.statistics import StateStatistics

    policy = RecordingSkillPolicy(ContinuousSkills(2))
    policy.state_normalization = StateStatistics(mean=(1.0, 2.0), std=(2.0, 4.0))
    env = SkillSelection(point_task(low=20.0, high=30.0), policy, every=1)
    obs, _ = env.reset(seed=0)
    env.step(np.array([1.0, 0.0], dtype=np.float32))
    np.testing.assert_allclose(policy.states[0], (obs[:2] - [1.0, 2.0]) / [2.0, 4.0], rtol=1e-6)
    assert obs.shape == (5,)  # the controller sees the raw state, the goal and the time left


def test_the_time_left_counts_env_steps_and_its_limit_ends_the_task():
    policy = RecordingSkillPolicy(ContinuousSkills(2))
    env = SkillSelection(point_task(low=20.0, high=30.0), policy, every=20)  # PointNav: 50 steps an episode
    env.reset(seed=0)
    steps = [env.step(np.array([0.0, 1.0], dtype=np.float32)) for _ in range(3)]
    assert [round(float(obs[-1]), 6) for obs, *_ in steps] == [0.6, 0.2, 0.0]  # the last choice ran 10 steps
    assert [(terminated, truncated) for _, _, terminated, truncated, _ in steps] == [(False, False)] * 2 + [(True, False)]
    assert steps[-1][-1]["time_limit"] and len(policy.calls) == 50
    assert env.reset(seed=1)[0][-1] == 1.0

    paper = SkillSelection(point_task(low=20.0, high=30.0), policy, every=25, time_left=False)
    obs, _ = paper.reset(seed=0)
    assert obs.shape == (4,)  # [state, goal]
    ends = [paper.step(np.array([0.0, 1.0], dtype=np.float32))[2:4] for _ in range(2)]
    assert ends == [(False, False), (False, True)]  # a truncation, as the env gave it

    untimed = GoalReaching(gym.make("sb3_fog/PointNav-v0", max_episode_steps=None).unwrapped)
    with pytest.raises(ValueError, match="max_episode_steps"):
        SkillSelection(untimed, policy)
    assert SkillSelection(untimed, policy, max_episode_steps=100).observation_space.shape == (5,)
