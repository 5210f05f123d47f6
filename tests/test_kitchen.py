"""Franka Kitchen: the MuJoCo 4 fix, the state and pixel envs, their info and the task-coverage metric."""

import copy
import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before anything imports mujoco: MuJoCo reads it only then

import sys  # noqa: E402
import types  # noqa: E402

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
import torch as th  # noqa: E402
from gymnasium.utils.env_checker import check_env  # noqa: E402

import sb3_fog  # noqa: E402, F401  (registers the other ids; the kitchen ids are registered below)
from sb3_fog import FoGWrapper  # noqa: E402
from sb3_fog.envs import (
    StateLayout,  # noqa: E402
    kitchen,  # noqa: E402
)
from sb3_fog.envs.kitchen import (  # noqa: E402
    KITCHEN_EPISODE_STEPS,
    KITCHEN_ID,
    KITCHEN_TASKS,
    PIXEL_KITCHEN_ID,
    KitchenRenderer,
    achieved_tasks,
    joint_type_fix,  # noqa: E402
    kitchen_layouts,
    patch_joint_type_comparison,
    register_kitchen_envs,
    use_collision_meshes_for_arm,
)
from sb3_fog.envs.rendering import backend_available, import_mujoco  # noqa: E402
from sb3_fog.evaluation.metrics import kitchen_task_coverage, tasks_achieved_per_trajectory  # noqa: E402

th.set_num_threads(1)

gymnasium_robotics = pytest.importorskip("gymnasium_robotics")
from gymnasium_robotics.envs.franka_kitchen.kitchen_env import OBS_ELEMENT_GOALS, OBS_ELEMENT_INDICES  # noqa: E402
from gymnasium_robotics.utils import mujoco_utils  # noqa: E402

_BACKEND = os.environ["MUJOCO_GL"]
_CAN_RENDER = _BACKEND not in ("egl", "osmesa") or backend_available(_BACKEND)
needs_rendering = pytest.mark.skipif(not _CAN_RENDER, reason=f"MUJOCO_GL={_BACKEND} but its libraries are not installed")

register_kitchen_envs()
mujoco = import_mujoco()


# Building a kitchen takes 1-4 s on two cores: one env per id serves the whole module.
@pytest.fixture(scope="module")
def state_env():
    env = gym.make(KITCHEN_ID)
    yield env
    env.close()


@pytest.fixture(scope="module")
def pixel_env():
    if not _CAN_RENDER:
        pytest.skip(f"MUJOCO_GL={_BACKEND} but its libraries are not installed")
    env = gym.make(PIXEL_KITCHEN_ID)
    yield env
    env.close()


def _qpos_with_goal(qpos: np.ndarray, *tasks: str) -> np.ndarray:
    qpos = qpos.copy()
    for task in tasks:
        qpos[OBS_ELEMENT_INDICES[task]] = OBS_ELEMENT_GOALS[task]
    return qpos


# --- the MuJoCo 4 fix -----------------------------------------------------------------------------
def test_patch_makes_franka_kitchen_run():
    patch_joint_type_comparison()
    gym.register_envs(gymnasium_robotics)
    env = gym.make("FrankaKitchen-v1", disable_env_checker=True)  # its shared goal dict is its own business
    obs, _ = env.reset(seed=0)
    for _ in range(3):
        obs, *_ = env.step(env.action_space.sample())
    assert obs["observation"].shape == (59,)
    env.close()


def test_patch_is_idempotent_and_reaches_modules_that_imported_by_name(monkeypatch):
    def broken_get_joint_qpos(model, data, name):  # the failure of gymnasium-robotics 1.4.2 on MuJoCo 4
        raise AssertionError

    user = types.ModuleType("gymnasium_robotics._sb3_fog_test_user")
    user.get_joint_qpos = broken_get_joint_qpos  # as `from ...mujoco_utils import get_joint_qpos` leaves it
    user.get_joint_qvel = mujoco_utils.get_joint_qvel
    monkeypatch.setitem(sys.modules, user.__name__, user)
    monkeypatch.setattr(mujoco_utils, "get_joint_qpos", broken_get_joint_qpos)
    monkeypatch.setattr(joint_type_fix, "_patched", None)

    assert patch_joint_type_comparison() == ("get_joint_qpos",)  # the others work (already replaced here)
    assert mujoco_utils.get_joint_qpos is kitchen.get_joint_qpos
    assert user.get_joint_qpos is kitchen.get_joint_qpos
    assert patch_joint_type_comparison() == ("get_joint_qpos",)


