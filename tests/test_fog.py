import inspect
import warnings

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from conftest import TINY, every_state_desirable, tiny_fog
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.logger import configure
from stable_baselines3.common.vec_env import SubprocVecEnv

from sb3_fog import LSD, METRA, DoDont, FoG, FoGWrapper
from sb3_fog.fog import MetraPolicy
from sb3_fog.scores import (
    StateScore,
    ant_north,
    halfcheetah_front_tip_upright,
    halfcheetah_not_flipped,
    halfcheetah_run_minus_flip,
    point_north,
)


def north_env(**kwargs):
    return FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, score=point_north(alpha=0.0), **kwargs)


def test_metra_defaults():
    model = FoG("MlpPolicy", FoGWrapper(gym.make("sb3_fog/HalfCheetah-v0"), skill_dim=4, phi_net_arch=(8,)), device="cpu")
    assert isinstance(model.policy, MetraPolicy)
    assert model.learning_rate == 1e-4 and model.batch_size == 256 and model.gamma == 0.99 and model.tau == 5e-3
    assert model.learning_starts == 10_000 and model.gradient_steps == 50
    assert (model.train_freq.frequency, model.train_freq.unit.value) == (8, "episode")
    assert model.target_entropy == -3.0  # -dim(A)/2 for HalfCheetah's 6 actions
    assert model.ent_coef_optimizer is not None and th.exp(model.log_ent_coef).item() == pytest.approx(0.01)
    assert model.phi.lambda_value == pytest.approx(30.0) and model.phi.slack == 1e-3
    assert [layer.out_features for layer in model.phi.net if isinstance(layer, th.nn.Linear)] == [1024, 1024, 4]
    actor_layers = [type(m).__name__ for m in model.actor.latent_pi]
    critic_layers = [type(m).__name__ for m in model.critic.qf0]
    assert actor_layers == ["Linear", "Tanh", "Linear", "Tanh"] and "ReLU" in critic_layers
    assert model.actor.latent_pi[0].out_features == 1024
    # the last transition of a trajectory is terminal: SB3's timeout handling is off
    assert model.replay_buffer.handle_timeout_termination is False
    assert FoG("MlpPolicy", north_env(), terminal_on_timeout=False, device="cpu", phi_net_arch=(8,),
               policy_kwargs={"net_arch": [8]}).replay_buffer.handle_timeout_termination is True


def test_fog_learns_and_logs_dual_statistics(tmp_path):
    env = north_env()
    model = tiny_fog(env)
    model.set_logger(configure(str(tmp_path), ["csv"]))
    before = [p.detach().clone() for p in model.phi.parameters()]
    model.learn(600)
    # train_freq counts episodes: SB3 finishes the 8 trajectories (of 50 steps) it has begun
    assert model.num_timesteps == 800
    assert any(not th.equal(a, b) for a, b in zip(before, model.phi.parameters()))
    header = (tmp_path / "progress.csv").read_text().splitlines()[0].split(",")
    assert {"train/lambda", "train/penalty", "train/skill_reward", "train/score", "train/reward"} <= set(header)
    # FoG switched the wrapper's own reward off: it relabels instead
    assert env.intrinsic_reward is False
    assert np.all(model.replay_buffer.rewards[:800] == 0.0)


def test_parallel_envs_collect_one_trajectory_each_with_their_own_skills():
    # METRA's 8 trajectories per epoch as 8 envs stepped together: train_freq counts steps per env.
    venv = make_vec_env(north_env, n_envs=4, seed=0)
    model = tiny_fog(venv, train_freq=(50, "step"), learning_starts=200)
    model.learn(400)
    assert model.num_timesteps == 400 and model.replay_buffer.pos == 100  # 100 rows of 4 envs
    buffer = model.replay_buffer
    skills = buffer.observations[:100, :, 2:]  # (steps, envs, skill)
    first_steps = skills[[0, 50]]  # each env's skill of its first and second trajectory
    assert len({tuple(np.round(z, 6)) for z in first_steps.reshape(-1, 2)}) == 8
    assert np.allclose(skills[:50], skills[:1]) and np.allclose(skills[50:], skills[50:51])
    np.testing.assert_array_equal(buffer.scores[:100], (buffer.next_observations[:100, :, 1] > 0).astype(np.float32))


