import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3 import SAC
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from sb3_fog import FoGWrapper
from sb3_fog.scores import halfcheetah_not_flipped, point_north


@pytest.mark.parametrize("env_id", ["sb3_fog/PointNav-v0", "sb3_fog/HalfCheetah-v0", "sb3_fog/Ant-v0"])
def test_passes_gymnasium_and_sb3_env_checkers(env_id):
    env = FoGWrapper(gym.make(env_id), skill_dim=4, phi_net_arch=(16,))
    gym_check_env(env, skip_render_check=True)
    sb3_check_env(FoGWrapper(gym.make(env_id), skill_dim=4, discrete=True, phi_net_arch=(16,)), warn=False)


def test_info_carries_state_skill_score_and_task_reward():
    env = FoGWrapper(gym.make("sb3_fog/HalfCheetah-v0"), skill_dim=4, score=halfcheetah_not_flipped(), phi_net_arch=(16,))
    obs, info = env.reset(seed=0)
    assert obs.shape == (22,) and info["state"].shape == (18,)
    _, reward, _, _, info = env.step(env.action_space.sample())
    assert {"state", "skill", "score", "task_reward", "skill_reward"} <= set(info)
    assert info["task_reward"] != 0.0  # HalfCheetah's run reward, kept aside
    assert reward == pytest.approx(info["score"] * info["skill_reward"], rel=1e-6)


def test_stock_sac_learns_with_online_phi():
    env = FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, score=point_north(), phi_learning_starts=64,
                     phi_batch_size=64, phi_net_arch=(32,), seed=0)
    before = [p.detach().clone() for p in env.phi.parameters()]
    model = SAC("MlpPolicy", env, learning_starts=64, batch_size=64, policy_kwargs={"net_arch": [32]}, seed=0)
    model.learn(300)
    assert model.num_timesteps == 300
    assert env.last_phi_stats and env.memory.size == 300
    assert any(not np.array_equal(a.numpy(), b.detach().numpy()) for a, b in zip(before, env.phi.parameters()))
    # the rewards SAC stored are FoG rewards: 0 wherever the reached state was in the south
    stored = model.replay_buffer.rewards[:300, 0]
    south = model.replay_buffer.next_observations[:300, 0, 1] <= 0
    assert south.any() and np.all(stored[south] == 0.0)


def test_set_skill_reaches_the_skill_observation():
    env = FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=3, discrete=True)
    env.set_skill(np.eye(3)[1])
    assert env.reset()[0][2:].tolist() == [0.0, 1.0, 0.0]
    assert env.skill_space.dim == 3 and env.state_dim == 2


def test_without_intrinsic_reward_gives_the_training_observation_and_the_task_reward():
    def make(constructor, **kwargs):
        return constructor(gym.make("sb3_fog/HalfCheetah-v0"), skill_dim=2, score=halfcheetah_not_flipped(),
                           state_normalization="preset", **kwargs)

    trained = make(FoGWrapper, phi_net_arch=(16,))
    rollout = make(FoGWrapper, intrinsic_reward=False)
    skill = np.array([0.6, 0.8])
    trained.set_skill(skill)
    rollout.set_skill(skill)
    obs_a, _ = trained.reset(seed=3)
    obs_b, _ = rollout.reset(seed=3)
    np.testing.assert_array_equal(obs_a, obs_b)  # normalised state, then the skill
    action = np.full(6, 0.5, dtype=np.float32)
    step_a, reward_a, *_, info_a = trained.step(action)
    step_b, reward_b, *_, info_b = rollout.step(action)
    np.testing.assert_array_equal(step_a, step_b)
    np.testing.assert_array_equal(info_a["state"], info_b["state"])
    assert info_b["score"] == info_a["score"] == 1.0
    # The env's own reward passes through (what SB3's Monitor logs as the return); phi is untouched.
    assert reward_a != reward_b == info_b["task_reward"] == info_a["task_reward"] != 0.0
    assert not rollout.train_phi and rollout.memory is None
    assert rollout.state_normalization == trained.state_normalization is not None
    assert rollout.phi is None and trained.phi is not None  # a rollout env builds no phi it would never read