def test_joint_helpers_on_every_joint_type():
    model = mujoco.MjModel.from_xml_string(
        """<mujoco><worldbody>
        <body><freejoint name="free"/><geom size=".1"/></body>
        <body pos="1 0 0"><joint name="ball" type="ball"/><geom size=".1"/>
          <body><joint name="hinge" type="hinge"/><joint name="slide" type="slide"/><geom size=".1"/></body>
        </body></worldbody></mujoco>"""
    )
    data = mujoco.MjData(model)
    data.qpos[:] = np.arange(model.nq)
    data.qvel[:] = -np.arange(model.nv)
    shapes = {
        name: (kitchen.get_joint_qpos(model, data, name).shape, kitchen.get_joint_qvel(model, data, name).shape)
        for name in ("free", "ball", "hinge", "slide")
    }
    assert shapes == {"free": ((7,), (6,)), "ball": ((4,), (3,)), "hinge": ((1,), (1,)), "slide": ((1,), (1,))}
    np.testing.assert_array_equal(kitchen.get_joint_qpos(model, data, "ball"), [7, 8, 9, 10])
    np.testing.assert_array_equal(kitchen.get_joint_qvel(model, data, "hinge"), [-9])
    kitchen.set_joint_qpos(model, data, "slide", 0.5)
    kitchen.set_joint_qvel(model, data, "free", np.ones(6))
    assert data.qpos[12] == 0.5 and np.all(data.qvel[:6] == 1.0)
    with pytest.raises(ValueError, match="no joint named 'elbow'"):
        kitchen.get_joint_qpos(model, data, "elbow")


# --- the envs -------------------------------------------------------------------------------------
def test_state_env_passes_the_env_checker(state_env):
    check_env(state_env, skip_render_check=True)


@needs_rendering
def test_pixel_env_passes_the_env_checker(pixel_env):
    check_env(pixel_env, skip_render_check=True)


@pytest.mark.parametrize(
    "fixture, shape, dtype",
    [("state_env", (59,), np.float64), pytest.param("pixel_env", (64, 64, 9), np.uint8, marks=needs_rendering)],
)
def test_spaces_and_info(request, fixture, shape, dtype):
    env = request.getfixturevalue(fixture)
    assert env.observation_space.shape == shape and env.observation_space.dtype == dtype
    assert env.action_space.shape == (9,)
    assert env.spec.max_episode_steps == KITCHEN_EPISODE_STEPS == 50
    obs, info = env.reset(seed=1)
    assert obs.shape == shape and obs.dtype == dtype
    assert set(info) == {"tasks_achieved", "eef_position", "true_state", "qpos"}
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert info["task_reward_base"] == reward == 0.0
    site = env.unwrapped.data.site(kitchen.END_EFFECTOR_SITE).xpos
    np.testing.assert_allclose(info["eef_position"], site)
    np.testing.assert_array_equal(info["true_state"], info["eef_position"])
    assert info["true_state"].shape == (3,) and 1.0 < info["true_state"][2] < 3.0  # above the floor


def test_layouts_and_registration():
    layouts = kitchen_layouts()
    assert layouts == {
        KITCHEN_ID: StateLayout(position_dims=(0, 1), state_key="true_state", counts_tasks=True),
        PIXEL_KITCHEN_ID: StateLayout(position_dims=(0, 1), state_key="true_state", counts_tasks=True),
    }
    assert kitchen.KITCHEN_LAYOUTS == layouts
    register_kitchen_envs()  # idempotent


def test_no_termination_over_a_full_episode_even_with_every_task_done(state_env):
    _, info = state_env.reset(seed=0)
    state_env.unwrapped.set_state(_qpos_with_goal(info["qpos"], *KITCHEN_TASKS), np.zeros(29))
    steps, done = 0, False
    while not done:
        _, reward, terminated, truncated, info = state_env.step(np.zeros(9))
        assert not terminated
        done = truncated
        steps += 1
        if steps == 1:  # with every task done the base env (terminate_on_tasks_completed=True) would stop here
            assert sorted(info["tasks_achieved"]) == sorted(KITCHEN_TASKS)
            assert reward == 2 * len(KITCHEN_TASKS)  # the base's reward (tasks achieved) at both repeats
    assert steps == 50


@pytest.mark.parametrize("task", KITCHEN_TASKS)
def test_tasks_achieved_at_the_goal_configuration(state_env, task):
    _, info = state_env.reset(seed=0)
    assert info["tasks_achieved"] == []
    state_env.unwrapped.set_state(_qpos_with_goal(info["qpos"], task), np.zeros(29))
    assert state_env.unwrapped.current_info()["tasks_achieved"] == [task]


def test_microwave_stays_achieved_after_a_step_and_is_not_removed(state_env):
    _, info = state_env.reset(seed=0)
    state_env.unwrapped.set_state(_qpos_with_goal(info["qpos"], "microwave"), np.zeros(29))
    for _ in range(2):  # the base env would drop a completed task from its own list after the first step
        _, reward, _, _, info = state_env.step(np.zeros(9))
        assert info["tasks_achieved"] == ["microwave"] and reward == 2.0
    _, info = state_env.reset(seed=0)
    assert info["tasks_achieved"] == []


