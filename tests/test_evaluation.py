import gymnasium as gym
import numpy as np
import pytest

from sb3_fog import FoGWrapper, evaluate_skills, rollout_skills
from sb3_fog.scores import point_north


class GoAlongSkill:
    """A 'policy' that moves along its skill: the perfect METRA skill on the point env."""

    def predict(self, obs, deterministic=True):
        return obs[2:].astype(np.float32), None


def test_perfect_skills_cover_much_more_than_random_actions():
    env = FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2)
    perfect = evaluate_skills(GoAlongSkill(), env, n_skills=48, region=lambda c: c[:, 1] > 0)
    random = evaluate_skills(None, env, n_skills=48, region=lambda c: c[:, 1] > 0)
    assert perfect.state_coverage > 3 * random.state_coverage
    assert 0.3 < perfect.region_share < 0.7  # unit skills point everywhere
    assert perfect.flip_percentage is None and perfect.mean_episode_length == 50
    assert set(perfect.metrics()) == {
        "state_coverage",
        "region_share",
        "region_state_share",
        "mean_score",
        "mean_episode_length",
    }
    assert 0.3 < perfect.metrics()["region_state_share"] < 0.7


def test_rollouts_use_the_given_skills_and_record_states_and_scores():
    env = FoGWrapper(gym.make("sb3_fog/PointNav-v0", start_noise=0.0), skill_dim=2, score=point_north())
    skills = np.array([[0.0, 1.0], [0.0, -1.0]], dtype=np.float32)
    north, south = rollout_skills(GoAlongSkill(), env, skills)
    assert north.states.shape == (51, 2) and north.states[-1, 1] == 50.0
    assert north.scores.min() == 1.0 and south.scores.max() == 0.0
    # the wrapper draws skills again after evaluation
    assert len({tuple(env.reset()[0][2:].round(5)) for _ in range(3)}) == 3


def test_same_seed_same_evaluation():
    env = FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2)
    a = evaluate_skills(None, env, n_skills=4, seed=3)
    b = evaluate_skills(None, env, n_skills=4, seed=3)
    np.testing.assert_array_equal(a.trajectories[2].states, b.trajectories[2].states)


def test_an_eval_env_normalised_unlike_the_model_is_refused(tmp_path):
    from conftest import tiny_fog
    from stable_baselines3 import SAC

    from sb3_fog.envs.statistics import StateStatistics
    from sb3_fog.evaluation.callbacks import SkillEvaluationCallback

    statistics = StateStatistics((0.0, 0.0), (2.0, 2.0))

    def point(normalization=None):
        return FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, state_normalization=normalization, phi_net_arch=(8,))

    model = tiny_fog(point(statistics))
    with pytest.raises(ValueError, match="feeds the policy raw states, but the model was trained on states normalised"):
        evaluate_skills(model, point(), n_skills=2)
    with pytest.raises(ValueError, match="FoGWrapper\\(state_normalization=...\\)"):
        model.learn(10, callback=SkillEvaluationCallback(point(), log_dir=tmp_path))
    assert evaluate_skills(model, point(statistics), n_skills=2).state_coverage > 0
    # a stock model is compared with its training env
    stock = SAC("MlpPolicy", point(), learning_starts=10, policy_kwargs={"net_arch": [8]})
    with pytest.raises(ValueError, match="feeds the policy states normalised"):
        evaluate_skills(stock, point(statistics), n_skills=2)
    evaluate_skills(None, point(statistics), n_skills=2)  # random actions: nothing to compare
