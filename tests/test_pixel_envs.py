"""The pixel envs: spaces, frame stacking, action repeat, floors, true state and the Puppet."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before anything imports mujoco: MuJoCo reads it only then

import pickle  # noqa: E402

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
import torch as th  # noqa: E402
from gymnasium.utils.env_checker import check_env  # noqa: E402

from sb3_fog.envs import StateLayout  # noqa: E402
from sb3_fog.envs.pixel import (  # noqa: E402
    HALFCHEETAH_FRAMES_ID,
    PIXEL_CHEETAH_ID,
    PIXEL_HUMANOID_ID,
    PIXEL_LAYOUT_DIMS,
    PIXEL_PUPPET_ID,
    PIXEL_QUADRUPED_ID,
    BilinearGradientFloor,
    FrameStack,
    LinearGradientFloor,
    PixelCheetahEnv,
    PixelHumanoidEnv,
    PixelPuppetEnv,
    PixelQuadrupedEnv,
    pixel_layouts,
    register_pixel_envs,
)
from sb3_fog.envs.rendering import backend_available  # noqa: E402

th.set_num_threads(1)

_BACKEND = os.environ["MUJOCO_GL"]
if _BACKEND in ("egl", "osmesa") and not backend_available(_BACKEND):
    pytest.skip(f"MUJOCO_GL={_BACKEND} but its libraries are not installed", allow_module_level=True)

register_pixel_envs()

ENV_CLASSES = {
    PIXEL_CHEETAH_ID: PixelCheetahEnv,
    PIXEL_QUADRUPED_ID: PixelQuadrupedEnv,
    PIXEL_HUMANOID_ID: PixelHumanoidEnv,
    PIXEL_PUPPET_ID: PixelPuppetEnv,
}
EPISODE_STEPS = {PIXEL_CHEETAH_ID: 200, PIXEL_QUADRUPED_ID: 400, PIXEL_HUMANOID_ID: 400, PIXEL_PUPPET_ID: 400}
ALL_IDS = list(ENV_CLASSES)


@pytest.fixture(params=ALL_IDS)
def env_id(request):
    return request.param


@pytest.fixture
def env(env_id):
    env = ENV_CLASSES[env_id]()
    yield env
    env.close()


def moved_to(env, x: float, y: float = 0.0) -> np.ndarray:
    """The frame with the body teleported to (x, y), at rest."""
    qpos = env.data.qpos.copy()
    qpos[0] = x
    if not isinstance(env, PixelCheetahEnv):
        qpos[1] = y
    env.set_state(qpos, np.zeros_like(env.data.qvel))
    return env.render_frame()


def floor_colour(frame: np.ndarray) -> np.ndarray:
    """Mean RGB of the bottom quarter of a frame, where the floor under and before the agent is."""
    return frame[-frame.shape[0] // 4 :].reshape(-1, 3).mean(axis=0)


def test_ids_are_registered_with_episode_lengths():
    register_pixel_envs()  # idempotent
    for env_id, steps in EPISODE_STEPS.items():
        assert gym.spec(env_id).max_episode_steps == steps


def test_check_env(env):
    check_env(env, skip_render_check=True)


def test_make_and_spaces(env_id):
    env = gym.make(env_id)
    obs, info = env.reset(seed=0)
    assert env.observation_space == gym.spaces.Box(0, 255, (64, 64, 9), np.uint8)
    assert obs.shape == (64, 64, 9) and obs.dtype == np.uint8 and env.observation_space.contains(obs)
    for _ in range(3):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert env.observation_space.contains(obs) and isinstance(reward, float)
        assert not terminated and not truncated
    env.close()


def test_frames_are_stacked_oldest_first(env):
    obs, _ = env.reset(seed=1)
    assert np.array_equal(obs[..., 0:3], obs[..., 6:9]) and np.array_equal(obs[..., 3:6], obs[..., 6:9])
    previous = obs
    for _ in range(2):
        obs, *_ = env.step(env.action_space.sample())
        assert np.array_equal(obs[..., :6], previous[..., 3:])  # shifted by one frame
        assert np.array_equal(obs[..., 6:], env.render_frame())  # the newest frame is the current state
        previous = obs
    assert obs[..., 6:].std() > 5  # not a constant frame


def test_action_repeat_sums_base_rewards_and_keeps_gymnasium_physics():
    # A twin stepped through its base env directly: same physics (the kinematics refresh before each
    # frame must not change it) and the pixel env's reward is the sum of two base rewards.
    env, twin = PixelCheetahEnv(), PixelCheetahEnv()
    env.reset(seed=3)
    twin.base.reset(seed=3)
    actions = np.random.default_rng(0).uniform(-1, 1, size=(5, 6))
    for action in actions:
        _, reward, _, _, info = env.step(action)
        twin_rewards = [twin.base.step(action)[1] for _ in range(2)]
        assert reward == pytest.approx(sum(twin_rewards)) and reward == info["task_reward_base"]
    np.testing.assert_array_equal(env.data.qpos, twin.base.data.qpos)
    assert env.dt == pytest.approx(2 * env.base.dt) and env.data.time == pytest.approx(5 * env.dt)
    env.close()
    twin.close()


def test_humanoid_physics_matches_gymnasium():
    env, twin = PixelHumanoidEnv(), PixelHumanoidEnv()
    env.reset(seed=4)
    twin.base.reset(seed=4)
    for action in np.random.default_rng(1).uniform(-0.4, 0.4, size=(10, 17)):
        env.step(action)
        twin.base.step(action)
        twin.base.step(action)
    np.testing.assert_array_equal(env.data.qpos, twin.base.data.qpos)
    env.close()
    twin.close()


def test_info_holds_the_true_state(env_id, env):
    _, info = env.reset(seed=0)
    _, _, _, _, info = env.step(env.action_space.sample())
    qpos = env.data.qpos
    assert np.array_equal(info["qpos"], qpos) and info["qpos"] is not qpos
    assert info["x_position"] == qpos[0]
    dims, pitch_dim = PIXEL_LAYOUT_DIMS[env_id]
    assert info["true_state"][dims[0]] == info["x_position"]
    if env_id == PIXEL_CHEETAH_ID:
        assert info["y_position"] == 0.0 and info["pitch"] == qpos[2]
        assert info["true_state"][pitch_dim] == info["pitch"]
    else:
        assert info["y_position"] == qpos[1] and info["true_state"][dims[1]] == info["y_position"]
        assert info["z_position"] == pytest.approx(qpos[2])  # the torso is the free root body
        assert "pitch" not in info


def test_layouts_index_true_state():
    layouts = pixel_layouts()
    # and HalfCheetahFrames-v0, whose observation is the state itself
    assert set(layouts) == {*ALL_IDS, HALFCHEETAH_FRAMES_ID}
    assert layouts[HALFCHEETAH_FRAMES_ID] == StateLayout(position_dims=(0,), pitch_dim=2)
    assert layouts[PIXEL_CHEETAH_ID] == StateLayout(position_dims=(0,), pitch_dim=2, state_key="true_state")
    assert all(layouts[env_id] == StateLayout(position_dims=(0, 1), state_key="true_state") for env_id in ALL_IDS[1:])
    from sb3_fog.envs import LAYOUTS

    assert all(LAYOUTS[env_id] == layouts[env_id] for env_id in ALL_IDS)  # registered on import sb3_fog
    from sb3_fog.envs.pixel import PIXEL_LAYOUTS

    assert PIXEL_LAYOUTS == layouts


def test_floor_colour_under_the_agent_shows_x(env_id, env):
    env.reset(seed=0)
    left, right = floor_colour(moved_to(env, -20.0)), floor_colour(moved_to(env, 20.0))
    assert np.abs(left - right).sum() > 40, (left, right)
    if env_id == PIXEL_CHEETAH_ID:  # green-blue on the left, yellow-orange on the right
        assert left[2] > left[0] and right[0] > right[2] + 50


@pytest.mark.parametrize("env_id", [PIXEL_QUADRUPED_ID, PIXEL_HUMANOID_ID, PIXEL_PUPPET_ID])  # 2-D floors
def test_floor_colour_shows_y_and_the_pink_quadrant(env_id, env):
    env.reset(seed=0)
    south, north = floor_colour(moved_to(env, 0.0, -20.0)), floor_colour(moved_to(env, 0.0, 20.0))
    assert np.abs(south - north).sum() > 40, (south, north)
    if env_id == PIXEL_QUADRUPED_ID:  # pink-purple bottom-left (red and blue above green), teal top-right
        pink, teal = floor_colour(moved_to(env, -40.0, -40.0)), floor_colour(moved_to(env, 40.0, 40.0))
        assert min(pink[0], pink[2]) > pink[1] + 40 and teal[1] > teal[0] + 40, (pink, teal)


def test_puppet_stays_upright_where_the_humanoid_falls():
    def heights_and_uprightness(env):
        env.reset(seed=0)
        env.action_space.seed(0)
        heights, up = [], []
        for _ in range(200):
            _, _, terminated, _, info = env.step(env.action_space.sample())
            assert not terminated  # no early termination, even lying on the floor
            heights.append(info["z_position"])
            up.append(env.data.xmat[env.model.body("torso").id][8])  # z of the torso's up axis
        env.close()
        return np.array(heights), np.array(up)

    humanoid_z, _ = heights_and_uprightness(PixelHumanoidEnv())
    puppet_z, puppet_up = heights_and_uprightness(PixelPuppetEnv())
    assert humanoid_z.min() < 1.0  # Gymnasium's "healthy" range starts at 1.0
    assert puppet_z.min() > 1.0 and puppet_up.min() > 0.7


def test_puppet_anchor_follows_and_lets_it_move():
    env = PixelPuppetEnv()
    env.reset(seed=1)
    torso = env.model.body("torso").id
    x_start = env.data.qpos[0]
    for _ in range(50):
        env.data.xfrc_applied[torso, 0] = 100.0  # a steady push along +x
        _, _, _, _, info = env.step(np.zeros(env.action_space.shape))
    assert info["x_position"] - x_start > 1.0 and info["z_position"] > 1.0
    anchor, head = env.data.mocap_pos[0], env.data.site("sb3fog_head").xpos
    assert np.linalg.norm(anchor[:2] - head[:2]) < 0.1 and anchor[2] == pytest.approx(env.string.anchor_height)
    env.close()


def test_render_modes():
    env = gym.make(PIXEL_CHEETAH_ID, render_mode="rgb_array")
    env.reset(seed=0)
    assert env.render().shape == (64, 64, 3)
    env.close()
    quiet = PixelCheetahEnv()
    with pytest.warns(UserWarning, match="render_mode"):
        assert quiet.render() is None
    quiet.close()


def test_custom_frame_size_and_stack():
    env = PixelQuadrupedEnv(width=32, height=48, frame_stack=2, action_repeat=1)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (48, 32, 6) and env.dt == pytest.approx(env.base.dt)
    env.close()


def test_pickle_rebuilds_the_env():
    env = PixelCheetahEnv(action_repeat=3)
    clone = pickle.loads(pickle.dumps(env))
    assert clone.action_repeat == 3 and clone.observation_space == env.observation_space
    env.close()
    clone.close()


def test_bad_arguments_are_rejected():
    env = PixelCheetahEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="actions of shape"):
        env.step(np.zeros(5))
    env.close()
    with pytest.raises(ValueError, match="action_repeat"):
        PixelCheetahEnv(action_repeat=0)
    with pytest.raises(ValueError, match="render_mode"):
        PixelCheetahEnv(render_mode="human")


def test_floors_validate_and_map_texels_to_the_plane():
    floor = BilinearGradientFloor(
        south_west=(1, 0, 0), south_east=(0, 1, 0), north_west=(0, 0, 1), north_east=(1, 1, 1),
        span=5.0, half_size=(5.0, 5.0), grid_spacing=None,
    )
    texture = floor.texture()
    assert texture.shape == (40, 40, 3) and not texture.flags.writeable
    # Row 0 is the +y edge and column 0 the -x edge (how MuJoCo lays a texture on a plane).
    north_west, south_west, south_east = texture[0, 0], texture[-1, 0], texture[-1, -1]
    assert north_west.argmax() == 2 and south_west.argmax() == 0 and south_east.argmax() == 1
    assert min(north_west.max(), south_west.max(), south_east.max()) > 240
    with pytest.raises(ValueError, match="span"):
        LinearGradientFloor(stops=((-1, (0, 0, 0)), (1, (1, 1, 1))), span=0.0, half_size=(1.0, 1.0))
    with pytest.raises(ValueError, match="increasing"):
        LinearGradientFloor(stops=((1, (0, 0, 0)), (-1, (1, 1, 1))), span=1.0, half_size=(1.0, 1.0))
    with pytest.raises(ValueError, match="RGB"):
        LinearGradientFloor(stops=((-1, (0, 0, 2)), (1, (1, 1, 1))), span=1.0, half_size=(1.0, 1.0))


def test_frame_stack_rejects_bad_size():
    with pytest.raises(ValueError, match="n_frames"):
        FrameStack(n_frames=0, height=4, width=4)
