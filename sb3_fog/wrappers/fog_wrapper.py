"""FoGWrapper: skills, scores and FoG's intrinsic reward for any flat-Box Gymnasium env."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from copy import deepcopy
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.envs.registration import EnvSpec, WrapperSpec

from sb3_fog.envs.coordinates import StateCoordinates, state_coordinates_of
from sb3_fog.envs.statistics import StateStatistics, preset_statistics
from sb3_fog.networks import METRA_CNN_CHANNELS
from sb3_fog.phi import MetraPhi
from sb3_fog.scores.base import Score
from sb3_fog.skills import DiscreteSkills, GaussianSkills, SkillSpace, make_skill_space
from sb3_fog.wrappers.skill_observation import SkillObservation
from sb3_fog.wrappers.skill_reward import SkillReward
from sb3_fog.wrappers.state_normalization import StateNormalization
from sb3_fog.wrappers.state_scoring import StateScoring

#: Hidden widths (and, on frames, conv widths) of the default phi of a wrapper without intrinsic
#: reward: it is never trained or read, and one conv layer fits frames of any size from 4 x 4.
PLACEHOLDER_PHI_ARCH = (8,)
PLACEHOLDER_CNN_CHANNELS = (8,)


class FoGWrapper(SkillReward):
    """Turns any Gymnasium env with a flat Box observation (or uint8 frames) into a FoG skill-discovery env.

    It stacks three one-job wrappers: :class:`StateScoring` (f(s') every N-th step, if a score is
    given) -> :class:`SkillObservation` (a skill per episode, observation ``[s, z]``) ->
    (optionally :class:`StateNormalization`, METRA's fixed-statistics normaliser) ->
    :class:`SkillReward` (reward ``f(s') (phi(s') - phi(s))^T z``, phi trained online). The result
    works with stock SB3::

        >>> import gymnasium as gym
        >>> from stable_baselines3 import SAC
        >>> from sb3_fog import FoGWrapper
        >>> from sb3_fog.scores import point_north
        >>> env = FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, score=point_north(alpha=0.0))
        >>> model = SAC("MlpPolicy", env, learning_starts=100).learn(200)

    With several envs, or to save phi with the model, pass :class:`sb3_fog.PhiTrainingCallback` to
    ``learn``: it trains one phi for all envs and makes it ``model.phi``. Alone, this wrapper trains
    its own phi online (several envs without the callback each train their own, and it warns once).
    :class:`sb3_fog.FoG` relabels rewards itself (faithful METRA/FoG).

    ``info`` carries ``state`` (raw state), ``skill``, ``score``, ``task_reward`` and
    ``skill_reward``. :meth:`set_skill` fixes the skill for evaluation.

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
        or ``None`` (raw states). Scores and
        metrics always read the raw state.
    :param skills: a ready skill space (overrides ``skill_dim`` and ``discrete``).
    :param intrinsic_reward: compute FoG's reward. ``False``: the env's own reward passes through and
        phi is neither trained nor read (its default is a tiny placeholder), for rollouts of a trained
        policy (evaluation, videos, demonstrations) and for :class:`sb3_fog.FoG` / ``METRA``, which
        relabel rewards with their own phi (SB3's ``rollout/ep_rew_mean`` is then the env's return,
        wherever SB3's ``Monitor`` sits). Observations and ``info`` are the same either way.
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
    :param seed: seed of online phi minibatch sampling.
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
        state_normalization: str | StateStatistics | Mapping[str, Sequence[float]] | None = None,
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
        skills = skills if skills is not None else make_skill_space(skill_dim, discrete, unit_length)
        self._given_env = env  # what env.spec builds on: the inner wrappers are FoGWrapper's own
        inner: gym.Env = env
        if score is not None:
            inner = StateScoring(inner, score, score_every, score_key=score_key)
        inner = SkillObservation(inner, skills)
        if state_normalization is not None:
            inner = StateNormalization(inner, _statistics(env, state_normalization))
        if phi is None:
            state_shape = inner.get_wrapper_attr("state_shape")
            net_arch = phi_net_arch if intrinsic_reward else PLACEHOLDER_PHI_ARCH
            channels = phi_cnn_channels if intrinsic_reward else PLACEHOLDER_CNN_CHANNELS
            phi = MetraPhi(
                state_shape, skills.dim, net_arch=net_arch, learning_rate=phi_learning_rate, cnn_channels=channels
            ).to(device)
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

    @property
    def spec(self) -> EnvSpec | None:
        """The given env's spec plus this wrapper alone: ``gym.make(env.spec)`` rebuilds the same stack.

        The wrappers FoGWrapper stacks inside itself are left out (it builds them again). The kwargs
        are JSON values where they can be (skills as ``skill_dim`` / ``discrete``, statistics as
        ``{"mean", "std"}``; a shared ``phi`` is state, not construction, and is left out), so
        ``env.spec.to_json()`` works unless a Python object such as a :class:`Score` is among them.
        """
        if self._cached_spec is not None:
            return self._cached_spec
        base = self._given_env.spec
        if base is None:
            return None
        own = WrapperSpec(name=self.class_name(), entry_point=f"{self.__module__}:{type(self).__name__}", kwargs=self._spec_kwargs())
        spec = deepcopy(base)
        spec.additional_wrappers += (own,)
        self._cached_spec = spec
        return spec

    def _spec_kwargs(self) -> dict[str, Any]:
        kwargs = dict(self._saved_kwargs)
        kwargs["phi"] = None
        skills = kwargs["skills"]
        if skills is not None:
            discrete = isinstance(skills, DiscreteSkills)
            unit_length = not isinstance(skills, GaussianSkills)
            if make_skill_space(skills.dim, discrete, unit_length) == skills:
                kwargs.update(skill_dim=skills.dim, discrete=discrete, unit_length=unit_length, skills=None)
        statistics = kwargs["state_normalization"]
        if isinstance(statistics, StateStatistics):
            kwargs["state_normalization"] = {"mean": list(statistics.mean), "std": list(statistics.std)}
        for key in ("phi_net_arch", "phi_cnn_channels"):
            if isinstance(kwargs[key], tuple):
                kwargs[key] = list(kwargs[key])
        return kwargs

    @property
    def max_episode_steps(self) -> int | None:
        """The time limit of the env this wrapper wraps (its spec's), or ``None`` if it has none.

        What :class:`sb3_fog.METRA` asks subprocess envs for to convert ``train_freq``: an int crosses
        the pipe where the whole spec would carry the score with it (a CLIP model, for one).
        """
        spec = self._given_env.spec
        return None if spec is None else spec.max_episode_steps

    def state_coordinates(self, score_key: str | None = None) -> StateCoordinates:
        """Where the given env's raw state (or ``info[score_key]``) keeps its named coordinates, which
        ready scores read (:func:`~sb3_fog.envs.coordinates.state_coordinates_of`)."""
        return state_coordinates_of(self._given_env, score_key)

    @property
    def state_normalization(self) -> StateStatistics | None:
        """The fixed statistics the state part of the observation is normalised with, if any."""
        try:
            return self.env.get_wrapper_attr("state_normalization")
        except AttributeError:
            return None

    @property
    def skill_space(self) -> SkillSpace:
        return self.env.get_wrapper_attr("skill_space")

    @property
    def state_dim(self) -> int:
        return self.env.get_wrapper_attr("state_dim")

    @property
    def state_shape(self) -> tuple[int, ...]:
        return self.env.get_wrapper_attr("state_shape")

    def set_skill(self, skill: np.ndarray | None) -> None:
        """Fix the skill of every following episode (``None``: draw one per episode again)."""
        self.env.get_wrapper_attr("set_skill")(skill)


def _statistics(env: gym.Env, state_normalization: str | StateStatistics | Mapping[str, Sequence[float]]) -> StateStatistics:
    if isinstance(state_normalization, StateStatistics):
        return state_normalization
    if isinstance(state_normalization, Mapping):
        if set(state_normalization) != {"mean", "std"}:
            raise ValueError(f"state_normalization as a mapping needs exactly 'mean' and 'std', got {sorted(state_normalization)}")
        return StateStatistics(tuple(map(float, state_normalization["mean"])), tuple(map(float, state_normalization["std"])))
    if state_normalization != "preset":
        raise ValueError(
            f"state_normalization must be 'preset', a StateStatistics or None, got {state_normalization!r}"
        )
    spec = env.unwrapped.spec
    return preset_statistics(spec.id if spec is not None else None)
