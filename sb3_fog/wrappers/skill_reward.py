"""Replace the task reward by FoG's reward f(s') (phi(s') - phi(s))^T z, with phi trained online."""

from __future__ import annotations

import multiprocessing
import warnings
import weakref
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
import torch as th

from sb3_fog.phi import MetraPhi
from sb3_fog.skills import SkillSpace
from sb3_fog.wrappers.skill_observation import split_skill

#: What to do when several envs train a phi each: the warning's fix.
SEVERAL_PHIS_FIX = (
    "pass callback=PhiTrainingCallback() to learn (from sb3_fog import PhiTrainingCallback): it trains one phi for "
    "all envs, from all their transitions, and makes it model.phi, which model.save stores"
)
_SB3_WORKER_MODULE = "stable_baselines3.common.vec_env.subproc_vec_env"


def _in_sb3_subprocess_worker() -> bool:
    """Whether this process is one of SB3's ``SubprocVecEnv`` workers (its target is SB3's worker loop)."""
    target = getattr(multiprocessing.current_process(), "_target", None)
    return getattr(target, "__module__", None) == _SB3_WORKER_MODULE


class OnlinePhiTrainers:
    """Notices, once per process, envs that each train their own phi online where one phi is meant.

    Stock SAC on several :class:`SkillReward` envs without :class:`sb3_fog.PhiTrainingCallback`
    trains one phi per env: n rewards for one policy, and no ``model.phi`` to save. Nothing in SB3
    tells an env how many siblings it has, so this looks at the steps: envs of one process (a
    ``DummyVecEnv``, or an evaluation env beside the training env) step in turn, so one online
    trainer stepping again after another one with another phi means several phis; an env in a
    ``SubprocVecEnv`` worker that trains online trains a phi that never reaches the main process.
    """

    def __init__(self) -> None:
        self._seen: weakref.WeakSet[SkillReward] = weakref.WeakSet()
        self._last: weakref.ref[SkillReward] | None = None
        self.warned = False

    def stepped(self, wrapper: SkillReward) -> None:
        """Record an online phi-training step of ``wrapper``; warn the first time several phis show."""
        if self.warned:
            return
        last = self._last() if self._last is not None else None
        interleaved = wrapper in self._seen and last is not None and last is not wrapper and last.phi is not wrapper.phi
        self._seen.add(wrapper)
        self._last = weakref.ref(wrapper)
        if interleaved:
            self._warn("several envs of this process each train their own phi online (several training envs, or an "
                       "evaluation env beside the training env): each learns a different phi, so the policy is paid by "
                       "different rewards, and none is model.phi or saved with the model")
        elif _in_sb3_subprocess_worker():
            self._warn("an env in a SubprocVecEnv worker trains its own phi online: every env learns a different phi, "
                       "and none reaches the main process, so none is model.phi or saved with the model")

    def _warn(self, what: str) -> None:
        self.warned = True
        warnings.warn(f"FoGWrapper: {what}; {SEVERAL_PHIS_FIX}", UserWarning, stacklevel=3)


#: This process's watch over envs that train phi online.
ONLINE_PHI_TRAINERS = OnlinePhiTrainers()


