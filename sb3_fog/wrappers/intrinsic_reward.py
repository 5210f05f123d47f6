"""IntrinsicReward: FoG's reward f(s') (phi(s') - phi(s))^T z from a phi it reads, for stock SB3 algorithms."""

from __future__ import annotations

import multiprocessing
import warnings
import weakref
from typing import Any, SupportsFloat

import gymnasium as gym
import torch as th

from sb3_fog.info_keys import SKILL_REWARD, TASK_REWARD, score_of, skill_of
from sb3_fog.online_phi import OnlinePhiTrainer, derived_seed
from sb3_fog.phi import MetraPhi
from sb3_fog.skills import SkillSpace
from sb3_fog.wrappers.skill_observation import split_skill

#: What to do when several envs train a phi each: the warning's fix.
SEVERAL_PHIS_FIX = (
    "pass callback=PhiTrainingCallback() to learn (from sb3_fog import PhiTrainingCallback): it trains one phi for "
    "all envs, from all their transitions, and makes it model.phi, which model.save stores"
)
_SB3_WORKER_MODULE = "stable_baselines3.common.vec_env.subproc_vec_env"
#: Mixed into a reset seed for the minibatch stream of an unseeded trainer, apart from the env's own streams.
_MINIBATCH_STREAM = 0x5B1


def _in_sb3_subprocess_worker() -> bool:
    """Whether this process is one of SB3's ``SubprocVecEnv`` workers (its target is SB3's worker loop)."""
    target = getattr(multiprocessing.current_process(), "_target", None)
    return getattr(target, "__module__", None) == _SB3_WORKER_MODULE


class OnlinePhiWatch:
    """Notices, once per process, envs that each train their own phi online where one phi is meant.

    Stock SAC on several :class:`IntrinsicReward` envs without :class:`sb3_fog.PhiTrainingCallback`
    trains one phi per env: n rewards for one policy, and no ``model.phi`` to save. Nothing in SB3
    tells an env how many siblings it has, so this looks at the steps: envs of one process (a
    ``DummyVecEnv``, or an evaluation env beside the training env) step in turn, so one online
    trainer stepping again after another one with another phi means several phis; an env in a
    ``SubprocVecEnv`` worker that trains online trains a phi that never reaches the main process.
    """

    def __init__(self) -> None:
        self._seen: weakref.WeakSet[IntrinsicReward] = weakref.WeakSet()
        self._last: weakref.ref[IntrinsicReward] | None = None
        self.warned = False

    def stepped(self, wrapper: IntrinsicReward) -> None:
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
ONLINE_PHI_WATCH = OnlinePhiWatch()


