"""The paper's prompt for an LLM-written state score (appendix "Prompts Used")."""

from __future__ import annotations

from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np


@dataclass(frozen=True)
class EnvDescription:
    """What the LLM is told about an environment.

    :param task: one paragraph on the robot and its world.
    :param state: one line per state dimension, in order.
    :param action: one paragraph on the action space.
    :param notes: extra facts (e.g. "the agent always starts at [0, 0]").
    :param hints: facts beyond the paper's descriptions that help an LLM write a robust function
        (e.g. HalfCheetah's unlimited pitch hinge); given only with ``describe_env(..., hints=True)``.
    """

    task: str
    state: tuple[str, ...]
    action: str
    notes: tuple[str, ...] = field(default_factory=tuple)
    hints: tuple[str, ...] = field(default_factory=tuple)


_CHEETAH_JOINTS = ("back thigh", "back shin", "back foot", "front thigh", "front shin", "front foot")
_ANT_JOINTS = ("hip 1", "ankle 1", "hip 2", "ankle 2", "hip 3", "ankle 3", "hip 4", "ankle 4")

DESCRIPTIONS: dict[str, EnvDescription] = {
    "sb3_fog/HalfCheetah-v0": EnvDescription(
        task="HalfCheetah (MuJoCo): a 2-D cat-like robot with a torso and two legs (back and front, each with "
        "thigh, shin and foot) that moves in the x-z plane. The torso can pitch freely, so the robot can flip "
        "over onto its back.",
        state=(
            "x position of the front tip (m)",
            "z position (height) of the front tip (m)",
            "angle of the front tip (torso pitch, rad); 0 is upright",
            *(f"angle of the {joint} joint (rad)" for joint in _CHEETAH_JOINTS),
            "velocity of the front tip along x (m/s)",
            "velocity of the front tip along z (m/s)",
            "angular velocity of the front tip (rad/s)",
            *(f"angular velocity of the {joint} joint (rad/s)" for joint in _CHEETAH_JOINTS),
        ),
        action="6 torques in [-1, 1] applied to the back thigh, back shin, back foot, front thigh, front shin and "
        "front foot joints.",
        # Not in the paper's prompt: with it an LLM tends to write a cosine test that forgives full rolls.
        hints=("The torso pitch hinge (state[2]) is unlimited: a full roll adds 2 pi to the angle.",),
    ),
    "sb3_fog/Ant-v0": EnvDescription(
        task="Ant (MuJoCo): a 3-D four-legged robot (a torso and four legs of two links each) that walks on a "
        "plane; x points east, y points north.",
        state=(
            "x position of the torso (m)",
            "y position of the torso (m)",
            "z position (height) of the torso (m)",
            "torso orientation quaternion, w component",
            "torso orientation quaternion, x component",
            "torso orientation quaternion, y component",
            "torso orientation quaternion, z component",
            *(f"angle of the {joint} joint (rad)" for joint in _ANT_JOINTS),
            "torso velocity along x (m/s)",
            "torso velocity along y (m/s)",
            "torso velocity along z (m/s)",
            "torso angular velocity about x (rad/s)",
            "torso angular velocity about y (rad/s)",
            "torso angular velocity about z (rad/s)",
            *(f"angular velocity of the {joint} joint (rad/s)" for joint in _ANT_JOINTS),
        ),
        action="8 torques in [-1, 1] applied to the hip and ankle joints of the four legs.",
        notes=("The agent always starts at [0, 0].",),
    ),
    "sb3_fog/PointNav-v0": EnvDescription(
        task="PointNav: a point moving on an open 2-D plane; x points east, y points north.",
        state=("x position of the point", "y position of the point"),
        action="2 numbers in [-1, 1]: the move along x and along y in this step.",
        notes=("The agent always starts at [0, 0].",),
    ),
}


def describe_env(
    env_id: str, state_description: list[str] | None = None, task: str | None = None, hints: bool = False
) -> EnvDescription:
    """The description of a registered env, or one built from the env's spaces and the given texts.

    :param env_id: a Gymnasium id.
    :param state_description: one line per state dimension (required for envs not in :data:`DESCRIPTIONS`
        unless you accept "dimension i" lines).
    :param task: replaces the task paragraph.
    :param hints: add the env's :attr:`EnvDescription.hints` to its notes (off: the paper's prompt).
    """
    known = DESCRIPTIONS.get(env_id)
    env = gym.make(env_id)
    try:
        space = env.observation_space
        if not isinstance(space, gym.spaces.Box) or len(space.shape) != 1:
            raise TypeError(f"LLM state scores need a flat Box observation; {env_id} has {space}")
        dims = space.shape[0]
        if state_description is not None:
            state = tuple(state_description)
        elif known is not None:
            state = known.state
        else:
            state = tuple(f"dimension {i} (bounds {space.low[i]:g} to {space.high[i]:g})" for i in range(dims))
        if len(state) != dims:
            raise ValueError(f"{env_id} has {dims} state dimensions but {len(state)} are described")
        action = known.action if known else f"a Box of shape {env.action_space.shape}: {env.action_space}"
        task_text = task or (known.task if known else f"the Gymnasium environment {env_id}")
        notes = (*known.notes, *(known.hints if hints else ())) if known else ()
        return EnvDescription(task_text, state, action, notes)
    finally:
        env.close()


def build_prompt(description: EnvDescription, intention: str, alpha: float = 0.0, function_name: str = "score") -> str:
    """The paper's prompt: task, every state dimension, the action space, the intention, the contract."""
    if not intention.strip():
        raise ValueError("the intention must say what the agent should (not) do")
    state_lines = "\n".join(f"  state[{i}]: {line}" for i, line in enumerate(description.state))
    notes = "".join(f"\n{note}" for note in description.notes)
    return f"""Task: {description.task}

State space: the state is a 1-D numpy array of {len(description.state)} floats:
{state_lines}

Action space: {description.action}{notes}

Intention: {intention.strip()}

According to the given info, write a Python function `{function_name}(state)` that checks whether the state \
satisfies the intention. If yes, it returns 1.0, otherwise {alpha:g}.
Contract:
- it takes one state (a numpy array of shape ({len(description.state)},)) and returns a float: 1.0 or {alpha:g};
- it may use only the modules `math` and `numpy` (as `import numpy as np`); no other imports, no files, no network,
  no printing, no global state;
- it is plain code that sb3_fog's checks accept: no type annotations, decorators, classes, try / except
  or names starting with `_`;
- it is pure, deterministic and fast (well under a millisecond).
Answer with a single ```python code block that holds the function (and the imports it needs), nothing else."""


def random_rollout_states(env_id: str, n_states: int = 300, seed: int = 0) -> np.ndarray:
    """Raw states from uniform-random rollouts, for the trial run of a generated function."""
    env = gym.make(env_id)
    env.action_space.seed(seed)
    states = [env.reset(seed=seed)[0]]
    while len(states) < n_states:
        obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
        states.append(obs)
        if terminated or truncated:
            states.append(env.reset()[0])
    env.close()
    return np.asarray(states[:n_states], dtype=np.float64)
