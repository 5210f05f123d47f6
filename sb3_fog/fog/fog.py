"""FoG: METRA whose rewards (and phi's objective) are re-weighted by a foundation-model score f(s')."""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.buffers import ReplayBuffer

from sb3_fog.info_keys import SCORE

# frozen, polyak_update_all, skill_space_of and Samples were defined here before METRA became the base
# class; they stay importable from this module.
from sb3_fog.metra.metra import METRA, Samples, frozen, polyak_update_all, skill_space_of

__all__ = ["FoG", "Samples", "ScoreGuidance", "frozen", "polyak_update_all", "skill_space_of"]


class ScoreGuidance:
    """FoG's re-weighting, for any METRA-family method: mix it in before the method's class
    (``class FoG(ScoreGuidance, METRA)``, ``class GuidedDIAYN(ScoreGuidance, DIAYN)``).

    It overrides the two hooks of :meth:`sb3_fog.METRA.train` through which the score enters, and
    nothing else, so every guided method re-weights the same way:

    - :meth:`transition_scores`: the relabelled reward becomes ``f(s') r`` (FoG eq. 6), ``r`` the
      method's own reward (METRA's ``(phi(s') - phi(s))^T z``, DIAYN's ``log q(z|s') - log p(z)``);
      an f = 0 transition is paid 0;
    - :meth:`phi_objective_weights`: the representation's objective weighs each transition's reward
      term by f(s') (appendix A, eq. ``dsd_fog_1``: the supremum over pi AND phi of the re-weighted
      objective), unless ``weighted_phi_objective=False``.

    A guided method needs every transition's score: it refuses to store a transition whose step
    ``info`` has no ``"score"`` (:meth:`_store_transition`). The replay buffer would store 1 for it,
    and the method would train its unguided base without a word.

    :param weighted_phi_objective: re-weight the representation's objective by the scores too
        (the paper's); ``False``: only the policy's reward sees f (an ablation).
    Every other argument is passed on to the method's class.
    """

    def __init__(self, policy: Any, env: Any, *args: Any, weighted_phi_objective: bool = True, **kwargs: Any) -> None:
        self.weighted_phi_objective = weighted_phi_objective
        super().__init__(policy, env, *args, **kwargs)  # type: ignore[call-arg]

    def _store_transition(
        self,
        replay_buffer: ReplayBuffer,
        buffer_action: np.ndarray,
        new_obs: np.ndarray | dict[str, np.ndarray],
        reward: np.ndarray,
        dones: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        """SB3's, after checking that every env's step carries its score (``info["score"]``).

        The step's ``info`` is what the buffer reads the score from, whoever computed it
        (:class:`sb3_fog.FoGWrapper`'s ``score``, :class:`sb3_fog.wrappers.VecStateScoring`, or the env
        itself); a wrapper's ``score`` attribute could be set while no score reaches the buffer.

        :raises ValueError: an env's step has no score, naming the fix.
        """
        missing = next((index for index, info in enumerate(infos) if SCORE not in info), None)
        if missing is not None:
            raise ValueError(missing_score_message(type(self), missing))
        super()._store_transition(replay_buffer, buffer_action, new_obs, reward, dones, infos)  # type: ignore[misc]

    def transition_scores(self, batch: Samples) -> th.Tensor:
        """f(s') of each sampled transition, shape ``(B,)``: the score stored with it."""
        return batch.scores.squeeze(-1)

    def phi_objective_weights(self, batch: Samples) -> th.Tensor | None:
        """f(s') with ``weighted_phi_objective`` (the paper's objective), else ``None`` (the method's own)."""
        return self.transition_scores(batch) if self.weighted_phi_objective else None


def missing_score_message(cls: type, env_index: int) -> str:
    """Why the guided method ``cls`` cannot train on env ``env_index``'s steps, and the two fixes."""
    unguided = cls.__mro__[cls.__mro__.index(ScoreGuidance) + 1].__name__
    return (
        f"{cls.__name__} re-weights each transition by its score f(s'), but env {env_index}'s step info has "
        f"no 'score': give the env a score (FoGWrapper(env, score=...), or VecStateScoring around the VecEnv), "
        f"or train {unguided}, which needs none"
    )


class FoG(ScoreGuidance, METRA):
    """Foundation-model Guided skill discovery (FoG): :class:`sb3_fog.METRA` with every transition
    re-weighted by its score f(s') in [0, 1], as faithful to the official code.

    The score is computed by the env's :class:`sb3_fog.FoGWrapper` (``score=...``) for every reached
    state and stored with the transition in the replay buffer. FoG changes two terms of METRA's
    gradient step (:meth:`sb3_fog.METRA.train`), nothing else:

    - the relabelled reward becomes ``r = f(s') (phi(s') - phi(s))^T z`` (eq. 6), so the policy is
      paid only for skills that stay in desirable states (:meth:`transition_scores`);
    - phi's objective becomes ``f(s') (phi(s') - phi(s))^T z + lambda * penalty`` (appendix A, eq.
      ``dsd_fog_1``: the supremum over pi AND phi of the re-weighted objective), unless
      ``weighted_phi_objective=False`` (:meth:`phi_objective_weights`).

    With every score 1 FoG trains exactly as METRA; an env without a score is refused at the first
    step of :meth:`learn` (it would train METRA): train :class:`sb3_fog.METRA` instead.

    Example::

        >>> import gymnasium as gym
        >>> from sb3_fog import FoG, FoGWrapper
        >>> from sb3_fog.scores import point_north
        >>> env = FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, score=point_north())
        >>> model = FoG("MlpPolicy", env, learning_starts=200, policy_kwargs={"net_arch": [64, 64]},
        ...             phi_net_arch=(64, 64)).learn(800)

    :param policy: as :class:`sb3_fog.METRA`'s.
    :param env: a :class:`sb3_fog.FoGWrapper`-wrapped env with a score (or a VecEnv of them).
    :param weighted_phi_objective: re-weight phi's objective by the scores too, as the paper's FoG
        objective does (a supremum over pi and phi of ``f(s') (phi(s') - phi(s))^T z``). ``False``
        trains phi on METRA's unweighted objective and only the policy sees f (an ablation; an
        earlier default: CHANGELOG.md).
    Every other parameter (keyword or positional after ``env``) and every default is
    :class:`sb3_fog.METRA`'s. The re-weighting itself is :class:`ScoreGuidance`'s, which other methods
    of the family share (:class:`sb3_fog.GuidedDIAYN`).
    """


