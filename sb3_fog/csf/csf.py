"""CSF (Zheng et al., 2024, "Can a MISL Fly?"): contrastive successor features, and its FoG-guided variant.

The official code (``Princeton-RL/contrastive-successor-features``, built on METRA's) runs CSF as
``--algo metra_sf --log_sum_exp 1 --sample_new_z 1 --num_negative_z 256 --infonce_lam 5.0
--turn_off_dones 1`` (``scripts/pretrain/csf/csf_ant.sh``, ``csf_half_cheetah.sh``) on METRA's other
defaults (unit-length skills, 2 x 1024 networks, Adam 1e-4, alpha from 0.01). Per gradient step
(``iod/metra_sf.py``'s ``_train_components``, ``iod/metra.py``'s ``_update_loss_te``):

* representation: ``te_obj = (phi(s') - phi(s))^T z - infonce_lam * logsumexp_k((phi(s') - phi(s))^T z_k)``
  with 256 negatives z_k drawn afresh from the skill prior, shared by the batch; ``loss_te = -mean(te_obj)``.
  No dual lambda, no constraint: with ``log_sum_exp`` the code skips the lambda step and the penalty;
* successor features: the twin "Q networks" output psi(s, a, z) in R^D; the target is
  ``(phi(s') - phi(s)) + gamma * psi_target(s', a', z)``, a' ~ pi(.|s', z), psi_target the target
  network whose ``psi^T z`` is the smaller; no entropy term; dones are zeroed (``turn_off_dones``);
  loss ``mse(psi_1, target) + mse(psi_2, target)`` over batch and dims;
* actor: SAC's, on ``Q = min_i psi_i(s, a, z)^T z``; then the entropy coefficient; Polyak targets.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import torch as th
from stable_baselines3.common.policies import BasePolicy, ContinuousCritic
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.common.utils import update_learning_rate
from torch import nn
from torch.nn import functional as F

from sb3_fog.dads.dads import sample_skills
from sb3_fog.fog.fog import ScoreGuidance
from sb3_fog.metra.metra import METRA, Samples
from sb3_fog.metra.policies import MetraMultiInputPolicy, MetraPolicy
from sb3_fog.networks import METRA_CNN_CHANNELS
from sb3_fog.phi import MetraPhi, PhiLosses
from sb3_fog.skills import ContinuousSkills, DiscreteSkills, SkillSpace


class ContrastivePhi(MetraPhi):
    """CSF's representation phi: METRA's network, trained on the contrastive (InfoNCE-style) objective.

    ``objective = w (phi(s') - phi(s))^T z - infonce_lambda * logsumexp_k((phi(s') - phi(s))^T z_k)``
    with ``num_negatives`` skills z_k from the skill prior (fresh each step, shared by the batch), w = 1
    unguided and f(s') guided. The log-sum-exp term takes the place of METRA's constraint (CSF's
    analysis: it is what METRA's constraint approximates), and like FoG's constraint it is not
    re-weighted. The ``penalty`` field of :class:`sb3_fog.phi.PhiLosses` holds ``-logsumexp``; lambda
    is kept, frozen, because the base class stores it.

    Example::

        >>> from sb3_fog.skills import ContinuousSkills
        >>> phi = ContrastivePhi(state_shape=2, skill_dim=2, skill_space=ContinuousSkills(2), net_arch=(16,))
        >>> float(phi.losses(th.zeros(4, 2), th.ones(4, 2), th.eye(2)[[0, 1, 0, 1]]).lambda_loss)
        0.0

    :param state_shape: the shape of what phi reads: ``(state_dim,)`` (an int is accepted) or frames.
    :param skill_dim: D, phi's output size.
    :param skill_space: the skill space the negatives are drawn from (their reward vectors).
    :param infonce_lambda: the log-sum-exp term's coefficient (the official runs: 5.0).
    :param num_negatives: negatives per step (the official runs: 256).
    Every other parameter is :class:`sb3_fog.phi.MetraPhi`'s (``use_dual`` is off).
    """

    def __init__(
        self,
        state_shape: int | Sequence[int],
        skill_dim: int,
        skill_space: SkillSpace | None = None,
        infonce_lambda: float = 5.0,
        num_negatives: int = 256,
        net_arch: Sequence[int] = (1024, 1024),
        activation_fn: type[nn.Module] = nn.ReLU,
        learning_rate: float = 1e-4,
        dual_learning_rate: float | None = None,
        initial_lambda: float = 30.0,
        slack: float = 1e-3,
        xavier_init: bool = True,
        fused_adam: bool = True,
        cnn_channels: Sequence[int] = METRA_CNN_CHANNELS,
        cnn_bf16: bool = False,
    ) -> None:
        super().__init__(
            state_shape, skill_dim, net_arch=net_arch, activation_fn=activation_fn, learning_rate=learning_rate,
            dual_learning_rate=dual_learning_rate, initial_lambda=initial_lambda, slack=slack, use_dual=False,
            xavier_init=xavier_init, fused_adam=fused_adam, cnn_channels=cnn_channels, cnn_bf16=cnn_bf16,
        )
        if num_negatives < 1:
            raise ValueError(f"num_negatives must be >= 1, got {num_negatives}")
        self.skill_space = skill_space if skill_space is not None else ContinuousSkills(skill_dim)
        self.infonce_lambda = float(infonce_lambda)
        self.num_negatives = int(num_negatives)
        self._init_kwargs = dict(
            state_shape=state_shape, skill_dim=skill_dim, skill_space=self.skill_space, infonce_lambda=infonce_lambda,
            num_negatives=num_negatives, net_arch=tuple(net_arch), activation_fn=activation_fn,
            learning_rate=learning_rate, dual_learning_rate=dual_learning_rate, initial_lambda=initial_lambda,
            slack=slack, xavier_init=xavier_init, fused_adam=fused_adam, cnn_channels=tuple(cnn_channels),
            cnn_bf16=cnn_bf16,
        )

    def contrastive_losses(
        self,
        states: th.Tensor,
        next_states: th.Tensor,
        reward_skills: th.Tensor,
        negatives: th.Tensor,
        weights: th.Tensor | None = None,
    ) -> PhiLosses:
        """The objective for given negatives z_k (reward vectors, shape ``(K, D)``); see the class."""
        phi_states, phi_next = self.embed_pair(states, next_states)
        delta = phi_next - phi_states
        skill_reward = (delta * reward_skills).sum(dim=-1)
        objective_reward = skill_reward if weights is None else weights * skill_reward
        log_sum_exp = th.logsumexp(delta @ negatives.T, dim=-1)
        objective = objective_reward - self.infonce_lambda * log_sum_exp
        return PhiLosses(-objective.mean(), skill_reward.new_zeros(()), skill_reward, -log_sum_exp, objective_reward)

    def losses(
        self, states: th.Tensor, next_states: th.Tensor, reward_skills: th.Tensor, weights: th.Tensor | None = None
    ) -> PhiLosses:
        """:meth:`contrastive_losses` with ``num_negatives`` fresh prior skills (``sample_new_z``)."""
        negatives = sample_skills(self.skill_space, self.num_negatives, states.device)
        return self.contrastive_losses(states, next_states, reward_skills, self.skill_space.reward_vector(negatives), weights)


def successor_feature_head(critic: ContinuousCritic, dim: int) -> None:
    """Give every Q network of ``critic`` a ``dim``-wide output layer: psi(s, a, z) in R^D instead of Q."""
    for q_net in critic.q_networks:
        last = q_net[-1]
        q_net[-1] = nn.Linear(last.in_features, dim).to(last.weight.device)


class SuccessorFeatureCritics:
    """Mixin for a METRA policy: its twin critics output successor features psi(s, a, z) in R^D (CSF's
    "Q networks", ``output_dim=dim_option`` in the official code); the actor is unchanged.

    :param successor_dim: D, the size of phi's output (:class:`CSF` sets it to the skill dimension).
    """

    def __init__(self, *args: Any, successor_dim: int = 1, **kwargs: Any) -> None:
        self.successor_dim = int(successor_dim)
        super().__init__(*args, **kwargs)

    def make_critic(self, features_extractor: BaseFeaturesExtractor | None = None) -> ContinuousCritic:
        critic = super().make_critic(features_extractor)  # type: ignore[misc]
        successor_feature_head(critic, self.successor_dim)
        return critic

    def _get_constructor_parameters(self) -> dict[str, Any]:
        return {**super()._get_constructor_parameters(), "successor_dim": self.successor_dim}  # type: ignore[misc]


class CSFPolicy(SuccessorFeatureCritics, MetraPolicy):
    """METRA's flat-state policy with successor-feature critics (:class:`SuccessorFeatureCritics`).
    Parameters: ``successor_dim`` and :class:`sb3_fog.metra.policies.MetraPolicy`'s."""


class CSFMultiInputPolicy(SuccessorFeatureCritics, MetraMultiInputPolicy):
    """METRA's pixel policy (a CNN encoder per network) with successor-feature critics, as the official
    code's pixel runs (Quadruped, Humanoid, Kitchen) build them on METRA's encoder. Parameters:
    ``successor_dim`` and :class:`sb3_fog.metra.policies.MetraMultiInputPolicy`'s."""


class CSF(METRA):
    """Contrastive Successor Features (Zheng et al., 2024), as its official code runs it; the score
    is ignored, as in METRA.

    Per gradient step (:meth:`train`): a phi step on the contrastive objective (:class:`ContrastivePhi`,
    no lambda), then a successor-feature step: the twin critics psi_i(s, a, z) in R^D regress
    ``f(s') (phi(s') - phi(s)) + gamma psi_target(s', a', z)`` with the updated phi (f = 1 here, the
    score in :class:`GuidedCSF`), so that ``Q = psi^T z`` is the value of the reward
    ``f(s') (phi(s') - phi(s))^T z``; then SAC's actor and entropy steps on that Q, and the Polyak
    update. Train it on unit-sphere skills (``FoGWrapper``'s default), as the official runs do.

    Example::

        >>> import gymnasium as gym
        >>> from sb3_fog import CSF, FoGWrapper
        >>> env = FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2)
        >>> model = CSF("MlpPolicy", env, learning_starts=200, policy_kwargs={"net_arch": [64, 64]},
        ...             phi_net_arch=(64, 64)).learn(800)

    :param policy: ``"MlpPolicy"`` (flat states), ``"MultiInputPolicy"`` (pixels: SkillEnv's
        ``{"pixels", "skill"}``; phi gets METRA's CNN too) or a subclass of either.
    :param env: a :class:`sb3_fog.FoGWrapper`-wrapped env with continuous skills (or a VecEnv of them).
    :param infonce_lambda: the coefficient of the contrastive log-sum-exp term (``--infonce_lam``: 5.0).
    :param num_negatives: prior skills in the log-sum-exp per step (``--num_negative_z``: 256).
    :param turn_off_dones: bootstrap every successor-feature target, the last step of a trajectory too
        (``--turn_off_dones 1``); ``False`` stops at the stored terminal flags.
    Every other parameter and default is :class:`sb3_fog.METRA`'s; ``initial_lambda``, ``dual_slack``
    and ``dual_learning_rate`` have no effect (no dual term).
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"MlpPolicy": CSFPolicy, "MultiInputPolicy": CSFMultiInputPolicy}
    phi_class = ContrastivePhi

    def __init__(
        self,
        policy: Any,
        env: Any,
        *args: Any,
        infonce_lambda: float = 5.0,
        num_negatives: int = 256,
        turn_off_dones: bool = True,
        **kwargs: Any,
    ) -> None:
        self.infonce_lambda = infonce_lambda
        self.num_negatives = num_negatives
        self.turn_off_dones = turn_off_dones
        super().__init__(policy, env, *args, **kwargs)

    def _setup_model(self) -> None:
        if isinstance(self.skill_space, DiscreteSkills):
            raise ValueError(
                f"{type(self).__name__} pairs phi with continuous skills (Q = psi^T z, negatives from the skill prior), "
                "as its official runs do; discrete skills are not supported: use FoGWrapper(..., discrete=False)"
            )
        self.policy_kwargs = {**self.policy_kwargs, "successor_dim": self.skill_space.dim}
        super()._setup_model()

    def _phi_kwargs(self) -> dict[str, Any]:
        return {"skill_space": self.skill_space, "infonce_lambda": self.infonce_lambda, "num_negatives": self.num_negatives}

    def successor_features(self, batch: Samples) -> tuple[th.Tensor, th.Tensor]:
        """The features psi accumulates, ``f(s') (phi(s') - phi(s))``, with the CURRENT phi, shape ``(B, D)``,
        and the scores used, shape ``(B,)``."""
        states, _ = self.split_observations(batch.observations)
        next_states, _ = self.split_observations(batch.next_observations)
        with th.no_grad():
            scores = self.transition_scores(batch)
            phi_states, phi_next = self.phi.embed_pair(states, next_states)
        return scores.unsqueeze(-1) * (phi_next - phi_states), scores

    def relabel_rewards(self, batch: Samples) -> tuple[th.Tensor, th.Tensor]:
        """The reward Q = psi^T z is the value of: ``f(s') (phi(s') - phi(s))^T z``, shape ``(B, 1)``, and the scores."""
        features, scores = self.successor_features(batch)
        _, skills = self.split_observations(batch.observations)
        return (features * skills).sum(dim=-1, keepdim=True), scores

    def successor_feature_target(self, batch: Samples) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
        """psi's TD target ``f(s') (phi(s') - phi(s)) + gamma (1 - d) psi_target(s', a', z)`` (``_update_loss_sf_td``):
        a' ~ pi(.|s', z), psi_target the target network whose ``psi^T z`` is the smaller, no entropy term,
        d = 0 with ``turn_off_dones``.

        :return: the target, shape ``(B, D)``, the features and the scores (:meth:`successor_features`).
        """
        _, skills = self.split_observations(batch.observations)
        features, scores = self.successor_features(batch)
        with th.no_grad():
            next_actions, _ = self.actor.action_log_prob(batch.next_observations)
            next_psis = th.stack(self.critic_target(batch.next_observations, next_actions), dim=1)  # (B, 2, D)
            chosen = (next_psis * skills.unsqueeze(1)).sum(dim=-1).argmin(dim=1)
            next_psi = next_psis[th.arange(len(chosen), device=chosen.device), chosen]
            not_done = 1.0 if self.turn_off_dones else 1.0 - batch.dones
            target = features + not_done * self.gamma * next_psi
        return target, features, scores

    def q_values(self, psis: Sequence[th.Tensor], skills: th.Tensor) -> th.Tensor:
        """``min_i psi_i^T z``, shape ``(B, 1)``."""
        return th.stack([(psi * skills).sum(dim=-1) for psi in psis], dim=-1).min(dim=-1, keepdim=True)[0]

    # METRA.train's steps, with CSF's phi (no lambda), critic and actor value
    def _update_phi_learning_rates(self) -> None:
        phi_rate, _ = self._phi_learning_rates(self._current_progress_remaining)  # no dual: lambda never steps
        update_learning_rate(self.phi.optimizer, phi_rate)
        self.logger.record("train/phi_learning_rate", phi_rate)

    def critic_loss(self, batch: Samples, ent_coef: th.Tensor) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
        """The successor-feature step's loss (``_update_loss_sf_td``): psi <- f(s') (phi(s') - phi(s)) +
        gamma psi_target(s', a'), psi_target the target network with the smaller psi^T z, no entropy term,
        MSE without SAC's factor 1/2.

        :return: the loss, the rewards ``psi``'s features value, ``f(s') (phi(s') - phi(s))^T z`` ``(B, 1)``,
            and the scores used ``(B,)``.
        """
        target_psi, features, scores = self.successor_feature_target(batch)
        current_psis = self.critic(batch.observations, batch.actions)
        loss = sum(F.mse_loss(psi, target_psi) for psi in current_psis)
        _, skills = self.split_observations(batch.observations)
        return loss, (features * skills).sum(dim=-1, keepdim=True), scores  # type: ignore[return-value]

    def actor_q_value(self, observations: th.Tensor, actions: th.Tensor, skills: th.Tensor) -> th.Tensor:
        """Q = min_i psi_i(s, a, z)^T z."""
        return self.q_values(self.critic(observations, actions), skills)


class GuidedCSF(ScoreGuidance, CSF):
    """CSF guided by a score f(s') in [0, 1] the way FoG guides METRA (:class:`sb3_fog.fog.fog.ScoreGuidance`).

    - reward: the successor features accumulate ``f(s') (phi(s') - phi(s))``, so ``Q = psi^T z`` values the
      reward ``f(s') (phi(s') - phi(s))^T z``: an f = 0 transition adds nothing;
    - phi: ``f(s') (phi(s') - phi(s))^T z - infonce_lambda * logsumexp_k(...)`` (``weighted_phi_objective=True``,
      the default). The argument of FoG's appendix A carries as it does for METRA: CSF's objective is
      METRA's inner product with the log-sum-exp term in the constraint's place, and the supremum over
      pi and phi of the re-weighted objective re-weights the inner-product term, not that term, as FoG
      leaves METRA's constraint unweighted.

    :param weighted_phi_objective: re-weight phi's inner-product term by f(s') too; ``False``: only the reward sees f.
    Every other parameter and default is :class:`CSF`'s. The env needs a score (``FoGWrapper(..., score=...)``):
    :class:`~sb3_fog.fog.fog.ScoreGuidance` refuses steps without one.
    """