def test_spec_rebuilds_the_same_stack_and_goes_to_json():
    from gymnasium.envs.registration import EnvSpec

    from sb3_fog.envs.statistics import StateStatistics

    env = FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, state_normalization=StateStatistics((0.0, 1.0), (2.0, 4.0)))
    # only FoGWrapper itself on top of the base env's spec: it builds its inner wrappers again
    assert [wrapper.name for wrapper in env.spec.additional_wrappers] == ["FoGWrapper"]
    rebuilt = gym.make(env.spec)
    assert rebuilt.observation_space == env.observation_space and rebuilt.observation_space.shape == (4,)
    assert rebuilt.get_wrapper_attr("state_normalization") == env.state_normalization
    from_json = gym.make(EnvSpec.from_json(env.spec.to_json()))
    assert from_json.observation_space == env.observation_space
    assert from_json.get_wrapper_attr("skill_space") == env.skill_space


def test_spec_with_a_score_rebuilds_but_is_not_json():
    env = FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=3, discrete=True, score=point_north())
    rebuilt = gym.make(env.spec)
    assert rebuilt.get_wrapper_attr("skill_space") == env.skill_space
    assert rebuilt.observation_space == env.observation_space
    with pytest.raises(TypeError, match="StateScore"):
        env.spec.to_json()


def test_state_normalization_as_a_mapping_is_checked():
    with pytest.raises(ValueError, match="'mean' and 'std'"):
        FoGWrapper(gym.make("sb3_fog/PointNav-v0"), state_normalization={"mean": [0.0, 0.0]})
    with pytest.raises(ValueError, match="finite"):
        FoGWrapper(gym.make("sb3_fog/PointNav-v0"), state_normalization={"mean": [0.0, 0.0], "std": [0.0, 1.0]})


def stock_single_run(torch_seed):
    """SAC(seed=0) on one FoGWrapper built without a seed, after torch was left in another state."""
    import torch as th

    th.manual_seed(torch_seed)  # what ran before: the wrapper's phi is built from this state
    env = FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, score=point_north(alpha=0.0), phi_net_arch=(16,),
                     phi_learning_starts=64, phi_batch_size=32)
    model = SAC("MlpPolicy", env, learning_starts=64, batch_size=32, policy_kwargs={"net_arch": [16]}, seed=0)
    model.learn(200)
    return env.phi, model


def test_sac_seed_repeats_a_stock_run_whatever_torch_held_before():
    import torch as th

    phi_a, model_a = stock_single_run(1)
    phi_b, model_b = stock_single_run(2)
    assert phi_a.lambda_value != 30.0  # phi was trained
    for a, b in zip(phi_a.state_dict().values(), phi_b.state_dict().values()):
        assert th.equal(a, b)
    for a, b in zip(model_a.policy.state_dict().values(), model_b.policy.state_dict().values()):
        assert th.equal(a, b)


def test_an_explicit_seed_fixes_phi_at_construction():
    import torch as th

    def built(torch_seed, seed):
        th.manual_seed(torch_seed)
        return FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, phi_net_arch=(8,), seed=seed).phi

    same = built(1, seed=3), built(2, seed=3)
    assert all(th.equal(a, b) for a, b in zip(same[0].state_dict().values(), same[1].state_dict().values()))
    other = built(1, seed=4)
    assert not th.equal(same[0].net[0].weight, other.net[0].weight)
    # the global generator is left as it was: the wrapper's seed does not reseed the user's torch
    th.manual_seed(5)
    expected = th.rand(1)
    th.manual_seed(5)
    built(5, seed=3)
    assert th.equal(th.rand(1), expected)


def test_rollout_env_has_no_phi_and_refuses_a_reward_it_cannot_compute():
    env = FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, intrinsic_reward=False)
    assert env.phi is None and env.trainer is None
    with pytest.raises(ValueError, match="no phi"):
        env.set_intrinsic_reward(True)
    with pytest.raises(ValueError, match="no phi"):
        env.set_phi_training(True)


def test_is_the_stack_of_a_skill_env_and_the_reward():
    from sb3_fog.wrappers import IntrinsicReward, SkillEnv

    env = FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, phi_net_arch=(8,))
    assert isinstance(env, IntrinsicReward) and isinstance(env.env, SkillEnv)
    assert env.skill_env.skill_space is env.skill_space


def test_metra_switches_a_fog_wrapper_to_the_task_reward():
    from sb3_fog import METRA

    env = FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, phi_net_arch=(8,))
    METRA("MlpPolicy", env, learning_starts=10, policy_kwargs={"net_arch": [8]}, phi_net_arch=(8,))
    assert not env.intrinsic_reward
    env.reset(seed=0)
    _, reward, *_, info = env.step(np.zeros(2, dtype=np.float32))
    assert reward == info["task_reward"] and "skill_reward" not in info
