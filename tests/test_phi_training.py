"""PhiTrainingCallback: one phi per stock-SB3 run, saved with the model, read frozen by evaluation envs."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from stable_baselines3 import SAC
from stable_baselines3.common.callbacks import CheckpointCallback, EvalCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

from sb3_fog import FoG, FoGWrapper, PhiTrainingCallback, attach_phi, evaluate_skills
from sb3_fog.scores import point_north
from sb3_fog.wrappers import intrinsic_reward

SMALL = {"learning_starts": 100, "policy_kwargs": {"net_arch": [32, 32]}, "seed": 0}


def make_point(**kwargs) -> FoGWrapper:
    return FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, score=point_north(), phi_net_arch=(32, 32),
                      phi_learning_starts=100, phi_batch_size=64, **kwargs)


def weights(phi) -> dict[str, th.Tensor]:
    return {key: value.detach().cpu().clone() for key, value in phi.state_dict().items()}


def same_weights(a: dict[str, th.Tensor], b: dict[str, th.Tensor]) -> bool:
    return a.keys() == b.keys() and all(th.equal(a[key], b[key]) for key in a)


def test_without_the_callback_each_env_trains_a_phi_of_its_own():
    # The defect the callback exists for: two envs, two rewards for one policy.
    env = make_vec_env(make_point, n_envs=2)
    SAC("MlpPolicy", env, **SMALL).learn(300)
    first, second = env.get_attr("phi")
    assert first is not second and not same_weights(weights(first), weights(second))


@pytest.fixture
def fresh_phi_watch(monkeypatch):
    """A process whose watch over online phi training has not warned yet (it warns once per process)."""
    monkeypatch.setattr(intrinsic_reward, "ONLINE_PHI_WATCH", intrinsic_reward.OnlinePhiWatch())


def several_phi_warnings(record: list[warnings.WarningMessage]) -> list[str]:
    return [str(item.message) for item in record if "PhiTrainingCallback()" in str(item.message)]


def test_several_envs_without_the_callback_warn_once_at_learn_with_the_fix(fresh_phi_watch):
    model = SAC("MlpPolicy", make_vec_env(make_point, n_envs=3), **SMALL)
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        model.learn(60)
    [message] = several_phi_warnings(record)
    assert "each train their own phi" in message and "pass callback=PhiTrainingCallback() to learn" in message


def test_a_subprocess_env_training_its_own_phi_warns_in_its_worker(fresh_phi_watch, capfd):
    # The worker's warning goes to its stderr, which a spawned worker shares with this process.
    env = make_vec_env(make_point, n_envs=2, vec_env_cls=SubprocVecEnv, vec_env_kwargs={"start_method": "spawn"})
    try:
        SAC("MlpPolicy", env, **SMALL).learn(10)
    finally:
        env.close()
    err = capfd.readouterr().err
    assert "SubprocVecEnv worker trains its own phi" in err and "PhiTrainingCallback()" in err


def test_no_phi_warning_in_the_correct_setups(fresh_phi_watch):
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        SAC("MlpPolicy", make_vec_env(make_point, n_envs=2), **SMALL).learn(60, callback=PhiTrainingCallback())
        SAC("MlpPolicy", make_vec_env(make_point, n_envs=1), **SMALL).learn(60)  # one env: one phi
        venv = make_vec_env(lambda: make_point(intrinsic_reward=False), n_envs=2)
        FoG("MlpPolicy", venv, train_freq=(10, "step"), learning_starts=20, batch_size=16, gradient_steps=1,
            policy_kwargs={"net_arch": [16]}, phi_net_arch=(16,)).learn(60)  # FoG's phi is its own
    assert several_phi_warnings(record) == []


@pytest.mark.parametrize("vec_env_cls", [DummyVecEnv, SubprocVecEnv])
def test_two_envs_share_one_phi_trained_in_the_main_process(vec_env_cls):
    env = make_vec_env(make_point, n_envs=2, vec_env_cls=vec_env_cls)
    try:
        model = SAC("MlpPolicy", env, **SMALL)
        callback = PhiTrainingCallback(sync_freq=7)
        initial = weights(env.get_attr("phi", indices=[0])[0])
        model.learn(400, callback=callback)
        assert callback.phi is model.phi and not same_weights(initial, weights(model.phi))  # it was trained
        assert model.phi.lambda_value != pytest.approx(30.0)
        assert env.get_attr("train_phi") == [False, False]  # the envs only read it
        copies = env.get_attr("phi")
        assert all(same_weights(weights(copy), weights(model.phi)) for copy in copies)
        if vec_env_cls is DummyVecEnv:
            assert all(copy is model.phi for copy in copies)
        # 2 envs x 400 steps, every transition stored once
        assert callback.memory is not None and callback.memory.size == 400
    finally:
        env.close()


def test_phi_steps_follow_the_settings_and_log():
    env = make_vec_env(make_point, n_envs=2)
    model = SAC("MlpPolicy", env, **SMALL)
    calls = []
    callback = PhiTrainingCallback(phi_gradient_steps=3, phi_learning_starts=150, weighted_phi_objective=False)
    model.learn(200, callback=callback)
    assert callback.settings["phi_gradient_steps"] == 3 and callback.settings["phi_batch_size"] == 64
    original = model.phi.update
    model.phi.update = lambda *args, **kwargs: calls.append(kwargs["weights"]) or original(*args, **kwargs)
    model.learn(10, callback=callback, reset_num_timesteps=False)
    # 5 vectorised steps (10 transitions over 2 envs) x 3 phi steps, METRA's unweighted objective
    assert len(calls) == 15 and all(weight is None for weight in calls)


def test_weighted_objective_gets_each_transitions_score():
    env = make_vec_env(make_point, n_envs=2)
    callback = PhiTrainingCallback()
    SAC("MlpPolicy", env, **SMALL).learn(300, callback=callback)
    scores = callback.memory.scores[: callback.memory.size]
    north = callback.memory.next_states[: callback.memory.size, 1] > 0
    # point_north: 1 in the north, alpha = 0 elsewhere, for the true next state
    np.testing.assert_array_equal(scores, north.astype(np.float32))


def test_episode_ends_store_the_true_final_state():
    env = make_vec_env(make_point, n_envs=1)
    callback = PhiTrainingCallback()
    SAC("MlpPolicy", env, **SMALL).learn(50, callback=callback)  # exactly one episode of 50 steps
    memory = callback.memory
    # the last transition ends in the final state of the episode, not the next episode's start
    np.testing.assert_array_equal(memory.states[1:50], memory.next_states[:49])
    assert np.linalg.norm(memory.next_states[49]) > 0.1


def test_save_load_continue_keeps_the_phi_and_an_evaluation_reads_it(tmp_path):
    env = make_vec_env(make_point, n_envs=2)
    model = SAC("MlpPolicy", env, **SMALL)
    model.learn(300, callback=PhiTrainingCallback())
    saved = weights(model.phi)
    saved_lambda = model.phi.lambda_value
    saved_moments = model.phi.optimizer.state_dict()["state"][0]["exp_avg"].clone()
    model.save(tmp_path / "sac_fog")

    fresh_env = make_vec_env(make_point, n_envs=2)
    loaded = SAC.load(tmp_path / "sac_fog", env=fresh_env)
    assert same_weights(weights(loaded.phi), saved) and loaded.phi.lambda_value == saved_lambda
    assert th.equal(loaded.phi.optimizer.state_dict()["state"][0]["exp_avg"], saved_moments)
    loaded.learn(10, callback=PhiTrainingCallback(), reset_num_timesteps=False)
    # the new envs' random phis were replaced by the saved one (memory refills before phi steps again)
    assert all(phi is loaded.phi for phi in fresh_env.get_attr("phi")) and same_weights(weights(loaded.phi), saved)
    loaded.learn(400, callback=PhiTrainingCallback(), reset_num_timesteps=False)
    assert not same_weights(weights(loaded.phi), saved)  # and then it trains on

    eval_env = make_point()
    before = weights(loaded.phi)
    evaluate_skills(loaded, eval_env, n_skills=2)
    assert eval_env.phi is loaded.phi and not eval_env.train_phi
    evaluate_policy(loaded, eval_env, n_eval_episodes=2)
    assert same_weights(before, weights(loaded.phi))  # frozen while evaluated


def test_eval_callback_env_reads_the_model_phi_frozen():
    env = make_vec_env(make_point, n_envs=2)
    eval_env = make_vec_env(make_point, n_envs=1)
    model = SAC("MlpPolicy", env, **SMALL)
    evaluations = []

    class Probe(EvalCallback):
        def _on_step(self) -> bool:
            if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
                before = weights(model.phi)
                result = super()._on_step()
                evaluations.append((self.eval_env.get_attr("phi")[0] is model.phi, same_weights(before, weights(model.phi))))
                return result
            return True

    model.learn(300, callback=[PhiTrainingCallback(), Probe(eval_env, eval_freq=100, n_eval_episodes=1)])
    assert evaluations and all(shared and frozen for shared, frozen in evaluations)
    assert eval_env.get_attr("train_phi") == [False]


def test_checkpoint_callback_saves_phi(tmp_path):
    env = make_vec_env(make_point, n_envs=2)
    model = SAC("MlpPolicy", env, **SMALL)
    model.learn(300, callback=[PhiTrainingCallback(), CheckpointCallback(150, tmp_path, name_prefix="sac")])
    checkpoint = SAC.load(tmp_path / "sac_300_steps.zip")
    assert same_weights(weights(checkpoint.phi), weights(model.phi))


def test_attach_phi_to_a_standalone_env():
    env = make_vec_env(make_point, n_envs=2)
    model = SAC("MlpPolicy", env, **SMALL).learn(200, callback=PhiTrainingCallback())
    eval_env = make_point()
    assert attach_phi(eval_env, model.phi) is True
    assert eval_env.phi is model.phi and not eval_env.train_phi
    with pytest.raises(TypeError, match="FoGWrapper"):
        attach_phi(gym.make("sb3_fog/PointNav-v0"), model.phi)


def test_refuses_what_it_cannot_train():
    env = make_vec_env(make_point, n_envs=2)
    with pytest.raises(TypeError, match="trains its own phi"):
        FoG("MlpPolicy", env, phi_net_arch=(16,), **SMALL).learn(10, callback=PhiTrainingCallback())
    with pytest.raises(TypeError, match="FoGWrapper"):
        SAC("MlpPolicy", make_vec_env("sb3_fog/PointNav-v0", n_envs=1), **SMALL).learn(10, callback=PhiTrainingCallback())
    with pytest.raises(ValueError, match="VecNormalize"):
        SAC("MlpPolicy", VecNormalize(make_vec_env(make_point, n_envs=2)), **SMALL).learn(10, callback=PhiTrainingCallback())
    with pytest.raises(ValueError, match="intrinsic_reward=False"):
        SAC("MlpPolicy", make_vec_env(lambda: make_point(intrinsic_reward=False)), **SMALL).learn(
            10, callback=PhiTrainingCallback()
        )
    with pytest.raises(ValueError, match="phi_batch_size"):
        PhiTrainingCallback(phi_batch_size=0)
    with pytest.raises(ValueError, match="sync_freq"):
        PhiTrainingCallback(sync_freq=0)


def test_loaded_phi_of_the_wrong_shape_is_refused(tmp_path):
    model = SAC("MlpPolicy", make_vec_env(make_point, n_envs=1), **SMALL)
    model.learn(100, callback=PhiTrainingCallback())
    model.save(tmp_path / "point")
    other = make_vec_env(lambda: FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=3), n_envs=1)
    loaded = SAC.load(tmp_path / "point")
    loaded.policy = SAC("MlpPolicy", other, **SMALL).policy  # a policy that fits, so that only phi is wrong
    loaded.observation_space = other.observation_space
    loaded.set_env(other)
    with pytest.raises(ValueError, match="phi maps"):
        loaded.learn(10, callback=PhiTrainingCallback(), reset_num_timesteps=False)


def stock_callback_run(torch_seed):
    th.manual_seed(torch_seed)  # what ran before: the envs' phis are built from this state
    env = make_vec_env(make_point, n_envs=2)
    model = SAC("MlpPolicy", env, **SMALL)  # seed 0
    model.learn(300, callback=PhiTrainingCallback())
    return model


def test_the_model_seed_repeats_a_run_with_an_unseeded_callback():
    first, second = stock_callback_run(1), stock_callback_run(2)
    assert first.phi.lambda_value != pytest.approx(30.0)
    assert same_weights(weights(first.phi), weights(second.phi))
    assert same_weights(first.policy.state_dict(), second.policy.state_dict())


def test_an_explicit_callback_seed_keeps_the_envs_phi():
    # PhiTrainingCallback(seed=...) takes the first env's phi as it was built (the user seeded it).
    env = make_vec_env(make_point, n_envs=2)
    initial = weights(env.get_attr("phi", indices=[0])[0])
    model = SAC("MlpPolicy", env, learning_starts=1_000, policy_kwargs={"net_arch": [16]}, seed=0)
    model.learn(2, callback=PhiTrainingCallback(seed=0))
    assert same_weights(weights(model.phi), initial)
