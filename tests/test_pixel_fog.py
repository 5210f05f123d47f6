"""FoG/METRA on pixel observations: Dict observations, METRA's CNNs, a buffer that stores frames once."""

import gymnasium as gym
import numpy as np
import pytest
import torch as th
from conftest import every_state_desirable
from gymnasium.utils.env_checker import check_env as gym_check_env

from sb3_fog import METRA, FoG, FoGWrapper
from sb3_fog.buffers import SkillDictReplayBuffer
from sb3_fog.metra.policies import SeparateEncoderCritic
from sb3_fog.networks import MetraCNN
from sb3_fog.scores import StateScore


class MovingSquare(gym.Env):
    """64x64x9 frames (3 stacked) of a bright square that the action moves; cheap, for pixel tests."""

    observation_space = gym.spaces.Box(0, 255, (64, 64, 9), np.uint8)
    action_space = gym.spaces.Box(-1, 1, (2,), np.float32)

    def __init__(self, episode_length=20):
        self.episode_length = episode_length

    def _frame(self):
        frame = np.zeros((64, 64, 3), np.uint8)
        x, y = np.clip(self.position.astype(int) + 32, 0, 59)
        frame[y : y + 5, x : x + 5] = 255
        return frame

    def _obs(self):
        return np.concatenate(self.frames, axis=-1)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.position, self.t = np.zeros(2), 0
        self.frames = [self._frame()] * 3
        return self._obs(), {"true_state": self.position.copy()}

    def step(self, action):
        self.position = self.position + 2 * np.clip(action, -1, 1)
        self.t += 1
        self.frames = [*self.frames[1:], self._frame()]
        return self._obs(), 0.0, False, self.t >= self.episode_length, {"true_state": self.position.copy()}


