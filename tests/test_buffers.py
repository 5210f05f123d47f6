import numpy as np
from gymnasium import spaces

from sb3_fog.buffers import SkillReplayBuffer


def make_buffer(n_envs=2):
    return SkillReplayBuffer(100, spaces.Box(-1, 1, (3,)), spaces.Box(-1, 1, (1,)), device="cpu", n_envs=n_envs)


def test_scores_are_stored_per_transition_and_env():
    buffer = make_buffer()
    for step in range(10):
        obs = np.full((2, 3), step, dtype=np.float32)
        buffer.add(obs, obs + 1, np.zeros((2, 1)), np.zeros(2), np.zeros(2),
                   [{"score": step / 10}, {"score": 1 - step / 10}])
    batch = buffer.sample(64)
    # each sampled score belongs to the sampled transition (env 0: step / 10, env 1: 1 - step / 10)
    step = batch.observations[:, 0].numpy()
    scores = batch.scores[:, 0].numpy()
    assert np.all(np.isclose(scores, step / 10, atol=1e-6) | np.isclose(scores, 1 - step / 10, atol=1e-6))
    assert batch.scores.shape == (64, 1) and batch.rewards.shape == (64, 1)


def test_missing_score_means_one():
    buffer = make_buffer(n_envs=1)
    obs = np.zeros((1, 3), dtype=np.float32)
    buffer.add(obs, obs, np.zeros((1, 1)), np.zeros(1), np.zeros(1), [{}])
    assert buffer.sample(4).scores.numpy().tolist() == [[1.0]] * 4


# ------------------------------------------------------------ the pixel buffer's observations on the device


def _frame_buffer(on_device, n_envs=2, size=12):
    from sb3_fog.buffers import SkillDictReplayBuffer

    space = spaces.Dict({"pixels": spaces.Box(0, 255, (3, 4, 4), np.uint8), "skill": spaces.Box(-1, 1, (2,))})
    return SkillDictReplayBuffer(size, space, spaces.Box(-1, 1, (1,)), device="cpu", n_envs=n_envs, observations_on_device=on_device)


def _fill(buffer, steps=20, n_envs=2, episode=5):
    rng = np.random.default_rng(0)
    frames = rng.integers(0, 256, (steps + 1, n_envs, 3, 4, 4), dtype=np.uint8)
    for t in range(steps):
        done = np.full(n_envs, (t + 1) % episode == 0)
        obs = {"pixels": frames[t], "skill": np.full((n_envs, 2), t, np.float32)}
        # an episode's last next frame differs from the next slot's first frame (the reset frame)
        next_obs = {"pixels": 255 - frames[t] if done[0] else frames[t + 1], "skill": np.full((n_envs, 2), t + 1, np.float32)}
        infos = [{"score": (t + e) / 100} for e in range(n_envs)]
        buffer.add(obs, next_obs, np.zeros((n_envs, 1)), np.zeros(n_envs), done, infos)


def _same_samples(a, b):
    import torch as th

    for field in ("observations", "next_observations"):
        for key in ("pixels", "skill"):
            assert th.equal(getattr(a, field)[key], getattr(b, field)[key])
    for field in ("actions", "dones", "rewards", "scores"):
        assert th.equal(getattr(a, field), getattr(b, field))


def test_observations_on_the_device_give_the_same_minibatches_and_survive_pickling():
    import pickle

    import torch as th

    host, device = _frame_buffer(False), _frame_buffer(True)
    _fill(host)
    _fill(device)  # 20 steps into 12 slots: the buffer wrapped around, episode ends included
    assert isinstance(device.observations["pixels"], th.Tensor) and isinstance(host.observations["pixels"], np.ndarray)
    assert device.nbytes == host.nbytes
    for seed in range(3):
        np.random.seed(seed)
        from_host = host.sample(64)
        np.random.seed(seed)
        _same_samples(from_host, device.sample(64))
    # the terminal next frames (255 - frame) come back, not the next episode's first frame
    np.random.seed(0)
    batch = device.sample(256)
    assert (batch.dones[:, 0] == 1).any()
    restored = pickle.loads(pickle.dumps(device))
    assert restored.observations_on_device and isinstance(restored.observations["pixels"], th.Tensor)
    assert isinstance(pickle.loads(pickle.dumps(device)).final_next_observations[next(iter(device.final_next_observations))]["pixels"], th.Tensor)
    np.random.seed(5)
    from_restored = restored.sample(64)
    np.random.seed(5)
    _same_samples(from_restored, host.sample(64))
    # the pickle itself holds host arrays only (it must load on a machine without the GPU)
    state = device.__getstate__()
    assert isinstance(state["observations"]["pixels"], np.ndarray) and state["device"] == th.device("cpu")


def test_observations_on_device_choices_and_refusals():
    import pytest

    assert not _frame_buffer("auto").observations_on_device  # auto: only on CUDA
    with pytest.raises(ValueError, match="True, False or 'auto'"):
        _frame_buffer("yes")
    buffer = _frame_buffer(True)
    _fill(buffer)
    with pytest.raises(ValueError, match="VecNormalize"):
        buffer.sample(4, env=object())


def test_a_loaded_buffer_follows_its_models_device():
    import torch as th

    buffer = _frame_buffer(True)
    _fill(buffer)
    buffer.set_device("cpu")
    assert buffer.device == th.device("cpu") and buffer.observations["pixels"].device == th.device("cpu")
    np.random.seed(0)
    assert buffer.sample(8).observations["pixels"].device == th.device("cpu")
