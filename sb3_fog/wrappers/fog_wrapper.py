"""FoGWrapper: the stock-SB3 stack of a skill env and FoG's intrinsic reward, in one call."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
import torch as th
from gymnasium.envs.registration import EnvSpec

from sb3_fog.envs.coordinates import StateCoordinates
from sb3_fog.envs.statistics import StateStatistics
from sb3_fog.networks import METRA_CNN_CHANNELS
from sb3_fog.online_phi import derived_seed, seeded_phi_weights
from sb3_fog.phi import MetraPhi
from sb3_fog.scores.base import Score
from sb3_fog.skills import SkillSpace
from sb3_fog.wrappers.skill_env import SkillEnv, StateNormalizationArg, stack_spec
from sb3_fog.wrappers.skill_reward import SkillReward

#: Mixed into a reset seed for the initial weights of a phi built without a seed.
_PHI_WEIGHTS_STREAM = 0xF1


class FoGWrapper(SkillReward):
    """Turns any Gymnasium env with a flat Box observation (or uint8 frames) into a FoG skill-discovery env.

    The stack ``SkillReward(SkillEnv(env))``: :class:`~sb3_fog.wrappers.SkillEnv` draws a skill per
    episode, appends it to the observation, scores reached states and normalises states (the env
    side every method uses); :class:`~sb3_fog.wrappers.SkillReward` on top returns FoG's reward
    ``f(s') (phi(s') - phi(s))^T z`` from a phi it builds and, alone, trains online. The result works
    with stock SB3::

        >>> import gymnasium as gym
        >>> from stable_baselines3 import SAC
        >>> from sb3_fog import FoGWrapper
        >>> from sb3_fog.scores import point_north
        >>> env = FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, score=point_north(alpha=0.0))
        >>> model = SAC("MlpPolicy", env, learning_starts=100).learn(200)

    With several envs, or to save phi with the model, pass :class:`sb3_fog.PhiTrainingCallback` to
    ``learn``: it trains one phi for all envs and makes it ``model.phi``. Alone, this wrapper trains
    its own phi online (several envs without the callback each train their own, and it warns once).
    :class:`sb3_fog.FoG` and the other skill methods relabel rewards themselves: give them a
    ``SkillEnv`` (a ``FoGWrapper`` works too; they switch its reward off).

    ``info`` carries the keys of :mod:`sb3_fog.info_keys` and ``skill_reward``. :meth:`set_skill`
    fixes the skill for evaluation.

    :param env: the environment; its observation must be a 1-D Box, or uint8 frames ``(H, W, 3k)``
        (then the observation is a Dict ``{"pixels", "skill"}`` for ``"MultiInputPolicy"`` and phi
        gets METRA's CNN).
    :param skill_dim: D, the number of skill dimensions.
    :param discrete: one-hot skills (centred in the reward) instead of unit-sphere ones.
    :param unit_length: continuous skills on the unit sphere (METRA); ``False`` draws them from
        ``N(0, I)`` and leaves them so (:class:`sb3_fog.skills.GaussianSkills`, the METRA code's DIAYN).
    :param score: the score f(s') of reached states; ``None`` for plain METRA.
    :param score_every: N: score every N-th state and hold it for the N-1 after.
    :param score_key: score ``info[score_key]`` instead of the observation (e.g. ``"frames"`` of
        :class:`sb3_fog.envs.pixel.StateWithFrames`: a frame classifier guiding a state policy).
    :param state_normalization: normalise the state part of the observation with fixed statistics,
        as METRA does: ``"preset"`` (the env id's entry of :data:`sb3_fog.envs.statistics.STATE_STATISTICS`),
        a :class:`~sb3_fog.envs.statistics.StateStatistics` (or ``{"mean": [...], "std": [...]}``),
        or ``None`` (raw states). Scores and metrics always read the raw state.
    :param skills: a ready skill space (overrides ``skill_dim`` and ``discrete``).
    :param intrinsic_reward: compute FoG's reward. ``False``: no phi is built, and the env's own
        reward passes through, as from a :class:`~sb3_fog.wrappers.SkillEnv` (what rollouts of a
        trained policy and the methods that relabel rewards need).
    :param phi: a phi to use or share; by default a new one with ``phi_net_arch``.
    :param train_phi: train phi online (the stock-SAC path); off without ``intrinsic_reward``.
    :param phi_net_arch: hidden widths of the default phi (256, 256: SB3 SAC's default size).
    :param phi_cnn_channels: conv widths of the default phi's CNN on frames (METRA's 48-96-192-384
        need frames of at least 64 x 64; e.g. ``(16, 32, 64)`` for 32 x 32).
    :param phi_learning_rate: Adam learning rate of the default phi and lambda.
    :param phi_batch_size: minibatch size of online phi steps.
    :param phi_buffer_size: recent transitions kept for online phi steps (default: 100,000 states,
        10,000 frames).
    :param phi_learning_starts: transitions before the first online phi step.
    :param phi_gradient_steps: online phi steps per env step.
    :param weighted_phi_objective: train the online phi on FoG's re-weighted objective (the paper's);
        ``False``: METRA's unweighted objective (an ablation).
    :param device: torch device of the default phi.
    :param seed: seed of the default phi's initial weights and of online phi minibatch sampling.
        ``None``: both come from the first seeded reset, as SB3 seeds its envs with the model's seed,
        so ``SAC(..., seed=0)`` repeats a run (:class:`sb3_fog.PhiTrainingCallback` seeds the phi it
        trains the same way).
    """

    def __init__(
        self,
        env: gym.Env,
        skill_dim: int = 2,
        discrete: bool = False,
        unit_length: bool = True,
        score: Score | None = None,
        score_every: int = 1,
        score_key: str | None = None,
        state_normalization: StateNormalizationArg = None,
        skills: SkillSpace | None = None,
        intrinsic_reward: bool = True,
        phi: MetraPhi | None = None,
        train_phi: bool = True,
        phi_net_arch: Sequence[int] = (256, 256),
        phi_cnn_channels: Sequence[int] = METRA_CNN_CHANNELS,
        phi_learning_rate: float = 1e-4,
        phi_batch_size: int = 256,
        phi_buffer_size: int | None = None,
        phi_learning_starts: int = 1_000,
        phi_gradient_steps: int = 1,
        weighted_phi_objective: bool = True,
        device: str = "cpu",
        seed: int | None = None,
    ) -> None:
        # Recorded so that gymnasium can rebuild the whole stack (env checker, env.spec); taken first.
        arguments = {name: value for name, value in locals().items() if name not in ("self", "env", "__class__")}
        gym.utils.RecordConstructorArgs.__init__(self, **arguments, _disable_deepcopy=True)
        self._given_env = env  # what env.spec builds on: the inner wrappers are FoGWrapper's own
        inner = SkillEnv(
            env, skill_dim=skill_dim, discrete=discrete, unit_length=unit_length, score=score, score_every=score_every,
            score_key=score_key, state_normalization=state_normalization, skills=skills,
        )
        #: whether phi is this wrapper's own, built without a seed and not yet seeded (see ``seed``)
        self.default_phi_unseeded = False
        if phi is None and intrinsic_reward:
            phi = self._default_phi(inner.state_shape, inner.skill_space.dim, phi_net_arch, phi_cnn_channels, phi_learning_rate, seed)
            phi = phi.to(device)
            self.default_phi_unseeded = seed is None
        self._weights_seed: int | None = None
        super().__init__(
            inner,
            phi,
            train_phi=train_phi and intrinsic_reward,
            phi_batch_size=phi_batch_size,
            phi_buffer_size=phi_buffer_size,
            phi_learning_starts=phi_learning_starts,
            phi_gradient_steps=phi_gradient_steps,
            weighted_phi_objective=weighted_phi_objective,
            seed=seed,
        )
        self.score = score
        self.set_intrinsic_reward(intrinsic_reward)

    @staticmethod
    def _default_phi(
        state_shape: tuple[int, ...], skill_dim: int, net_arch: Sequence[int], cnn_channels: Sequence[int],
        learning_rate: float, seed: int | None,
    ) -> MetraPhi:
        def build() -> MetraPhi:
            return MetraPhi(state_shape, skill_dim, net_arch=net_arch, learning_rate=learning_rate, cnn_channels=cnn_channels)

        if seed is None:
            # Drawn from torch's generator as it is (SAC seeds it later); seeded at the first seeded reset.
            return build()
        with th.random.fork_rng(devices=[]):
            th.manual_seed(seed)
            return build()

    def set_phi(self, phi: MetraPhi) -> None:
        super().set_phi(phi)
        self.default_phi_unseeded = False  # a phi from outside is seeded (or not) by whoever made it

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict]:
        if seed is not None and self.default_phi_unseeded and self._weights_seed is None:
            self._weights_seed = seed
        return super().reset(seed=seed, options=options)

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict]:
        if self._weights_seed is not None:
            # Before the first reward: the default phi's weights from the reset seed, if this env trains it
            # itself (a PhiTrainingCallback, which detaches the trainer first, seeds the phi it takes).
            trains_own_phi = self.intrinsic_reward and self.trainer is not None and self.trainer.memory.size == 0
            if self.default_phi_unseeded and trains_own_phi and self.phi is not None:
                seeded_phi_weights(self.phi, derived_seed(self._weights_seed, _PHI_WEIGHTS_STREAM))
                self.default_phi_unseeded = False
            self._weights_seed = None
        return super().step(action)

    @property
    def spec(self) -> EnvSpec | None:
        """The given env's spec plus this wrapper alone: ``gym.make(env.spec)`` rebuilds the same stack.

        The wrappers FoGWrapper stacks inside itself are left out (it builds them again). The kwargs
        are JSON values where they can be (skills as ``skill_dim`` / ``discrete``, statistics as
        ``{"mean", "std"}``; a shared ``phi`` is state, not construction, and is left out), so
        ``env.spec.to_json()`` works unless a Python object such as a :class:`Score` is among them.
        """
        return stack_spec(self, self._given_env)

    def spec_kwargs(self) -> dict[str, Any]:
        """This wrapper's constructor arguments as ``env.spec`` records them (JSON values where they can be)."""
        skill_env: SkillEnv = self.env  # type: ignore[assignment]
        kwargs = {**self._saved_kwargs, **skill_env.spec_kwargs(), "phi": None}
        for key in ("phi_net_arch", "phi_cnn_channels"):
            if isinstance(kwargs[key], tuple):
                kwargs[key] = list(kwargs[key])
        return kwargs

    @property
    def skill_env(self) -> SkillEnv:
        """The env side of this stack, without the reward."""
        return self.env  # type: ignore[return-value]

    @property
    def max_episode_steps(self) -> int | None:
        """The time limit of the env this wrapper wraps (its spec's), or ``None`` if it has none."""
        return self.skill_env.max_episode_steps

    def state_coordinates(self, score_key: str | None = None) -> StateCoordinates:
        """Where the given env's raw state (or ``info[score_key]``) keeps its named coordinates (:meth:`SkillEnv.state_coordinates`)."""
        return self.skill_env.state_coordinates(score_key)

    @property
    def state_normalization(self) -> StateStatistics | None:
        """The fixed statistics the state part of the observation is normalised with, if any."""
        return self.skill_env.state_normalization

    @property
    def skill_space(self) -> SkillSpace:
        return self.skill_env.skill_space

    @property
    def state_dim(self) -> int:
        return self.skill_env.state_dim

    @property
    def state_shape(self) -> tuple[int, ...]:
        return self.skill_env.state_shape

    def set_skill(self, skill: np.ndarray | None) -> None:
        """Fix the skill of every following episode (``None``: draw one per episode again)."""
        self.skill_env.set_skill(skill)