def test_achieved_tasks_function():
    qpos = np.zeros(30)
    assert achieved_tasks(qpos) == []
    qpos[OBS_ELEMENT_INDICES["slide cabinet"]] = OBS_ELEMENT_GOALS["slide cabinet"] - 0.25  # within 0.3
    assert achieved_tasks(qpos) == ["slide cabinet"]
    assert achieved_tasks(qpos, threshold=0.2) == []
    with pytest.raises(ValueError, match="unknown kitchen task 'oven'"):
        achieved_tasks(qpos, tasks=["oven"])


@needs_rendering
def test_pixel_frames_show_the_arm_moving(pixel_env):
    obs, info = pixel_env.reset(seed=0)
    first = obs[..., -3:].copy()
    assert first.std() > 10  # a kitchen, not a blank frame
    np.testing.assert_array_equal(obs[..., :3], first)  # at reset the first frame fills the stack
    action = np.array([1.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    for _ in range(5):
        previous = obs
        obs, _, _, _, moved = pixel_env.step(action)
        np.testing.assert_array_equal(obs[..., :6], previous[..., 3:])  # the stack shifts, newest last
    assert np.linalg.norm(moved["eef_position"] - info["eef_position"]) > 0.1
    changed = np.abs(obs[..., -3:].astype(int) - first.astype(int)).max(axis=-1) > 30
    assert changed.mean() > 0.02  # the arm covers other pixels now


@needs_rendering
def test_coarse_arm_changes_only_the_render_copy(state_env):
    model = state_env.unwrapped.model
    groups = model.geom_group.copy()
    renderer = KitchenRenderer(model, width=16, height=16)
    renderer.close()
    np.testing.assert_array_equal(model.geom_group, groups)  # the simulated model is untouched

    def visible_mesh_faces(m):
        meshes = (m.geom_type == mujoco.mjtGeom.mjGEOM_MESH) & (m.geom_group < 3)
        return int(sum(m.mesh_facenum[m.geom_dataid[g]] for g in np.flatnonzero(meshes)))

    coarse = copy.deepcopy(model)
    use_collision_meshes_for_arm(coarse)
    assert visible_mesh_faces(coarse) < visible_mesh_faces(model) / 5


# --- the metric -----------------------------------------------------------------------------------
def test_kitchen_task_coverage():
    assert kitchen_task_coverage([]) == 0
    assert kitchen_task_coverage([[], set()]) == 0
    assert kitchen_task_coverage([["microwave"], ["microwave", "kettle"], []]) == 2
    assert kitchen_task_coverage([KITCHEN_TASKS, ["kettle"]]) == 7
    with pytest.raises(TypeError, match="wrap it in a list"):
        kitchen_task_coverage(["microwave"])
    infos = [
        [{"tasks_achieved": []}, {"tasks_achieved": ["kettle"]}, {"tasks_achieved": []}],
        [{"tasks_achieved": ["light switch", "kettle"]}],
    ]
    per_trajectory = tasks_achieved_per_trajectory(infos)
    assert per_trajectory == [{"kettle"}, {"light switch", "kettle"}]
    assert kitchen_task_coverage(per_trajectory) == 2


# --- with FoG -------------------------------------------------------------------------------------
def test_fog_wrapper_on_the_state_env(state_env):
    env = FoGWrapper(state_env, skill_dim=2, seed=0)
    obs, info = env.reset(seed=0)
    assert obs.shape == (61,) and info["state"].shape == (59,)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert obs.shape == (61,) and np.isfinite(reward) and "tasks_achieved" in info
    assert info["true_state"].shape == (3,)


@needs_rendering
def test_fog_wrapper_on_the_pixel_env(pixel_env):
    env = FoGWrapper(pixel_env, skill_dim=2, seed=0)
    assert isinstance(env.observation_space, gym.spaces.Dict) and set(env.observation_space.spaces) == {"pixels", "skill"}
    obs, _ = env.reset(seed=0)
    assert obs["pixels"].shape == (9, 64, 64) and obs["pixels"].dtype == np.uint8 and obs["skill"].shape == (2,)
    obs, reward, _, _, info = env.step(env.action_space.sample())
    assert obs["pixels"].shape == (9, 64, 64) and np.isfinite(reward) and "tasks_achieved" in info


def test_evaluation_reports_the_kitchen_task_coverage():
    import gymnasium as gym

    from sb3_fog import FoGWrapper, evaluate_skills

    result = evaluate_skills(None, FoGWrapper(gym.make("sb3_fog/Kitchen-v0"), skill_dim=2), n_skills=2)
    assert result.task_coverage == len(set().union(*(t.tasks_achieved for t in result.trajectories)))
    assert "task_coverage" in result.metrics() and result.trajectories[0].states.shape == (51, 3)
