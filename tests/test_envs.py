import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env

from sb3_fog.envs import LAYOUTS, PointNavEnv, layout_of


def run_episode(env, seed=0):
    env.reset(seed=seed)
    steps, done = 0, False
    while not done:
        _, _, terminated, truncated, info = env.step(env.action_space.sample())
        steps += 1
        done = terminated or truncated
    return steps, terminated, info


@pytest.mark.parametrize(("env_id", "dims", "actions"), [("sb3_fog/HalfCheetah-v0", 18, 6), ("sb3_fog/Ant-v0", 29, 8)])
def test_metra_observations_and_200_step_episodes(env_id, dims, actions):
    env = gym.make(env_id)
    obs, info = env.reset(seed=0)
    assert obs.shape == (dims,) and env.action_space.shape == (actions,)
    np.testing.assert_allclose(obs[0], info.get("x_position", env.unwrapped.data.qpos[0]), atol=1e-6)
    steps, terminated, _ = run_episode(env)
    assert steps == 200 and not terminated


def test_ant_position_is_in_the_observation_and_never_terminates():
    env = gym.make("sb3_fog/Ant-v0")
    env.reset(seed=0)
    for _ in range(200):
        obs, _, terminated, _, _ = env.step(env.action_space.high)  # flailing: the ant may flip; no termination
        assert not terminated
        np.testing.assert_allclose(obs[:2], env.unwrapped.data.qpos[:2], atol=1e-6)


def test_point_env_moves_by_the_action_and_passes_the_checker():
    env = PointNavEnv(max_step=0.5, start_noise=0.0)
    gym_check_env(env, skip_render_check=True)
    env.reset(seed=0)
    obs, *_ = env.step(np.array([1.0, -2.0], dtype=np.float32))  # clipped to [-1, 1]
    np.testing.assert_allclose(obs, [0.5, -0.5])
    steps, _, _ = run_episode(gym.make("sb3_fog/PointNav-v0"))
    assert steps == 50
    with pytest.raises(ValueError, match="max_step"):
        PointNavEnv(max_step=0.0)


def test_every_entry_point_names_a_callable_and_every_id_has_a_layout():
    from gymnasium.envs.registration import load_env_creator

    ids = sorted(env_id for env_id in gym.registry if env_id.startswith("sb3_fog/"))
    assert len(ids) == 12 and set(ids) == set(LAYOUTS)
    for env_id in ids:
        entry_point = gym.spec(env_id).entry_point
        assert callable(load_env_creator(entry_point)), f"{env_id}: {entry_point}"
    assert gym.spec("sb3_fog/Kitchen-v0").entry_point == "sb3_fog.envs.kitchen.envs:KitchenStateEnv"


def test_layouts():
    assert layout_of(gym.make("sb3_fog/HalfCheetah-v0")).pitch_dim == 2
    assert LAYOUTS["sb3_fog/Ant-v0"].position_dims == (0, 1)
    with pytest.raises(KeyError, match="no state layout"):
        layout_of(gym.make("Pendulum-v1"))


def test_halfcheetah_model_and_rollout_equal_gymnasiums_without_the_mass_warning(capfd):
    import mujoco
    from gymnasium.envs.mujoco import half_cheetah_v5

    from sb3_fog.envs.total_mass import load_model

    path = half_cheetah_v5.__file__.rsplit("/", 1)[0] + "/assets/half_cheetah.xml"
    ours = load_model(path)
    assert "settotalmass" not in capfd.readouterr().err  # compiled without the deprecated attribute
    reference = mujoco.MjModel.from_xml_path(path)
    arrays = [name for name in dir(reference) if not name.startswith("_") and isinstance(getattr(reference, name), np.ndarray)]
    assert len(arrays) > 50 and all(np.array_equal(getattr(ours, name), getattr(reference, name)) for name in arrays)

    env = gym.make("sb3_fog/HalfCheetah-v0")
    capfd.readouterr()
    gymnasium_env = gym.make("HalfCheetah-v5", exclude_current_positions_from_observation=False)
    rng = np.random.default_rng(0)
    obs_a, _ = env.reset(seed=3)
    obs_b, _ = gymnasium_env.reset(seed=3)
    np.testing.assert_array_equal(obs_a, obs_b)
    for _ in range(200):
        action = rng.uniform(-1, 1, 6).astype(np.float32)
        obs_a, reward_a, *_ = env.step(action)
        obs_b, reward_b, *_ = gymnasium_env.step(action)
        np.testing.assert_array_equal(obs_a, obs_b)
        assert reward_a == reward_b


def test_a_model_that_names_files_is_compiled_from_its_path(tmp_path):
    from sb3_fog.envs.total_mass import load_model

    (tmp_path / "part.xml").write_text('<mujocoinclude><geom size=".1" type="sphere"/></mujocoinclude>')
    (tmp_path / "main.xml").write_text(
        '<mujoco><compiler settotalmass="2"/><worldbody><body><freejoint/><include file="part.xml"/></body></worldbody></mujoco>'
    )
    assert load_model(tmp_path / "main.xml").body_mass.sum() == pytest.approx(2.0)


@pytest.mark.parametrize("env_id", ["sb3_fog/HalfCheetah-v0", "sb3_fog/Ant-v0"])
def test_state_env_videos_follow_the_body(env_id):
    """Frames come from the model's "track" camera (it follows the centre of mass); without a camera
    name Gymnasium renders from a free camera that stays at the start, and a run leaves the picture."""
    import mujoco

    env = gym.make(env_id, render_mode="rgb_array", width=64, height=48)
    env.reset(seed=0)
    env.render()
    model = env.unwrapped.model
    track = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, "track")
    assert track >= 0 and env.unwrapped.mujoco_renderer.camera_id == track
    assert model.cam_mode[track] == mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM
    env.close()


@pytest.mark.parametrize("env_id", ["sb3_fog/HalfCheetah-v0", "sb3_fog/Ant-v0"])
def test_rendering_first_then_training_does_not_crash(env_id):
    # in a fresh process: a frame from Gymnasium's renderer (a GL context), then torch's first Adam
    # step, which imports triton where it is installed; triton loaded after the GL context segfaults
    import subprocess
    import sys

    code = (
        "import gymnasium as gym, torch, sb3_fog\n"
        f"env = gym.make({env_id!r}, render_mode='rgb_array', width=32, height=32)\n"
        "env.reset(seed=0); frame = env.render(); env.close()\n"
        "p = torch.nn.Parameter(torch.zeros(2)); opt = torch.optim.Adam([p])\n"
        "p.sum().backward(); opt.step(); print('ok', frame.shape)\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "ok (32, 32, 3)" in done.stdout
