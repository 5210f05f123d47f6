"""Downstream use of learned skills: a high-level SAC picks a frozen skill every K steps.

The paper (appendix "Downstream Tasks", after METRA) trains a controller that selects a skill
``z`` every ``K = 50`` steps; the frozen skill policy ``pi(a | s, z)`` acts for those K steps; the
task is to reach a goal ``g ~ U[-10, 10]`` (Cheetah: along x; Ant / Quadruped: a 2-D box), with a
reward of 10 when it is reached. Two wrappers build that task for any env and any trained model
(the controller also sees the share of the episode left; see :class:`SkillSelection` for why):

    env = SkillSelection(GoalReaching(gym.make("sb3_fog/HalfCheetah-v0")), skill_policy=FoG.load("fog.zip"))
    controller = SAC("MlpPolicy", env).learn(100_000)
"""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sb3_fog.envs import StateLayout, layout_of
from sb3_fog.envs.statistics import StateStatistics
from sb3_fog.evaluation import Predictor
from sb3_fog.info_keys import RAW_OBSERVATION, SKILL
from sb3_fog.skills import DiscreteSkills, SkillSpace


class GoalReaching(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Draws a goal position per episode; reward 10 (and the episode ends) when the agent reaches it.

    The position is read from ``info`` through the env's :class:`~sb3_fog.envs.StateLayout`
    (``info["state"]`` is filled in from the observation for state envs). The goal goes to
    ``info["goal"]``; the observation is unchanged (:class:`SkillSelection` shows the goal to the
    controller). Example::

        >>> env = GoalReaching(gym.make("sb3_fog/PointNav-v0"), low=-2.0, high=2.0, radius=1.0)
        >>> _, info = env.reset(seed=0)
        >>> info["goal"].shape
        (2,)

    :param env: a registered env with a layout (or pass ``layout``).
    :param low: lower bound of the goal along each position axis (paper: -10).
    :param high: upper bound (paper: 10).
    :param radius: the goal counts as reached within this distance.
    :param reward: the reward for reaching it (paper: 10).
    :param layout: where the position is; looked up for registered ids.
    """

    def __init__(
        self,
        env: gym.Env,
        low: float = -10.0,
        high: float = 10.0,
        radius: float = 1.0,
        reward: float = 10.0,
        layout: StateLayout | None = None,
    ) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, low=low, high=high, radius=radius, reward=reward, layout=layout)
        gym.Wrapper.__init__(self, env)
        if not low < high or radius <= 0:
            raise ValueError(f"need low < high and radius > 0, got low={low}, high={high}, radius={radius}")
        self.layout = layout or layout_of(env)
        self.low, self.high, self.radius, self.reward = float(low), float(high), float(radius), float(reward)
        self.goal = np.zeros(len(self.layout.position_dims), dtype=np.float32)

    def position(self, obs: Any, info: dict[str, Any]) -> np.ndarray:
        state = info.get(self.layout.state_key, obs if self.layout.state_key == RAW_OBSERVATION else None)
        if state is None:
            raise KeyError(
                f"GoalReaching reads the position from info[{self.layout.state_key!r}], which the env does not give"
            )
        return np.asarray(state, dtype=np.float32)[list(self.layout.position_dims)]

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict]:
        obs, info = self.env.reset(seed=seed, options=options)
        self.goal = self.np_random.uniform(self.low, self.high, size=self.goal.shape).astype(np.float32)
        info["goal"] = self.goal.copy()
        return obs, info

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict]:
        obs, _, terminated, truncated, info = self.env.step(action)
        reached = bool(np.linalg.norm(self.position(obs, info) - self.goal) <= self.radius)
        info["goal"], info["goal_reached"] = self.goal.copy(), reached
        return obs, self.reward if reached else 0.0, terminated or reached, truncated, info


class SkillSelection(gym.Wrapper):
    """The controller's env: one action picks a skill, which the frozen skill policy runs for K steps.

    The action is a Box in [-1, 1]^D: normalised to the unit sphere for continuous skills, its
    argmax for discrete ones. The observation is ``[state, goal, time left]`` (the goal from an inner
    :class:`GoalReaching`, if any; the time left as a share of the episode's env steps, with
    ``time_left``). The reward is the sum of the K steps' rewards; the episode ends when the inner
    one does. ``info["skill"]`` holds the skill that ran.

    Why the time left: a controller episode is short (200 env steps are 4 choices at K = 50), and
    SB3 bootstraps through a time-limit truncation, so without it every state looks about as good as
    reaching the goal (``gamma * V(s')`` of a state that never learns it is running out of time),
    and the controller's sparse reward barely shapes it. With the time left in the observation the
    task is a finite-horizon MDP, and its end is a true end: the time limit's truncation is passed
    on as ``terminated`` (``info["time_limit"] = True``). ``time_left=False`` keeps the paper's
    observation.

    :param env: the task env (e.g. :class:`GoalReaching` over a state env); flat Box observations.
    :param skill_policy: the trained model (FoG / METRA / LSD / SAC on FoGWrapper observations).
    :param skill_space: the model's skills; by default ``skill_policy.skill_space``.
    :param every: K, low-level steps per skill choice (paper: 50).
    :param deterministic: run the skill policy's mean action.
    :param state_normalization: the fixed statistics the skill policy's states were normalised with
        in training; by default the model's own (``skill_policy.state_normalization``, None for raw
        states). The controller itself sees the raw state.
    :param time_left: append the share of the episode's env steps left and end the episode as
        terminated at the time limit (see above); False gives the paper's ``[state, goal]``.
    :param max_episode_steps: the env steps of an episode, for ``time_left``; by default the env's
        ``spec.max_episode_steps``.
    """

    def __init__(
        self,
        env: gym.Env,
        skill_policy: Predictor,
        skill_space: SkillSpace | None = None,
        every: int = 50,
        deterministic: bool = True,
        state_normalization: StateStatistics | None = None,
        time_left: bool = True,
        max_episode_steps: int | None = None,
    ) -> None:
        super().__init__(env)
        if not isinstance(env.observation_space, spaces.Box) or len(env.observation_space.shape) != 1:
            raise TypeError(f"SkillSelection needs a flat Box observation, got {env.observation_space}")
        if every < 1:
            raise ValueError(f"every must be >= 1, got {every}")
        self.skills: SkillSpace = skill_space or skill_policy.skill_space  # type: ignore[attr-defined]
        self.skill_policy = skill_policy
        self.every = int(every)
        self.deterministic = deterministic
        self.state_normalization: StateStatistics | None = state_normalization or getattr(
            skill_policy, "state_normalization", None
        )
        self.time_left = time_left
        self.max_episode_steps = max_episode_steps or (env.spec.max_episode_steps if env.spec else None)
        if time_left and (self.max_episode_steps is None or self.max_episode_steps < 1):
            raise ValueError("time_left needs the episode length: pass max_episode_steps (the env's spec has none)")
        goal_dims = len(env.get_wrapper_attr("goal")) if _has_goal(env) else 0
        extra_low = [*np.full(goal_dims, -np.inf), *([0.0] if time_left else [])]
        extra_high = [*np.full(goal_dims, np.inf), *([1.0] if time_left else [])]
        self.observation_space = spaces.Box(
            np.concatenate([env.observation_space.low, extra_low]).astype(np.float32),
            np.concatenate([env.observation_space.high, extra_high]).astype(np.float32),
            dtype=np.float32,
        )
        self.action_space = spaces.Box(-1.0, 1.0, shape=(self.skills.dim,), dtype=np.float32)
        self._state: np.ndarray | None = None
        self._env_steps = 0

    def skill_of(self, action: np.ndarray) -> np.ndarray:
        """The skill an action selects."""
        action = np.asarray(action, dtype=np.float32)
        if isinstance(self.skills, DiscreteSkills):
            return self.skills.one_hot(int(np.argmax(action)))
        norm = float(np.linalg.norm(action))
        return (action / norm if norm > 1e-8 else self.skills.sample(np.random.default_rng(0))).astype(np.float32)

    def _observe(self, state: np.ndarray) -> np.ndarray:
        goal = self.env.get_wrapper_attr("goal") if _has_goal(self.env) else np.zeros(0, np.float32)
        time = [max(0.0, 1.0 - self._env_steps / self.max_episode_steps)] if self.time_left else []  # type: ignore[operator]
        return np.concatenate([np.asarray(state, dtype=np.float32), goal, np.asarray(time, dtype=np.float32)])

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        state, info = self.env.reset(seed=seed, options=options)
        self._state = np.asarray(state, dtype=np.float32)
        self._env_steps = 0
        return self._observe(self._state), info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        if self._state is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        skill = self.skill_of(action)
        total, terminated, truncated, info = 0.0, False, False, {}
        for _ in range(self.every):
            statistics = self.state_normalization
            policy_state = self._state if statistics is None else statistics.normalize(self._state)
            low_action, _ = self.skill_policy.predict(np.concatenate([policy_state, skill]), deterministic=self.deterministic)
            state, reward, terminated, truncated, info = self.env.step(low_action)
            self._state = np.asarray(state, dtype=np.float32)
            self._env_steps += 1
            total += float(reward)
            if terminated or truncated:
                break
        info[SKILL] = skill
        if self.time_left and truncated and not terminated:
            # the observation shows the time running out, so the time limit is the task's end
            terminated, truncated, info["time_limit"] = True, False, True
        return self._observe(self._state), total, terminated, truncated, info


def _has_goal(env: gym.Env) -> bool:
    try:
        env.get_wrapper_attr("goal")
    except AttributeError:
        return False
    return True