def test_relabelling_uses_current_phi_and_stored_scores():
    model = tiny_fog(north_env())
    model.learn(200)  # fills the buffer, no training yet beyond a few steps
    batch = model.replay_buffer.sample(64)
    rewards, scores = model.relabel_rewards(batch)
    states, skills = batch.observations[:, :2], batch.observations[:, 2:]
    next_states = batch.next_observations[:, :2]
    with th.no_grad():
        expected = batch.scores[:, 0] * ((model.phi(next_states) - model.phi(states)) * skills).sum(-1)
    np.testing.assert_allclose(rewards[:, 0].numpy(), expected.numpy(), rtol=1e-5, atol=1e-7)
    assert th.equal(scores, batch.scores[:, 0])
    assert (scores == 0).any() and (scores == 1).any()
    # the stored scores are those of the reached states (north: y' > 0)
    assert th.equal(scores, (batch.next_observations[:, 1] > 0).float())
    # change phi: the relabelled rewards follow it
    with th.no_grad():
        for p in model.phi.parameters():
            p.add_(0.5)
    assert not th.allclose(model.relabel_rewards(batch)[0], rewards)
    # METRA ignores the score
    metra = tiny_fog(north_env(), algorithm=METRA)
    assert th.equal(metra.transition_scores(batch), th.ones(64))


def test_gradient_step_order_is_phi_lambda_relabel_critic_actor_alpha(monkeypatch):
    model = tiny_fog(north_env())
    model.learn(150)
    calls = []

    def spy(name, fn):
        def wrapped(*args, **kwargs):
            calls.append(name)
            return fn(*args, **kwargs)
        return wrapped

    phi_step = model.phi.optimizer.step
    monkeypatch.setattr(model.phi.optimizer, "step", spy("phi", phi_step))
    monkeypatch.setattr(model.phi.lambda_optimizer, "step", spy("lambda", model.phi.lambda_optimizer.step))
    monkeypatch.setattr(model, "relabel_rewards", spy("relabel", model.relabel_rewards))
    monkeypatch.setattr(model.critic.optimizer, "step", spy("critic", model.critic.optimizer.step))
    monkeypatch.setattr(model.actor.optimizer, "step", spy("actor", model.actor.optimizer.step))
    monkeypatch.setattr(model.ent_coef_optimizer, "step", spy("alpha", model.ent_coef_optimizer.step))
    model.train(gradient_steps=2, batch_size=16)
    assert calls == ["phi", "lambda", "relabel", "critic", "actor", "alpha"] * 2


def test_save_load_restores_phi_lambda_and_keeps_learning(tmp_path):
    model = tiny_fog(north_env())
    model.learn(400)
    model.phi.log_lambda.data.fill_(1.234)  # a value no fresh model has
    path = tmp_path / "fog.zip"
    model.save(path)
    loaded = FoG.load(path, env=north_env(), device="cpu")
    for a, b in zip(model.phi.state_dict().values(), loaded.phi.state_dict().values()):
        assert th.equal(a, b)
    assert loaded.phi.log_lambda.item() == pytest.approx(1.234)
    saved_state = model.phi.optimizer.state_dict()["state"]
    loaded_state = loaded.phi.optimizer.state_dict()["state"]
    assert saved_state.keys() == loaded_state.keys() and len(saved_state) > 0
    assert th.equal(saved_state[0]["exp_avg"], loaded_state[0]["exp_avg"])
    assert loaded.skill_space == model.skill_space and tuple(loaded.phi_net_arch) == (32, 32)
    # training continues: more steps, phi and lambda move
    loaded.learn(300, reset_num_timesteps=False)
    assert loaded.num_timesteps == 800
    assert loaded.phi.log_lambda.item() != pytest.approx(1.234)
    # load without env (inference)
    offline = FoG.load(path, device="cpu")
    obs = north_env().reset(seed=0)[0]
    np.testing.assert_allclose(offline.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0])