def right_half(frames):
    return bool(frames[..., -3:].argmax() % (64 * 3) // 3 >= 32)  # the square's column in the latest frame


def pixel_env(score=None):
    """The moving square; FoG trains on it as METRA without a score of its own (f = 1)."""
    return FoGWrapper(MovingSquare(), skill_dim=2, score=score or every_state_desirable(), phi_net_arch=(32,))


def tiny_pixel_model(env, algorithm=FoG, **kwargs):
    options = {"learning_starts": 40, "batch_size": 8, "gradient_steps": 2, "train_freq": (2, "episode"),
               "buffer_size": 500, "policy_kwargs": {"net_arch": [16]}, "phi_net_arch": (16,), "device": "cpu", "seed": 0}
    return algorithm("MultiInputPolicy", env, **{**options, **kwargs})


def test_pixel_observation_is_a_dict_with_channels_first_frames():
    env = pixel_env()
    obs, info = env.reset(seed=0)
    assert set(obs) == {"pixels", "skill"} and obs["pixels"].shape == (9, 64, 64) and obs["pixels"].dtype == np.uint8
    assert info["state"].shape == (64, 64, 9)  # scores see the frames channels last
    np.testing.assert_array_equal(obs["pixels"], info["state"].transpose(2, 0, 1))
    gym_check_env(env, skip_render_check=True)
    _, reward, *_ = env.step(np.ones(2, np.float32))
    assert np.isfinite(reward)


def test_metra_cnn_matches_metras_shapes():
    cnn = MetraCNN(9)
    assert [m.out_channels for m in cnn.net if isinstance(m, th.nn.Conv2d)] == [48, 96, 192, 384]
    assert all(m.kernel_size == (4, 4) and m.stride == (2, 2) for m in cnn.net if isinstance(m, th.nn.Conv2d))
    assert cnn.output_dim((9, 64, 64)) == 1536
    frames = th.randint(0, 256, (2, 9, 64, 64), dtype=th.uint8)
    th.testing.assert_close(cnn(frames), cnn(frames.float() / 255.0))


def test_every_network_has_its_own_encoder():
    model = tiny_pixel_model(pixel_env())
    encoders = [model.actor.features_extractor, model.critic.features_extractor, *model.critic.extra_extractors,
                model.critic_target.features_extractor, *model.critic_target.extra_extractors, model.phi.net[0]]
    assert isinstance(model.critic, SeparateEncoderCritic)
    pointers = {next(e.parameters()).data_ptr() for e in encoders}
    assert len(pointers) == len(encoders) == 6


def test_pixel_fog_learns_saves_and_loads(tmp_path):
    env = pixel_env(score=StateScore(right_half, alpha=0.0, name="right_half"))
    model = tiny_pixel_model(env)
    assert isinstance(model.replay_buffer, SkillDictReplayBuffer)
    before = [p.detach().clone() for p in model.phi.parameters()]
    model.learn(120)
    assert model.num_timesteps == 120
    assert any(not th.equal(a, b) for a, b in zip(before, model.phi.parameters()))
    # each stored score is the score of the reached frame
    batch = model.replay_buffer._get_samples(np.arange(119))
    reached = batch.next_observations["pixels"].numpy().transpose(0, 2, 3, 1)
    expected = [1.0 if right_half(frames) else 0.0 for frames in reached]
    assert batch.scores[:, 0].tolist() == expected and 0 < sum(expected) < 119
    model.save(tmp_path / "pixel_fog")
    loaded = FoG.load(tmp_path / "pixel_fog", env=pixel_env(), device="cpu")
    for a, b in zip(model.phi.state_dict().values(), loaded.phi.state_dict().values()):
        assert th.equal(a, b)
    obs = pixel_env().reset(seed=1)[0]
    np.testing.assert_allclose(loaded.predict(obs, deterministic=True)[0], model.predict(obs, deterministic=True)[0])
    loaded.learn(40, reset_num_timesteps=False)
    assert loaded.num_timesteps == 160
    tiny_pixel_model(pixel_env(), algorithm=METRA).learn(60)


def test_buffer_stores_frames_once_and_keeps_terminal_next_frames():
    space = gym.spaces.Dict({"pixels": gym.spaces.Box(0, 255, (1, 2, 2), np.uint8), "skill": gym.spaces.Box(-1, 1, (1,))})
    buffer = SkillDictReplayBuffer(10, space, gym.spaces.Box(-1, 1, (1,)), device="cpu")
    frame = lambda v: {"pixels": np.full((1, 1, 2, 2), v, np.uint8), "skill": np.zeros((1, 1), np.float32)}  # noqa: E731
    # episode 1: frames 1 -> 2 -> 3 (terminal); episode 2 starts at 10 -> 11
    transitions = [(1, 2, False), (2, 3, True), (10, 11, False)]
    for step, (now, following, done) in enumerate(transitions):
        buffer.add(frame(now), frame(following), np.zeros((1, 1)), np.zeros(1), np.array([done]), [{"score": step / 10}])
    assert not hasattr(buffer, "next_observations")
    batch = buffer._get_samples(np.array([0, 1, 2]))
    assert batch.observations["pixels"][:, 0, 0, 0].tolist() == [1, 2, 10]
    assert batch.next_observations["pixels"][:, 0, 0, 0].tolist() == [2, 3, 11]  # 3, not the reset frame 10
    assert batch.scores[:, 0].tolist() == pytest.approx([0.0, 0.1, 0.2])
    assert buffer.nbytes < 2 * 10 * 4 + 10 * 40  # one copy of the 4-byte frames plus small arrays
    # sampling never returns the slot that only holds a provisional next frame
    assert set(buffer.sample(50).observations["pixels"][:, 0, 0, 0].tolist()) <= {1, 2, 10}


def test_pixel_fog_on_the_pixel_cheetah_and_its_evaluation():
    from sb3_fog import evaluate_skills

    env = FoGWrapper(gym.make("sb3_fog/PixelCheetah-v0", max_episode_steps=20), skill_dim=2, phi_net_arch=(16,),
                     score=every_state_desirable())
    model = tiny_pixel_model(env)
    model.learn(80)
    result = evaluate_skills(model, env, n_skills=3)
    # the metrics read info["true_state"] = [x, z, pitch], not the frames
    assert result.trajectories[0].states.shape == (21, 3)
    assert result.flip_percentage is not None and result.state_coverage >= 1


def test_narrow_cnns_for_small_frames_in_every_network_and_after_load(tmp_path):
    """The CPU-sized pixel profile: 3 narrow conv layers in the policy's encoders and in phi's."""
    channels = (8, 16, 32)
    model = tiny_pixel_model(pixel_env(), phi_cnn_channels=channels,
                             policy_kwargs={"net_arch": [16], "features_extractor_kwargs": {"channels": channels}})
    convs = [m for m in model.phi.net[0].modules() if isinstance(m, th.nn.Conv2d)]
    assert [c.out_channels for c in convs] == list(channels)
    actor_convs = [m for m in model.actor.features_extractor.modules() if isinstance(m, th.nn.Conv2d)]
    assert [c.out_channels for c in actor_convs] == list(channels)
    model.learn(60)
    model.save(tmp_path / "narrow")
    loaded = FoG.load(tmp_path / "narrow", env=pixel_env(), device="cpu")
    assert tuple(loaded.phi_cnn_channels) == channels
    for a, b in zip(model.phi.state_dict().values(), loaded.phi.state_dict().values()):
        assert th.equal(a, b)
    # 32 x 32 frames through three layers: 32 -> 15 -> 6 -> 2
    assert MetraCNN(9, (8, 16, 32))(th.zeros(1, 9, 32, 32, dtype=th.uint8)).shape == (1, 32 * 2 * 2)


def test_bf16_cnn_runs_its_convolutions_in_bf16_and_returns_float32_features():
    th.manual_seed(0)
    plain, bf16 = MetraCNN(9, (8, 16, 32)), MetraCNN(9, (8, 16, 32), bf16=True)
    bf16.load_state_dict(plain.state_dict())  # the same keys: weights move between the two
    conv_outputs = []
    hook = bf16.net[0].register_forward_hook(lambda module, inputs, output: conv_outputs.append(output.dtype))
    frames = th.randint(0, 256, (4, 9, 32, 32), dtype=th.uint8)
    features = bf16(frames)
    hook.remove()
    assert conv_outputs == [th.bfloat16] and features.dtype == th.float32
    reference = plain(frames)
    assert not th.equal(features, reference)  # rounded in bf16 ...
    th.testing.assert_close(features, reference, rtol=0.05, atol=0.02)  # ... close to float32
    features.sum().backward()  # gradients reach the float32 weights
    assert bf16.net[0].weight.grad is not None and bf16.net[0].weight.grad.dtype == th.float32


def test_bf16_cnns_in_every_network_learn_and_survive_save_and_load(tmp_path, monkeypatch):
    import sb3_fog.metra.policies as policies_module

    monkeypatch.setattr(policies_module, "cpu_has_bf16", lambda: True)  # autocast runs on any CPU, slowly without bf16
    channels = (8, 16, 32)
    model = tiny_pixel_model(pixel_env(), bf16_cnns=True, phi_cnn_channels=channels,
                             policy_kwargs={"net_arch": [16], "features_extractor_kwargs": {"channels": channels}})
    encoders = [model.actor.features_extractor.cnn, model.critic.features_extractor.cnn,
                *(e.cnn for e in model.critic.extra_extractors), model.critic_target.features_extractor.cnn, model.phi.net[0]]
    assert all(encoder.bf16 for encoder in encoders)
    assert tuple(model.actor.features_extractor.cnn.net[0].weight.shape)[0] == 8  # the caller's channels kept
    model.learn(60)
    assert all(th.isfinite(p).all() for p in model.phi.parameters())
    model.save(tmp_path / "bf16")
    loaded = FoG.load(tmp_path / "bf16", env=pixel_env(), device="cpu")
    assert loaded.bf16_cnns and loaded.phi.net[0].bf16 and loaded.actor.features_extractor.cnn.bf16
    for a, b in zip(model.phi.state_dict().values(), loaded.phi.state_dict().values()):
        assert th.equal(a, b)
    loaded.learn(20, reset_num_timesteps=False)


def test_bf16_cnns_refused_without_pixels_or_bf16_hardware(monkeypatch):
    import sb3_fog.metra.policies as policies_module

    flat = FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2)
    monkeypatch.setattr(policies_module, "cpu_has_bf16", lambda: True)
    with pytest.raises(ValueError, match="flat states have no CNN"):
        METRA("MlpPolicy", flat, bf16_cnns=True, device="cpu")
    monkeypatch.setattr(policies_module, "cpu_has_bf16", lambda: False)
    monkeypatch.setattr(th.cuda, "is_available", lambda: False)
    with pytest.raises(ValueError, match="bf16 instructions"):
        tiny_pixel_model(pixel_env(), bf16_cnns=True)


