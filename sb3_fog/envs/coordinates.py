"""StateCoordinates: where an env keeps named coordinates (pitch, y, x velocity) of its raw state.

The ready scores (:mod:`sb3_fog.scores.library`) read such coordinates, and one env id does not fix
where they are: Gymnasium's ``HalfCheetah-v5`` leaves x out of the observation by default (the pitch
is ``obs[1]``), ``sb3_fog/HalfCheetah-v0`` keeps it (``obs[2]``). :func:`state_coordinates_of`
reads the layout off the env itself: Gymnasium's HalfCheetah and Ant by their class and their
``exclude_current_positions_from_observation`` setting, sb3_fog's other envs by their id's record
(:data:`~sb3_fog.envs.ENV_RECORDS`: its :class:`~sb3_fog.envs.StateLayout`, or the body whose whole
state the observation is).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import gymnasium as gym

from sb3_fog.envs import ENV_RECORDS

#: Gymnasium's MuJoCo bodies (the module of the env class, without its ``_vN``): (the layout with the
#: positions in the observation, its coordinates, how many leading positions
#: ``exclude_current_positions_from_observation=True`` leaves out).
_MUJOCO_BODIES: dict[str, tuple[str, dict[str, int], int]] = {
    "half_cheetah": ("[x, z, pitch, 6 joint angles, 9 velocities]", {"x": 0, "pitch": 2, "x_velocity": 9}, 1),
    "ant": ("[x, y, z, quaternion (4), 8 joint angles, 14 velocities, ...]", {"x": 0, "y": 1, "x_velocity": 15}, 2),
}
_MUJOCO_PACKAGE = "gymnasium.envs.mujoco."


@dataclass(frozen=True)
class StateCoordinates:
    """Named coordinates of the raw state an env gives (its observation, or ``info[score_key]``).

    :param env: the env, as errors name it (id and shape).
    :param layout: the layout, in words (``"unknown"`` when none is known).
    :param indices: coordinate name -> index: ``"x"``, ``"y"``, ``"pitch"``, ``"x_velocity"``; only
        those the state holds.
    """

    env: str
    layout: str = "unknown"
    indices: dict[str, int] = field(default_factory=dict)

    @property
    def known(self) -> bool:
        """Whether the layout is known (a known layout may still lack a coordinate)."""
        return self.layout != "unknown"


def state_coordinates_of(env: gym.Env, score_key: str | None = None) -> StateCoordinates:
    """Where ``env``'s raw observation (or ``info[score_key]``) keeps its named coordinates.

    The layout is known for Gymnasium's HalfCheetah and Ant (v4, v5 and subclasses such as
    sb3_fog's, with or without positions) and for the ids whose record (:data:`sb3_fog.envs.ENV_RECORDS`)
    has a layout (e.g. the point env, and ``info["true_state"]`` of the pixel envs) or names the body
    whose whole state the observation is. It is unknown when a wrapper changes
    a MuJoCo body's observation shape (or makes the id's layout too short), and for any other env.

    :param env: the env whose states are scored (wrappers included).
    :param score_key: the info key that is scored instead of the observation, if any.
    """
    unwrapped = env.unwrapped
    spec = unwrapped.spec
    shape = env.observation_space.shape
    name = f"{spec.id if spec is not None else type(unwrapped).__name__} (observation shape {shape})"
    unknown = StateCoordinates(name)
    body = _mujoco_body(unwrapped)
    if score_key is None and body is not None:
        excluded = getattr(unwrapped, "_exclude_current_positions_from_observation", None)
        if excluded is None or shape != unwrapped.observation_space.shape:
            return unknown  # e.g. a wrapper reshapes the observation: nothing says where the coordinates went
        return _mujoco_coordinates(name, body, bool(excluded))
    record = ENV_RECORDS.get(spec.id) if spec is not None else None
    if score_key is None and record is not None and record.full_state_of is not None:
        return _mujoco_coordinates(name, record.full_state_of, excluded=False)
    layout = record.layout if record is not None else None
    if layout is None or layout.state_key != (score_key or "state"):
        return unknown
    indices = dict(zip(("x", "y"), layout.position_dims))
    if layout.pitch_dim is not None:
        indices["pitch"] = layout.pitch_dim
    if score_key is None and (len(shape) != 1 or max(indices.values(), default=-1) >= shape[0]):
        return unknown  # a wrapper changed the id's observation
    where = "observation" if score_key is None else f"info[{score_key!r}]"
    return StateCoordinates(name, f"{spec.id}'s {where}: {_describe(indices)}", indices)


def _mujoco_body(unwrapped: gym.Env) -> str | None:
    for cls in type(unwrapped).__mro__:
        module = cls.__module__
        if module.startswith(_MUJOCO_PACKAGE):
            body = module[len(_MUJOCO_PACKAGE):].rsplit("_v", 1)[0]
            if body in _MUJOCO_BODIES:
                return body
    return None


def _mujoco_coordinates(name: str, body: str, excluded: bool) -> StateCoordinates:
    full_layout, full, dropped = _MUJOCO_BODIES[body]
    title = "HalfCheetah" if body == "half_cheetah" else "Ant"
    if not excluded:
        return StateCoordinates(name, f"Gymnasium {title} with its position in the observation: {full_layout}", dict(full))
    indices = {key: index - dropped for key, index in full.items() if index >= dropped}
    layout = f"Gymnasium {title} with exclude_current_positions_from_observation=True (no position): {_describe(indices)}"
    return StateCoordinates(name, layout, indices)


def _describe(indices: dict[str, int]) -> str:
    return ", ".join(f"{key} = obs[{index}]" for key, index in sorted(indices.items(), key=lambda item: item[1]))