def test_metra_runs_and_loads_as_metra(tmp_path):
    model = tiny_fog(FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=4, discrete=True), algorithm=METRA)
    model.learn(300)
    model.save(tmp_path / "metra")
    assert isinstance(METRA.load(tmp_path / "metra", device="cpu"), METRA)


def test_unwrapped_env_is_rejected_with_a_hint():
    with pytest.raises(TypeError, match="FoGWrapper"):
        FoG("MlpPolicy", gym.make("sb3_fog/PointNav-v0"), device="cpu")


def test_set_env_with_other_skills_is_rejected():
    model = tiny_fog(north_env())
    with pytest.raises(ValueError, match="Observation spaces do not match"):
        model.set_env(FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, discrete=True))


def test_bad_score_stops_training_with_the_state():
    from sb3_fog.scores import ScoreError, StateScore

    env = FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2,
                     score=StateScore(lambda s: 1.5 if s[0] > 2 else 1.0, name="too_big"))
    with pytest.raises(ScoreError, match="'too_big' returned 1.5 for state"):
        tiny_fog(env).learn(2_000)


def test_phi_objective_is_reweighted_by_default_and_metra_is_unchanged():
    # FoG: phi is trained on f(s') r_skill + lambda * penalty (weighted_phi_objective, the default);
    # False keeps METRA's objective for phi. North env: half the states score 0, so the two differ.
    def phi_after(algorithm=FoG, **kwargs):
        model = tiny_fog(north_env(), algorithm=algorithm, **kwargs)
        model.learn(400)
        return [p.detach().clone() for p in model.phi.parameters()]

    assert FoG("MlpPolicy", north_env(), device="cpu", phi_net_arch=(8,), policy_kwargs={"net_arch": [8]}).weighted_phi_objective
    weighted, unweighted = phi_after(), phi_after(weighted_phi_objective=False)
    assert any(not th.equal(a, b) for a, b in zip(weighted, unweighted))
    # the same seed reproduces the run: the difference is the objective, not chance
    assert all(th.equal(a, b) for a, b in zip(weighted, phi_after()))
    # METRA's scores are 1: weighting its phi objective by them changes nothing
    class OnesWeightedMETRA(METRA):
        def phi_objective_weights(self, batch):
            return self.transition_scores(batch)

    metra = phi_after(METRA)
    assert all(th.equal(a, b) for a, b in zip(metra, phi_after(OnesWeightedMETRA)))


def test_the_class_tree_reads_as_the_method():
    # METRA is the whole algorithm; FoG = METRA + the score (and phi's re-weighting, a FoG parameter)
    assert issubclass(FoG, METRA) and issubclass(LSD, METRA) and issubclass(DoDont, FoG)
    assert not issubclass(METRA, FoG) and not issubclass(LSD, FoG)
    assert "weighted_phi_objective" not in inspect.signature(METRA.__init__).parameters
    assert "weighted_phi_objective" in inspect.signature(FoG.__init__).parameters
    # FoG's other parameters are METRA's, positional ones included
    model = FoG("MlpPolicy", north_env(), 3e-4, device="cpu", phi_net_arch=(8,), policy_kwargs={"net_arch": [8]})
    assert model.learning_rate == 3e-4 and model.weighted_phi_objective is True
    metra = METRA("MlpPolicy", north_env(), device="cpu", phi_net_arch=(8,), policy_kwargs={"net_arch": [8]})
    assert not hasattr(metra, "weighted_phi_objective")
    with pytest.raises(TypeError, match="weighted_phi_objective"):
        METRA("MlpPolicy", north_env(), weighted_phi_objective=False)


def test_phi_step_gets_the_transitions_scores_as_weights(monkeypatch):
    model = tiny_fog(north_env())
    model.learn(150)
    seen = []
    update = model.phi.update

    def spy(states, next_states, reward_skills, weights=None, as_tensors=False):
        seen.append(weights)
        return update(states, next_states, reward_skills, weights=weights, as_tensors=as_tensors)

    monkeypatch.setattr(model.phi, "update", spy)
    model.train(gradient_steps=1, batch_size=64)
    assert seen[0] is not None and set(seen[0].unique().tolist()) <= {0.0, 1.0} and (seen[0] == 0).any()
    model.weighted_phi_objective = False
    model.train(gradient_steps=1, batch_size=64)
    assert seen[1] is None