def test_pixel_replay_buffer_saves_and_loads_for_resuming(tmp_path):
    """SB3's load_replay_buffer asserts a ReplayBuffer subclass; the frame-once buffer is not one."""
    model = tiny_pixel_model(pixel_env())
    model.learn(60)
    model.save_replay_buffer(tmp_path / "buffer.pkl")
    resumed = tiny_pixel_model(pixel_env())
    resumed.load_replay_buffer(tmp_path / "buffer.pkl")
    assert resumed.replay_buffer.pos == model.replay_buffer.pos and resumed.replay_buffer.device == resumed.device
    np.testing.assert_array_equal(resumed.replay_buffer.observations["pixels"], model.replay_buffer.observations["pixels"])
    assert resumed.replay_buffer.final_next_observations.keys() == model.replay_buffer.final_next_observations.keys()
    resumed.learn(20, reset_num_timesteps=False)
    # a state model's buffer is not taken for a pixel model's
    state_model = METRA("MlpPolicy", FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2), learning_starts=10,
                        policy_kwargs={"net_arch": [8]}, phi_net_arch=(8,), device="cpu")
    state_model.learn(20)
    state_model.save_replay_buffer(tmp_path / "state.pkl")
    with pytest.raises(TypeError, match="SkillDictReplayBuffer"):
        resumed.load_replay_buffer(tmp_path / "state.pkl")