class IntrinsicReward(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Returns FoG's reward ``f(s') * (phi(s') - phi(s))^T z`` (paper eq. 6) instead of the task's.

    phi reads the observation without the skill (the state, or the frames channels first) of an
    inner :class:`~sb3_fog.wrappers.SkillEnv`; the skill and the score come from its ``info``
    (:mod:`sb3_fog.info_keys`; score 1 without one). The task reward stays in ``info["task_reward"]``
    and the unweighted skill reward goes to ``info["skill_reward"]``. The reward of a step uses phi
    as it is at that step, and stock SAC keeps that reward in its buffer (:class:`sb3_fog.FoG`
    relabels every minibatch with the current phi instead).

    This wrapper only reads phi. Given an :class:`~sb3_fog.online_phi.OnlinePhiTrainer`, it feeds it
    every transition and lets it take its phi steps after each env step (one env training its own
    phi); :class:`sb3_fog.PhiTrainingCallback` instead detaches the trainers and trains one phi for
    every env (:meth:`set_trainer`, :meth:`set_phi`, :meth:`load_phi_state`).

    Example::

        >>> import gymnasium as gym
        >>> from sb3_fog.phi import MetraPhi
        >>> from sb3_fog.wrappers import SkillEnv
        >>> env = SkillEnv(gym.make("sb3_fog/PointNav-v0"), skill_dim=2)
        >>> env = IntrinsicReward(env, MetraPhi(state_shape=2, skill_dim=2, net_arch=(16,)))
        >>> _ = env.reset(seed=0)
        >>> _, reward, *_, info = env.step(env.action_space.sample())
        >>> reward == info["skill_reward"]  # no score: f = 1
        True

    :param env: a :class:`~sb3_fog.wrappers.SkillEnv` (or a stack with ``SkillObservation``, and
        optionally ``StateScoring``, inside).
    :param phi: the phi to read (shareable between several envs); ``None``: none yet, the env's own
        reward passes through until :meth:`set_phi`.
    :param trainer: a trainer of ``phi`` to feed this env's transitions; ``None``: phi is trained
        elsewhere, or frozen.
    """

    def __init__(self, env: gym.Env, phi: MetraPhi | None, trainer: OnlinePhiTrainer | None = None) -> None:
        # The first recorded arguments win: a FoGWrapper records its own before calling this.
        gym.utils.RecordConstructorArgs.__init__(self, phi=phi, trainer=trainer, _disable_deepcopy=True)
        gym.Wrapper.__init__(self, env)
        self._skills: SkillSpace = env.get_wrapper_attr("skill_space")
        self._phi_state_shape: tuple[int, ...] = tuple(env.get_wrapper_attr("state_shape"))
        if phi is not None:
            self._check_phi(phi)
        self.phi = phi
        self.trainer: OnlinePhiTrainer | None = None
        self.set_trainer(trainer)
        #: whether the reward is FoG's (``False``: the env's own passes through)
        self.intrinsic_reward = phi is not None
        self._state: Any = None

    def _check_phi(self, phi: MetraPhi) -> None:
        if not isinstance(phi, MetraPhi):
            raise TypeError(f"phi must be a sb3_fog.MetraPhi, got {type(phi).__name__}")
        if phi.state_shape != self._phi_state_shape or phi.skill_dim != self._skills.dim:
            raise ValueError(
                f"phi maps {phi.state_shape} -> {phi.skill_dim} dims, but the env has states of shape "
                f"{self._phi_state_shape} and {self._skills.dim}-dim skills"
            )

    def set_intrinsic_reward(self, enabled: bool) -> None:
        """Compute FoG's reward here (``True``) or pass the env's own reward through and leave phi alone (``False``)."""
        if enabled and self.phi is None:
            raise ValueError("this env has no phi to compute FoG's reward with: set_phi(phi) first")
        self.intrinsic_reward = bool(enabled)

    def set_trainer(self, trainer: OnlinePhiTrainer | None) -> None:
        """Feed ``trainer`` this env's transitions from now on (``None``: only read phi)."""
        if trainer is not None and trainer.phi is not self.phi:
            raise ValueError("the trainer trains another phi than the one this env reads")
        self.trainer = trainer

    @property
    def train_phi(self) -> bool:
        """Whether this env trains its phi itself (it has a trainer)."""
        return self.trainer is not None

    @property
    def last_phi_stats(self) -> dict[str, float]:
        """The statistics of this env's last online phi step (empty before one, or without a trainer)."""
        return self.trainer.last_stats if self.trainer is not None else {}

    def set_phi_training(self, enabled: bool) -> None:
        """Only reading phi (``False``) detaches the trainer; a plain IntrinsicReward cannot build one (``True``)."""
        if enabled and self.trainer is None:
            raise ValueError("IntrinsicReward builds no trainer itself: pass one with set_trainer(OnlinePhiTrainer(phi))")
        if not enabled:
            self.set_trainer(None)

    def set_phi(self, phi: MetraPhi) -> None:
        """Compute the reward with ``phi`` from now on (an in-process env shares the object itself)."""
        self._check_phi(phi)
        self.phi = phi
        if self.trainer is not None:
            self.trainer.phi = phi

    def load_phi_state(self, state_dict: dict[str, Any]) -> None:
        """Copy weights and lambda into this env's phi (how a subprocess env's copy is kept in step)."""
        if self.phi is None:
            raise ValueError("this env has no phi to load weights into: set_phi(phi) first")
        self.phi.load_state_dict(state_dict)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict]:
        if seed is not None and self.trainer is not None and not self.trainer.seeded:
            # SB3 seeds its envs with the model's seed: an unseeded trainer takes its stream from it.
            self.trainer.reseed(derived_seed(seed, _MINIBATCH_STREAM))
        obs, info = self.env.reset(seed=seed, options=options)
        self._state = split_skill(obs, self._skills.dim)[0]
        return obs, info

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict]:
        obs, task_reward, terminated, truncated, info = self.env.step(action)
        if self._state is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        info.setdefault(TASK_REWARD, float(task_reward))  # a SkillEnv inside has kept it already
        state, next_state = self._state, split_skill(obs, self._skills.dim)[0]
        self._state = next_state
        if not self.intrinsic_reward or self.phi is None:
            # The env's own reward: what SB3's Monitor then logs as the episode return, wherever it sits.
            return obs, task_reward, terminated, truncated, info
        reward_skill = self._skills.reward_vector(skill_of(info))
        device = self.phi.log_lambda.device
        with th.no_grad():
            skill_reward = float(
                self.phi.skill_reward(
                    th.as_tensor(state[None], device=device),
                    th.as_tensor(next_state[None], device=device),
                    th.as_tensor(reward_skill[None], device=device),
                )[0]
            )
        score = score_of(info)
        info[SKILL_REWARD] = skill_reward
        if self.trainer is not None:
            ONLINE_PHI_WATCH.stepped(self)
            self.trainer.add(state, next_state, reward_skill, score)
            self.trainer.train()
        return obs, score * skill_reward, terminated, truncated, info