def test_phi_and_lambda_keep_their_own_learning_rates():
    # SB3's _update_learning_rate would reset every optimiser it is given to learning_rate
    model = tiny_fog(north_env(), phi_learning_rate=3e-4, dual_learning_rate=5e-3)
    model.learn(300)
    assert model.phi.optimizer.param_groups[0]["lr"] == pytest.approx(3e-4)
    assert model.phi.lambda_optimizer.param_groups[0]["lr"] == pytest.approx(5e-3)
    assert model.actor.optimizer.param_groups[0]["lr"] == pytest.approx(1e-4)
    # dual follows phi's rate when only phi's is given; both follow a schedule when neither is
    model = tiny_fog(north_env(), phi_learning_rate=3e-4)
    model.learn(300)
    assert model.phi.lambda_optimizer.param_groups[0]["lr"] == pytest.approx(3e-4)
    model = tiny_fog(north_env(), learning_rate=lambda progress: 1e-3 * progress)
    model.learn(300)
    rate = model.actor.optimizer.param_groups[0]["lr"]
    assert rate < 1e-3 and model.phi.optimizer.param_groups[0]["lr"] == pytest.approx(rate)
    assert model.phi.lambda_optimizer.param_groups[0]["lr"] == pytest.approx(rate)


@pytest.mark.parametrize("sample_policy", [True, False])
def test_warmup_samples_the_initial_policy_like_metra(monkeypatch, sample_policy):
    # METRA collects its first transitions with its initial policy; SB3 takes uniform random actions.
    model = tiny_fog(north_env(), learning_starts=10_000, sample_policy_at_warmup=sample_policy)
    assert FoG("MlpPolicy", north_env(), device="cpu", phi_net_arch=(8,), policy_kwargs={"net_arch": [8]}).sample_policy_at_warmup
    marker = np.array([0.123, -0.456], dtype=np.float32)
    monkeypatch.setattr(model, "predict", lambda obs, state=None, episode_start=None, deterministic=False: (np.tile(marker, (len(obs), 1)), None))
    model.learn(100)
    actions = model.replay_buffer.actions[:100, 0]
    if sample_policy:
        np.testing.assert_allclose(actions, np.tile(marker, (100, 1)), rtol=1e-5)
    else:
        assert not np.isclose(actions, marker).all(axis=1).any() and actions.std(axis=0).min() > 0.3


def test_episode_train_freq_with_several_envs_becomes_steps_per_env(tmp_path):
    model = tiny_fog(make_vec_env(north_env, n_envs=3))  # FoG's default (8, "episode"); 50-step episodes
    assert (model.train_freq.frequency, model.train_freq.unit.value) == (134, "step")  # ceil(8 * 50 / 3)
    model.learn(500)
    assert model._n_updates > 0
    model.save(tmp_path / "fog")
    for n_envs, expected in ((2, (200, "step")), (1, (8, "episode"))):
        loaded = FoG.load(tmp_path / "fog", env=make_vec_env(north_env, n_envs=n_envs))
        assert (loaded.train_freq.frequency, loaded.train_freq.unit.value) == expected
    untimed = make_vec_env(lambda: FoGWrapper(gym.make("sb3_fog/PointNav-v0", max_episode_steps=None).unwrapped, skill_dim=2), n_envs=2)
    with pytest.raises(ValueError, match="one env only.*train_freq=\\(episode_length, 'step'\\)"):
        tiny_fog(untimed)


def lambda_north() -> StateScore:
    return StateScore(lambda state: state[1] > 0.0, alpha=0.0, name="north")  # as the README's recipe writes one


