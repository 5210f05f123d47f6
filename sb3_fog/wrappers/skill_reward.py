"""SkillReward: an :class:`IntrinsicReward` that builds its own online phi trainer from ``phi_*`` settings."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from sb3_fog.online_phi import OnlinePhiTrainer, TransitionMemory, default_phi_buffer_size, phi_step
from sb3_fog.phi import MetraPhi
from sb3_fog.wrappers.intrinsic_reward import (
    ONLINE_PHI_WATCH,
    SEVERAL_PHIS_FIX,
    IntrinsicReward,
    OnlinePhiWatch,
)

#: The names this module had before the online trainer and the watch moved out.
ONLINE_PHI_TRAINERS = ONLINE_PHI_WATCH
OnlinePhiTrainers = OnlinePhiWatch

__all__ = [
    "ONLINE_PHI_TRAINERS",
    "SEVERAL_PHIS_FIX",
    "OnlinePhiTrainers",
    "SkillReward",
    "TransitionMemory",
    "default_phi_buffer_size",
    "phi_step",
]


class SkillReward(IntrinsicReward):
    """:class:`IntrinsicReward` with the online trainer's settings as arguments: the single-env stock path.

    With ``train_phi=True`` it trains phi and lambda online through an
    :class:`~sb3_fog.online_phi.OnlinePhiTrainer`: every step it stores (s, s', z, f(s')) and, once
    ``phi_learning_starts`` transitions are in, takes ``phi_gradient_steps`` phi/lambda steps on
    minibatches (FoG's objective ``f(s') r_skill + lambda * penalty`` by default, METRA's unweighted
    one with ``weighted_phi_objective=False``). :class:`sb3_fog.PhiTrainingCallback` switches that
    off in every env (:meth:`set_phi_training`) and trains one phi for all; it reads the ``phi_*``
    settings of the first env as its defaults.

    Example::

        >>> import gymnasium as gym
        >>> from sb3_fog.wrappers import SkillEnv
        >>> env = SkillReward(SkillEnv(gym.make("sb3_fog/PointNav-v0"), skill_dim=2),
        ...                   MetraPhi(2, 2, net_arch=(16,)), phi_batch_size=8, phi_learning_starts=8, seed=0)
        >>> _ = env.reset(seed=0)
        >>> for _ in range(8):
        ...     _ = env.step(env.action_space.sample())
        >>> env.memory.size, "lambda" in env.last_phi_stats
        (8, True)

    :param env: a :class:`~sb3_fog.wrappers.SkillEnv` (or a stack with ``SkillObservation`` inside).
    :param phi: the phi to use (shareable between several envs).
    :param train_phi: train phi online from the transitions this wrapper sees.
    :param phi_batch_size: minibatch size of online phi steps.
    :param phi_buffer_size: how many recent transitions phi is trained on (default: 100,000 states
        or 10,000 frames, ~0.7 GB for 64x64x9 frames).
    :param phi_learning_starts: transitions to collect before the first phi step.
    :param phi_gradient_steps: phi steps per env step.
    :param weighted_phi_objective: re-weight phi's objective by the scores (the paper's FoG
        objective); ``False``: METRA's objective, only the reward is re-weighted.
    :param seed: seed of the minibatch sampling; ``None``: taken from the first seeded reset.
    """

    def __init__(
        self,
        env: gym.Env,
        phi: MetraPhi | None,
        train_phi: bool = True,
        phi_batch_size: int = 256,
        phi_buffer_size: int | None = None,
        phi_learning_starts: int = 1_000,
        phi_gradient_steps: int = 1,
        weighted_phi_objective: bool = True,
        seed: int | None = None,
    ) -> None:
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
        super().__init__(env, phi)
        if phi_buffer_size is None:
            phi_buffer_size = default_phi_buffer_size(self._phi_state_shape)
        self.phi_batch_size = phi_batch_size
        self.phi_buffer_size = phi_buffer_size
        self.phi_learning_starts = max(phi_learning_starts, phi_batch_size)
        self.phi_gradient_steps = phi_gradient_steps
        self.weighted_phi_objective = weighted_phi_objective
        # One stream for every trainer this env builds, so that switching training off and on goes on with it.
        self._rng = np.random.default_rng(seed)
        self._rng_seeded = seed is not None
        self.set_phi_training(train_phi and phi is not None)

    @property
    def memory(self) -> TransitionMemory | None:
        """The transitions this env trains phi on (``None`` while it does not train phi)."""
        return self.trainer.memory if self.trainer is not None else None

    def set_phi_training(self, enabled: bool) -> None:
        """Train phi online here (``True``) or only read it (``False``: phi is trained elsewhere, or frozen).

        :class:`sb3_fog.PhiTrainingCallback` switches it off in every env and trains one phi for all;
        the transitions this env kept are freed then.
        """
        if not enabled:
            if self.trainer is not None:
                self._rng_seeded = self.trainer.seeded  # a trainer built later goes on with the same stream
            self.set_trainer(None)
            return
        if self.phi is None:
            raise ValueError("this env has no phi to train: set_phi(phi) first")
        if self.trainer is None:
            trainer = OnlinePhiTrainer(
                self.phi,
                batch_size=self.phi_batch_size,
                buffer_size=self.phi_buffer_size,
                learning_starts=self.phi_learning_starts,
                gradient_steps=self.phi_gradient_steps,
                weighted_objective=self.weighted_phi_objective,
                seed=self._rng,
            )
            trainer.seeded = self._rng_seeded
            self.set_trainer(trainer)