def test_replaying_frames_from_device_tensors_trains_bit_for_bit_as_from_host_arrays():
    def trained(on_device):
        th.manual_seed(0)  # the wrapper's own phi and skills draw from the global generators
        np.random.seed(0)
        return tiny_pixel_model(pixel_env(), replay_buffer_kwargs={"observations_on_device": on_device}).learn(100)

    models = [trained(False), trained(True)]
    assert models[1].replay_buffer.observations_on_device and not models[0].replay_buffer.observations_on_device
    for a, b in zip(models[0].phi.parameters(), models[1].phi.parameters()):
        assert th.equal(a, b)
    for a, b in zip(models[0].policy.parameters(), models[1].policy.parameters()):
        assert th.equal(a, b)


def test_bf16_cnns_with_lsds_spectrally_normalised_phi(monkeypatch):
    """The power iteration of spectral norm runs inside the autocast region: its vectors stay float32."""
    import sb3_fog.metra.policies as policies_module
    from sb3_fog import LSD

    monkeypatch.setattr(policies_module, "cpu_has_bf16", lambda: True)
    model = tiny_pixel_model(pixel_env(), algorithm=LSD, bf16_cnns=True).learn(60)
    assert all(buffer.dtype == th.float32 for buffer in model.phi.buffers())
    assert all(th.isfinite(parameter).all() for parameter in model.phi.parameters())