@pytest.mark.parametrize(
    ("env_id", "make_score"),
    [
        ("sb3_fog/PointNav-v0", lambda_north),
        ("sb3_fog/PointNav-v0", point_north),
        ("sb3_fog/HalfCheetah-v0", halfcheetah_front_tip_upright),
        ("sb3_fog/HalfCheetah-v0", halfcheetah_not_flipped),
        ("sb3_fog/HalfCheetah-v0", halfcheetah_run_minus_flip),
        ("sb3_fog/Ant-v0", ant_north),
    ],
)
def test_fog_learns_in_subprocess_envs_with_every_ready_score_and_a_lambda(env_id, make_score):
    # An episode train_freq with several envs asks each worker for its time limit; the workers used to
    # send their whole spec, whose FoGWrapper kwargs hold the score: a lambda did not pickle (EOFError).
    env = make_vec_env(env_id, n_envs=2, vec_env_cls=SubprocVecEnv, wrapper_class=FoGWrapper,
                       wrapper_kwargs={"skill_dim": 2, "score": make_score()})
    try:
        model = tiny_fog(env, train_freq=(1, "episode"), learning_starts=50, batch_size=16, gradient_steps=1)
        limit = env.get_attr("max_episode_steps")[0]
        assert (model.train_freq.frequency, model.train_freq.unit.value) == (limit // 2, "step")
        model.learn(2 * limit)
        assert model._n_updates > 0
        # the spec itself crosses the pipe too, score and all
        assert env.get_attr("spec")[0].additional_wrappers[-1].kwargs["score"].name == make_score().name
    finally:
        env.close()


def test_learn_that_ends_before_learning_starts_warns_with_the_fix():
    model = FoG("MlpPolicy", north_env(), device="cpu", **{k: v for k, v in TINY.items() if k != "device"})  # METRA's 10,000
    with pytest.warns(UserWarning, match=r"FoG.learn stops once it reaches step 200, before learning_starts=10000.*"
                                         r"trains nothing.*FoG\(\.\.\., learning_starts=50\)"):
        model.learn(200)
    assert model._n_updates == 0
    # a resumed run counts on from the 400 steps collected (8 episodes of 50)
    with pytest.warns(UserWarning, match=r"learn stops once it reaches step 500"):
        model.learn(100, reset_num_timesteps=False)
    trained = tiny_fog(north_env())  # learning_starts=100
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        trained.learn(200)
    assert trained._n_updates > 0 and not [item for item in record if "learning_starts" in str(item.message)]


def test_action_noise_is_accepted_and_n_steps_is_refused_with_the_reason():
    from stable_baselines3.common.noise import NormalActionNoise

    noise = NormalActionNoise(np.zeros(2), np.full(2, 0.1))
    model = tiny_fog(north_env(), action_noise=noise).learn(150)
    assert model.action_noise is noise
    with pytest.raises(ValueError, match="n_steps=3: FoG relabels"):
        tiny_fog(north_env(), n_steps=3)


def test_loading_with_another_methods_class_is_refused(tmp_path):
    tiny_fog(north_env()).save(tmp_path / "fog")
    tiny_fog(north_env(), algorithm=METRA).save(tmp_path / "metra")
    with pytest.raises(ValueError, match="holds a FoG model; load it with sb3_fog.FoG.load, not METRA.load"):
        METRA.load(tmp_path / "fog")
    with pytest.raises(ValueError, match="holds a METRA model"):
        FoG.load(tmp_path / "metra")
    assert type(METRA.load(tmp_path / "metra")) is METRA


def test_vec_normalize_is_refused():
    from stable_baselines3.common.vec_env import VecNormalize

    with pytest.raises(ValueError, match="VecNormalize.*state_normalization"):
        tiny_fog(VecNormalize(make_vec_env(north_env, n_envs=2)))
    tiny_fog(VecNormalize(make_vec_env(north_env, n_envs=2), norm_obs=False, norm_reward=False))  # a no-op is fine


def test_episode_return_is_the_task_return_wherever_monitor_sits():
    def cheetah(env=None):
        return FoGWrapper(env or gym.make("sb3_fog/HalfCheetah-v0"), skill_dim=2, phi_net_arch=(8,), score=every_state_desirable())

    returns = []
    for env in (make_vec_env(cheetah), make_vec_env("sb3_fog/HalfCheetah-v0", wrapper_class=cheetah)):
        model = tiny_fog(env, train_freq=(1, "episode")).learn(400)
        returns.append([info["r"] for info in model.ep_info_buffer])
    assert len(returns[0]) == 2 and returns[0] == returns[1] and all(value != 0.0 for value in returns[0])