class TransitionMemory:
    """A ring buffer of (s, s', z_reward, f(s')) that phi is trained on in the online path.

    :param capacity: the number of transitions kept.
    :param state_shape: the shape of what phi reads (``(state_dim,)`` or frames ``(C, H, W)``).
    :param skill_dim: the skill size.
    :param dtype: the storage type; by default uint8 for frames, float32 for states.
    """

    def __init__(
        self, capacity: int, state_shape: int | tuple[int, ...], skill_dim: int, dtype: type | None = None
    ) -> None:
        if capacity < 1:
            raise ValueError(f"capacity must be >= 1, got {capacity}")
        shape = (state_shape,) if isinstance(state_shape, int) else tuple(state_shape)
        dtype = dtype if dtype is not None else (np.uint8 if len(shape) == 3 else np.float32)
        self.states = np.zeros((capacity, *shape), dtype=dtype)
        self.next_states = np.zeros((capacity, *shape), dtype=dtype)
        self.reward_skills = np.zeros((capacity, skill_dim), dtype=np.float32)
        self.scores = np.ones(capacity, dtype=np.float32)
        self.capacity = capacity
        self.size = 0
        self._pos = 0

    def add(self, state: np.ndarray, next_state: np.ndarray, reward_skill: np.ndarray, score: float = 1.0) -> None:
        self.states[self._pos] = state
        self.next_states[self._pos] = next_state
        self.reward_skills[self._pos] = reward_skill
        self.scores[self._pos] = score
        self._pos = (self._pos + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def sample(self, batch_size: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """A uniform minibatch: states, next states, reward skills and scores."""
        index = rng.integers(self.size, size=batch_size)
        return self.states[index], self.next_states[index], self.reward_skills[index], self.scores[index]


def phi_step(phi: MetraPhi, memory: TransitionMemory, batch_size: int, rng: np.random.Generator, weighted: bool) -> dict[str, float]:
    """One phi/lambda step on a minibatch of ``memory``: FoG's re-weighted objective, or METRA's (``weighted=False``)."""
    device = phi.log_lambda.device
    states, next_states, reward_skills, scores = (th.as_tensor(part, device=device) for part in memory.sample(batch_size, rng))
    return phi.update(states, next_states, reward_skills, weights=scores if weighted else None)


def default_phi_buffer_size(state_shape: tuple[int, ...]) -> int:
    """Transitions an online phi keeps: 100,000 states or 10,000 frames (~0.7 GB of 64x64x9 frames)."""
    return 10_000 if len(state_shape) == 3 else 100_000


class SkillReward(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Returns FoG's reward ``f(s') * (phi(s') - phi(s))^T z`` (paper eq. 6) instead of the task's.

    phi reads the observation without the skill (the state, or the frames channels first) of an inner
    :class:`~sb3_fog.wrappers.SkillObservation`, the skill comes from ``info["skill"]`` and the score
    from ``info["score"]`` of an inner
    :class:`~sb3_fog.wrappers.StateScoring` (1 when there is none). The task reward moves to
    ``info["task_reward"]`` and the intrinsic parts to ``info["skill_reward"]``.

    With ``train_phi=True`` (the stock-SAC path) it also trains phi and lambda online: every step it
    stores (s, s', z, f(s')) in a :class:`TransitionMemory` and, once ``phi_learning_starts`` transitions
    are in, takes ``phi_gradient_steps`` phi/lambda steps on minibatches from it: FoG's objective
    ``f(s') r_skill + lambda * penalty`` by default, METRA's unweighted one with
    ``weighted_phi_objective=False``. The reward of a
    step uses phi as it is at that step; SAC then keeps that reward in its buffer (unlike
    :class:`sb3_fog.FoG`, which relabels every minibatch with the current phi).

    :class:`sb3_fog.FoG` switches this wrapper off with :meth:`set_intrinsic_reward` (the env's own
    reward passes through, no phi work), because it relabels rewards itself. With several envs, or to
    save phi with a stock model, :class:`sb3_fog.PhiTrainingCallback` trains one phi for all envs
    instead (:meth:`set_phi_training`, :meth:`set_phi`, :meth:`load_phi_state`).

    :param env: an env wrapped in ``SkillObservation`` (and optionally ``StateScoring``).
    :param phi: the phi to use (shareable between several envs).
    :param train_phi: train phi online from the transitions this wrapper sees.
    :param phi_batch_size: minibatch size of online phi steps.
    :param phi_buffer_size: how many recent transitions phi is trained on (default: 100,000 states
        or 10,000 frames, ~0.7 GB for 64x64x9 frames).
    :param phi_learning_starts: transitions to collect before the first phi step.
    :param phi_gradient_steps: phi steps per env step.
    :param weighted_phi_objective: re-weight phi's objective by the scores (the paper's FoG
        objective); ``False``: METRA's objective, only the reward is re-weighted.
    :param seed: seed of the minibatch sampling.
    """

    def __init__(
        self,
        env: gym.Env,
        phi: MetraPhi,
        train_phi: bool = True,
        phi_batch_size: int = 256,
        phi_buffer_size: int | None = None,
        phi_learning_starts: int = 1_000,
        phi_gradient_steps: int = 1,
        weighted_phi_objective: bool = True,
        seed: int | None = None,
    ) -> None:
        # The first recorded arguments win: a FoGWrapper records its own before calling this.
        gym.utils.RecordConstructorArgs.__init__(
            self,
            phi=phi,
            train_phi=train_phi,
            phi_batch_size=phi_batch_size,
            phi_buffer_size=phi_buffer_size,
            phi_learning_starts=phi_learning_starts,
            phi_gradient_steps=phi_gradient_steps,
            weighted_phi_objective=weighted_phi_objective,
            seed=seed,
            _disable_deepcopy=True,
        )
        gym.Wrapper.__init__(self, env)
        skills: SkillSpace = env.get_wrapper_attr("skill_space")
        state_shape: tuple[int, ...] = env.get_wrapper_attr("state_shape")
        self._skills = skills
        self._phi_state_shape = state_shape
        self._check_phi(phi)
        if phi_buffer_size is None:
            phi_buffer_size = default_phi_buffer_size(state_shape)
        self.phi = phi
        self.train_phi = train_phi
        self.phi_batch_size = phi_batch_size
        self.phi_buffer_size = phi_buffer_size
        self.phi_learning_starts = max(phi_learning_starts, phi_batch_size)
        self.phi_gradient_steps = phi_gradient_steps
        self.weighted_phi_objective = weighted_phi_objective
        self.memory: TransitionMemory | None = None
        self.intrinsic_reward = True
        self.last_phi_stats: dict[str, float] = {}
        self._rng = np.random.default_rng(seed)
        self._state: np.ndarray | None = None
        self.set_phi_training(train_phi)

    def _check_phi(self, phi: MetraPhi) -> None:
        if phi.state_shape != self._phi_state_shape or phi.skill_dim != self._skills.dim:
            raise ValueError(
                f"phi maps {phi.state_shape} -> {phi.skill_dim} dims, but the env has states of shape "
                f"{self._phi_state_shape} and {self._skills.dim}-dim skills"
            )

    def set_intrinsic_reward(self, enabled: bool) -> None:
        """Compute FoG's reward here (``True``) or pass the env's own reward through and leave phi alone (``False``)."""
        self.intrinsic_reward = bool(enabled)

    def set_phi_training(self, enabled: bool) -> None:
        """Train phi online here (``True``) or only read it (``False``: phi is trained elsewhere, or frozen).

        :class:`sb3_fog.PhiTrainingCallback` switches it off in every env and trains one phi for all.
        """
        self.train_phi = bool(enabled)
        if self.train_phi and self.memory is None:
            self.memory = TransitionMemory(self.phi_buffer_size, self._phi_state_shape, self._skills.dim)
        elif not self.train_phi:
            self.memory = None  # its transitions are no use to anyone else: free them

    def set_phi(self, phi: MetraPhi) -> None:
        """Compute the reward with ``phi`` from now on (an in-process env shares the object itself)."""
        self._check_phi(phi)
        self.phi = phi

    def load_phi_state(self, state_dict: dict[str, Any]) -> None:
        """Copy weights and lambda into this env's phi (how a subprocess env's copy is kept in step)."""
        self.phi.load_state_dict(state_dict)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict]:
        obs, info = self.env.reset(seed=seed, options=options)
        self._state = split_skill(obs, self._skills.dim)[0]
        return obs, info

    def _phi_device(self) -> th.device:
        return self.phi.log_lambda.device

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict]:
        obs, task_reward, terminated, truncated, info = self.env.step(action)
        if self._state is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        info["task_reward"] = float(task_reward)
        state, next_state = self._state, split_skill(obs, self._skills.dim)[0]
        self._state = next_state
        if not self.intrinsic_reward:
            # The env's own reward: what SB3's Monitor then logs as the episode return, wherever it sits.
            return obs, task_reward, terminated, truncated, info
        reward_skill = self._skills.reward_vector(info["skill"])
        device = self._phi_device()
        with th.no_grad():
            skill_reward = float(
                self.phi.skill_reward(
                    th.as_tensor(state[None], device=device),
                    th.as_tensor(next_state[None], device=device),
                    th.as_tensor(reward_skill[None], device=device),
                )[0]
            )
        score = float(info.get("score", 1.0))
        info["skill_reward"] = skill_reward
        if self.memory is not None and self.train_phi:
            ONLINE_PHI_TRAINERS.stepped(self)
            self.memory.add(state, next_state, reward_skill, score)
            if self.memory.size >= self.phi_learning_starts:
                for _ in range(self.phi_gradient_steps):
                    self.last_phi_stats = phi_step(self.phi, self.memory, self.phi_batch_size, self._rng, self.weighted_phi_objective)
        return obs, score * skill_reward, terminated, truncated, info
