"""DADS (Sharma et al., 2020) as the official METRA code runs it, and its FoG-guided variant.

The METRA code's DADS is ``--algo dads --inner 0 --unit_length 0 --dual_reg 0`` (``seohongpark/METRA``,
README "DADS on state-based Ant"; ``iod/dads.py``, the skill dynamics built in ``tests/main.py``):

* skill dynamics q(s' - s | s, z): a Gaussian over the state DIFFERENCE with a constant std of 1
  (``--sd_const_std 1``: ``GaussianMLPModuleEx(learn_std=False, init_std=1)``), its mean an MLP of
  ``[BN(s), z]`` (2 x 1024, ReLU, xavier-uniform weights, zero biases); both the input s and the
  target s' - s pass through a ``BatchNorm1d(momentum=0.01)`` (``--sd_batch_norm 1``), in training
  mode for the loss (batch statistics, running statistics updated) and in evaluation mode for the
  reward (running statistics). The input's affine weights are outside every optimiser, so they stay
  1 and 0: both normalisations here have none;
* ``_update_loss_sd``: ``loss = -sum((1 - d) log q) / (sum(1 - d) + 1e-12)``: maximum likelihood on
  the non-terminal transitions of the minibatch (the last step of each trajectory is terminal);
* ``_update_rewards`` with L = ``num_alt_samples`` = 100 skills z_i drawn from the prior for every
  transition: ``r = log(L + 1) - log(1 + sum_i exp(clip(log q(s'|s,z_i) - log q(s'|s,z), -50, 50)))``
  ``= log q(s'|s,z) - log((q(s'|s,z) + sum_i q(s'|s,z_i)) / (L + 1))``, the DADS paper's reward with
  the skill's own likelihood among the L + 1 of the marginal (the paper averages the L alone);
* ``_train_components``: skill-dynamics step, then the rewards with the UPDATED dynamics, then
  METRA's SAC step, all on one minibatch of the replay buffer (off-policy: the METRA code's DADS
  never trains on-policy), which is :meth:`sb3_fog.METRA.train`'s order.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np
import torch as th
from stable_baselines3.common.policies import BasePolicy
from torch import nn
from torch.nn import functional as F

from sb3_fog.fog.fog import ScoreGuidance
from sb3_fog.metra.metra import METRA, Samples
from sb3_fog.metra.policies import MetraPolicy
from sb3_fog.networks import METRA_CNN_CHANNELS
from sb3_fog.phi import MetraPhi, PhiLosses, build_mlp
from sb3_fog.skills import DiscreteSkills, GaussianSkills, SkillSpace

LOG_2PI = math.log(2 * math.pi)


def sample_skills(skill_space: SkillSpace, n: int, device: th.device | str = "cpu") -> th.Tensor:
    """``n`` skills drawn from the distribution ``skill_space`` draws training skills from, as the
    policy sees them, shape ``(n, D)``, with torch's generator (seeded with the model).

    Discrete: uniform one-hots; :class:`~sb3_fog.skills.GaussianSkills`: N(0, I); unit-sphere
    skills: N(0, I) normalised. DADS's marginal and CSF's negatives draw from it.
    """
    dim = skill_space.dim
    if isinstance(skill_space, DiscreteSkills):
        return F.one_hot(th.randint(dim, (n,), device=device), dim).float()
    gaussian = th.randn(n, dim, device=device)
    if isinstance(skill_space, GaussianSkills):
        return gaussian
    return gaussian / gaussian.norm(dim=-1, keepdim=True).clamp(min=1e-12)


def _normalise(values: th.Tensor, norm: nn.BatchNorm1d, training: bool) -> th.Tensor:
    """``norm(values)`` in training mode (batch statistics; running ones updated) or evaluation mode
    (running statistics), whatever mode the module is in: the loss and the reward each need theirs."""
    return F.batch_norm(values, norm.running_mean, norm.running_var, None, None, training, norm.momentum, norm.eps)


class SkillDynamics(MetraPhi):
    """DADS's skill dynamics q(s' - s | s, z), in the place and with the save/load of METRA's phi.

    ``net`` is the mean of a Gaussian with std 1 over the normalised state difference
    ``BN(s' - s)``, read from ``[BN(s), z]``; ``input_norm`` and ``target_norm`` are the two
    ``BatchNorm1d(momentum=0.01)`` without affine weights (their running statistics are saved with
    the weights). One Adam optimises ``net``; there is no dual term (lambda is kept, frozen, only
    because the base class stores it).

    Example::

        >>> dynamics = SkillDynamics(state_shape=3, skill_dim=2, net_arch=(16,))
        >>> dynamics.log_likelihood(th.zeros(4, 3), th.ones(4, 3), th.zeros(4, 2)).shape
        torch.Size([4])

    :param state_shape: ``(state_dim,)`` (an int is accepted); frames are refused, as the METRA code
        refuses them ("Skill dynamics do not support pixel obs").
    :param skill_dim: D, the size of the skill vector the dynamics read.
    :param net_arch: hidden widths of the mean MLP (METRA's code: 1024, 1024).
    :param activation_fn: hidden activation (METRA's code: ReLU).
    :param learning_rate: Adam learning rate (METRA's code: 1e-4).
    :param batch_norm: normalise input and target with batch normalisation (``--sd_batch_norm 1``).
    :param batch_norm_momentum: the running statistics' momentum (METRA's code: 0.01).
    :param dual_learning_rate: unused (kept for :class:`sb3_fog.METRA`'s construction).
    :param initial_lambda: unused, as above.
    :param slack: unused, as above.
    :param xavier_init: xavier-uniform weights and zero biases (garage's defaults); ``False``: PyTorch's.
    :param fused_adam: Adam as one fused kernel per step.
    :param cnn_channels: unused (no frames).
    :param cnn_bf16: unused (no frames).
    """

    def __init__(
        self,
        state_shape: int | Sequence[int],
        skill_dim: int,
        net_arch: Sequence[int] = (1024, 1024),
        activation_fn: type[nn.Module] = nn.ReLU,
        learning_rate: float = 1e-4,
        batch_norm: bool = True,
        batch_norm_momentum: float = 0.01,
        dual_learning_rate: float | None = None,
        initial_lambda: float = 30.0,
        slack: float = 1e-3,
        xavier_init: bool = True,
        fused_adam: bool = True,
        cnn_channels: Sequence[int] = METRA_CNN_CHANNELS,
        cnn_bf16: bool = False,
    ) -> None:
        shape = (int(state_shape),) if np.isscalar(state_shape) else tuple(int(d) for d in state_shape)
        if len(shape) != 1:
            raise ValueError(
                f"DADS's skill dynamics read flat states, got observations of shape {shape}: the METRA code's DADS "
                "does not support pixels either; train DADS on a state env"
            )
        # The base class builds phi's net (replaced below) and the frozen lambda the save format expects.
        super().__init__(
            shape, skill_dim, net_arch=(), activation_fn=activation_fn, learning_rate=learning_rate,
            dual_learning_rate=dual_learning_rate, initial_lambda=initial_lambda, slack=slack, use_dual=False,
            xavier_init=xavier_init, fused_adam=fused_adam,
        )
        self._init_kwargs = dict(
            state_shape=shape, skill_dim=skill_dim, net_arch=tuple(net_arch), activation_fn=activation_fn,
            learning_rate=learning_rate, batch_norm=batch_norm, batch_norm_momentum=batch_norm_momentum,
            dual_learning_rate=dual_learning_rate, initial_lambda=initial_lambda, slack=slack,
            xavier_init=xavier_init, fused_adam=fused_adam, cnn_channels=tuple(cnn_channels), cnn_bf16=cnn_bf16,
        )
        state_dim = shape[0]
        self.net = build_mlp(state_dim + self.skill_dim, state_dim, net_arch, activation_fn)
        if xavier_init:
            for layer in self.net:
                if isinstance(layer, nn.Linear):
                    nn.init.xavier_uniform_(layer.weight)
                    nn.init.zeros_(layer.bias)
        self.batch_norm = batch_norm
        self.input_norm = nn.BatchNorm1d(state_dim, momentum=batch_norm_momentum, affine=False)
        self.target_norm = nn.BatchNorm1d(state_dim, momentum=batch_norm_momentum, affine=False)
        self.optimizer = th.optim.Adam(self.net.parameters(), lr=learning_rate, fused=fused_adam)

    def _log_likelihood(
        self, states: th.Tensor, next_states: th.Tensor, skills: th.Tensor, training: bool
    ) -> th.Tensor:
        inputs, targets = states, next_states - states
        if self.batch_norm:
            inputs = _normalise(inputs, self.input_norm, training)
            targets = _normalise(targets, self.target_norm, training)
        mean = self.net(th.cat([inputs, skills], dim=-1))
        # Independent(Normal(mean, 1), 1).log_prob(target)
        return (-0.5 * (targets - mean).pow(2) - 0.5 * LOG_2PI).sum(dim=-1)

    def log_likelihood(self, states: th.Tensor, next_states: th.Tensor, skills: th.Tensor) -> th.Tensor:
        """log q(s'|s, z) per transition, shape ``(B,)``, normalised with the running statistics (the
        reward's evaluation mode); ``skills`` as the dynamics read them, shape ``(B, D)``."""
        return self._log_likelihood(states, next_states, skills, training=False)

    def skill_reward(self, states: th.Tensor, next_states: th.Tensor, reward_skills: th.Tensor) -> th.Tensor:
        """log q(s'|s, z), the likelihood the reward compares with the marginal's (:meth:`dads_reward`)."""
        return self.log_likelihood(states, next_states, reward_skills)

    def dads_reward(
        self, states: th.Tensor, next_states: th.Tensor, skills: th.Tensor, alternative_skills: th.Tensor
    ) -> th.Tensor:
        """DADS's reward ``log q(s'|s,z) - log((q(s'|s,z) + sum_i q(s'|s,z_i)) / (L + 1))``, shape ``(B,)``.

        Computed as the METRA code does (``iod/dads.py``, ``_update_rewards``):
        ``log(L + 1) - log(1 + sum_i exp(clip(log q(s'|s,z_i) - log q(s'|s,z), -50, 50)))``.

        :param alternative_skills: L prior skills for every transition, shape ``(L, B, D)``.
        """
        n_samples, batch = alternative_skills.shape[:2]
        log_q = self.log_likelihood(states, next_states, skills)
        alternative_log_q = self.log_likelihood(
            states.repeat(n_samples, 1), next_states.repeat(n_samples, 1), alternative_skills.reshape(n_samples * batch, -1)
        ).view(n_samples, batch)
        ratios = th.exp(th.clamp(alternative_log_q - log_q.view(1, -1), -50, 50))
        return math.log(n_samples + 1) - th.log(1 + ratios.sum(dim=0))

    def losses(
        self, states: th.Tensor, next_states: th.Tensor, reward_skills: th.Tensor, weights: th.Tensor | None = None
    ) -> PhiLosses:
        """``loss = -mean(w log q(s'|s,z))`` on the batch statistics (the training forward pass: the running
        statistics move; ``_update_loss_sd``). :class:`DADS` passes ``w = (1 - d) B / sum(1 - d)``, the
        code's mean over non-terminal transitions, times f(s') when guided; the penalty and lambda loss are
        zeros (no constraint)."""
        log_q = self._log_likelihood(states, next_states, reward_skills, training=True)
        objective = log_q if weights is None else weights * log_q
        return PhiLosses(-objective.mean(), log_q.new_zeros(()), log_q, th.zeros_like(log_q), objective)


class DADS(METRA):
    """Dynamics-Aware Discovery of Skills (Sharma et al., 2020), as the official METRA code runs it
    (``--algo dads --inner 0 --unit_length 0 --dual_reg 0``); the score is ignored, as in METRA.

    Per gradient step (:meth:`sb3_fog.METRA.train`, unchanged): a skill-dynamics step on the
    likelihood of the minibatch's non-terminal transitions (:class:`SkillDynamics`), then the
    rewards relabelled with the updated dynamics against ``num_alt_samples`` prior skills
    (:meth:`relabel_rewards`), then METRA's SAC steps. Train it on skills from N(0, I) as the code
    does (``FoGWrapper(env, skill_dim=2, unit_length=False)``), on unit-sphere or on discrete ones.

    Example::

        >>> import gymnasium as gym
        >>> from sb3_fog import DADS, FoGWrapper
        >>> env = FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, unit_length=False)
        >>> model = DADS("MlpPolicy", env, learning_starts=200, policy_kwargs={"net_arch": [64, 64]},
        ...              phi_net_arch=(64, 64)).learn(800)

    :param policy: ``"MlpPolicy"`` (flat states: the skill dynamics do not read frames).
    :param env: a :class:`sb3_fog.FoGWrapper`-wrapped env (or a VecEnv of them).
    :param num_alt_samples: L, the prior skills per transition in the reward's marginal (METRA's code: 100).
    :param skill_dynamics_batch_norm: batch-normalise the dynamics' input and target (``--sd_batch_norm 1``).
    Every other parameter and default is :class:`sb3_fog.METRA`'s; ``phi_net_arch`` and
    ``phi_learning_rate`` are the skill dynamics' (the code's ``lr_te``), and ``initial_lambda``,
    ``dual_slack`` and ``dual_learning_rate`` have no effect (no dual term).
    """

    # flat states only: a config (or a user) naming "MultiInputPolicy" is told so before anything is built
    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {"MlpPolicy": MetraPolicy}
    phi_class = SkillDynamics

    def __init__(
        self,
        policy: Any,
        env: Any,
        *args: Any,
        num_alt_samples: int = 100,
        skill_dynamics_batch_norm: bool = True,
        **kwargs: Any,
    ) -> None:
        if num_alt_samples < 1:
            raise ValueError(f"num_alt_samples must be >= 1 (the marginal needs prior skills), got {num_alt_samples}")
        self.num_alt_samples = int(num_alt_samples)
        self.skill_dynamics_batch_norm = skill_dynamics_batch_norm
        super().__init__(policy, env, *args, **kwargs)

    def _phi_kwargs(self) -> dict[str, Any]:
        return {"batch_norm": self.skill_dynamics_batch_norm}

    def non_terminal_weights(self, batch: Samples) -> th.Tensor:
        """``(1 - d) B / (sum(1 - d) + 1e-12)``: with them ``-mean(w log q)`` is the code's mean over the
        batch's non-terminal transitions (``_update_loss_sd``), shape ``(B,)``."""
        mask = 1.0 - batch.dones.squeeze(-1)
        return mask * (mask.numel() / (mask.sum() + 1e-12))

    def phi_objective_weights(self, batch: Samples) -> th.Tensor | None:
        """The skill dynamics' per-transition weights: :meth:`non_terminal_weights` (f(s') times them in
        :class:`GuidedDADS`)."""
        return self.non_terminal_weights(batch)

    def relabel_rewards(self, batch: Samples) -> tuple[th.Tensor, th.Tensor]:
        """``f(s') r_DADS`` with the CURRENT skill dynamics and fresh prior skills (f = 1 here; FoG's score
        in :class:`GuidedDADS`).

        :return: rewards of shape ``(B, 1)`` and the scores used, shape ``(B,)``.
        """
        states, skills = self.split_observations(batch.observations)
        next_states, _ = self.split_observations(batch.next_observations)
        with th.no_grad():
            scores = self.transition_scores(batch)
            alternatives = sample_skills(self.skill_space, self.num_alt_samples * len(skills), skills.device)
            alternatives = self.skill_space.reward_vector(alternatives).view(self.num_alt_samples, len(skills), -1)
            rewards = self.phi.dads_reward(  # type: ignore[attr-defined]
                states, next_states, self.skill_space.reward_vector(skills), alternatives
            )
        return (scores * rewards).unsqueeze(-1), scores


class GuidedDADS(ScoreGuidance, DADS):
    """DADS guided by a score f(s') in [0, 1] the way FoG guides METRA (:class:`sb3_fog.fog.fog.ScoreGuidance`).

    - reward: ``r = f(s') r_DADS``: an f = 0 transition is paid 0;
    - skill dynamics: ``-mean(f(s') (1 - d) log q(s'|s,z))`` over the non-terminal transitions
      (``weighted_phi_objective=True``, the default). The argument of FoG's appendix A carries:
      DADS's objective is the variational bound ``E[log q(s'|s,z) - log p(s'|s)]`` on I(S'; Z | S),
      whose second term does not depend on q; the supremum over q of the f-weighted bound is the
      supremum of ``E[f(s') log q(s'|s,z)]``, maximum likelihood under the f-weighted distribution of
      transitions: q models the dynamics where f is high. The batch normalisation's statistics stay
      those of every sampled transition.

    :param weighted_phi_objective: re-weight the dynamics' likelihood by f(s') too; ``False``: only the reward sees f.
    Every other parameter and default is :class:`DADS`'s. The env needs a score (``FoGWrapper(..., score=...)``):
    :class:`~sb3_fog.fog.fog.ScoreGuidance` refuses steps without one.
    """

    def phi_objective_weights(self, batch: Samples) -> th.Tensor | None:
        """f(s') (with ``weighted_phi_objective``) times DADS's :meth:`~DADS.non_terminal_weights`."""
        scores = ScoreGuidance.phi_objective_weights(self, batch)  # type: ignore[arg-type]
        weights = self.non_terminal_weights(batch)
        return weights if scores is None else scores * weights
