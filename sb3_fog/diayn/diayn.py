"""DIAYN (Eysenbach et al., 2019) as the official METRA code runs it, and its FoG-guided variant.

The METRA code's DIAYN is ``--algo metra --inner 0 --unit_length 0 --dual_reg 0``
(``seohongpark/METRA``, README "DIAYN on state-based Ant"). With ``inner=0`` its ``traj_encoder`` is
read as the skill discriminator q(z|s'), and ``iod/metra.py`` computes, for a minibatch:

* ``_update_rewards``: discrete skills ``r = -cross_entropy(mean(s'), argmax z)``, the log-softmax of
  the encoder's output at the skill's index; continuous skills ``r = traj_encoder(s').log_prob(z)``,
  the log-density of z under a diagonal Gaussian whose mean and std are both networks of s'
  (``GaussianMLPIndependentStdModuleEx``: a mean MLP and a log-std MLP, std = exp, clamped at
  ``min_std=1e-6``, the log-std's output bias at log(init_std = 1) = 0);
* ``_update_loss_te`` with ``dual_reg=0``: ``te_obj = rewards``, ``loss_te = -te_obj.mean()``:
  the discriminator's maximum likelihood on (s', z), no constraint, no lambda;
* ``_train_components``: the encoder step, then the rewards recomputed with the UPDATED encoder for
  the SAC step, as :meth:`sb3_fog.METRA.train` does.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import torch as th
from torch import nn

from sb3_fog.fog.fog import ScoreGuidance
from sb3_fog.metra.metra import METRA, Samples
from sb3_fog.networks import METRA_CNN_CHANNELS
from sb3_fog.phi import MetraPhi, PhiLosses, build_mlp
from sb3_fog.skills import DiscreteSkills, GaussianSkills, SkillSpace


def skill_log_prior(skill_space: SkillSpace, skills: th.Tensor) -> th.Tensor:
    """log p(z) of each skill under the distribution the skill space draws from, shape ``(B,)``.

    Discrete: ``log(1/K)``; :class:`~sb3_fog.skills.GaussianSkills`: the standard normal's
    log-density; unit-sphere skills: minus the log of the sphere's area
    ``2 pi^(D/2) / Gamma(D/2)`` (uniform on it).
    """
    dim = skill_space.dim
    if isinstance(skill_space, DiscreteSkills):
        return th.full(skills.shape[:-1], -math.log(dim), dtype=skills.dtype, device=skills.device)
    if isinstance(skill_space, GaussianSkills):
        return -0.5 * skills.pow(2).sum(dim=-1) - 0.5 * dim * math.log(2 * math.pi)
    log_area = math.log(2.0) + 0.5 * dim * math.log(math.pi) - math.lgamma(0.5 * dim)
    return th.full(skills.shape[:-1], -log_area, dtype=skills.dtype, device=skills.device)


class DIAYNPhi(MetraPhi):
    """DIAYN's skill discriminator q(z|s'), in the place and with the save/load of METRA's phi.

    ``net`` is the METRA code's ``traj_encoder`` mean (for discrete skills: the logits); continuous
    skills add ``log_std_net``, its independent log-std MLP of the same widths (xavier-uniform
    weights, zero biases: log std 0 at the start, ``init_std=1``). One Adam optimises both. There is
    no dual term: lambda is kept (frozen) only because the base class stores it.

    Example::

        >>> phi = DIAYNPhi(state_shape=2, skill_dim=3, discrete=True, net_arch=(16,))
        >>> phi.log_likelihood(th.zeros(4, 2), th.eye(3)[[0, 1, 2, 0]]).shape
        torch.Size([4])

    :param state_shape: the shape of what q reads: ``(state_dim,)`` (an int is accepted) or frames.
    :param skill_dim: D, the number of skills (discrete) or skill dimensions (continuous).
    :param discrete: a categorical q over D one-hot skills; ``False``: a diagonal Gaussian over R^D.
    :param net_arch: hidden widths of the mean MLP and of the log-std MLP (METRA: 1024, 1024).
    :param activation_fn: hidden activation (METRA's code: ReLU).
    :param learning_rate: Adam learning rate of q (METRA: 1e-4).
    :param min_std: the Gaussian's smallest std (METRA's code: 1e-6; its log-std is clamped there).
    :param dual_learning_rate: unused (kept for :class:`sb3_fog.METRA`'s construction).
    :param initial_lambda: unused, as above.
    :param slack: unused, as above.
    :param xavier_init: xavier-uniform weights and zero biases (METRA's code); ``False``: PyTorch's.
    :param fused_adam: Adam as one fused kernel per step.
    :param cnn_channels: the CNN's widths for frames; mean and log-std read the same CNN features,
        as the METRA code's ``with_encoder`` puts one encoder before both.
    :param cnn_bf16: run the CNN under bf16 autocast.
    """

    def __init__(
        self,
        state_shape: int | Sequence[int],
        skill_dim: int,
        discrete: bool = False,
        net_arch: Sequence[int] = (1024, 1024),
        activation_fn: type[nn.Module] = nn.ReLU,
        learning_rate: float = 1e-4,
        min_std: float = 1e-6,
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
        self._init_kwargs = dict(
            state_shape=state_shape, skill_dim=skill_dim, discrete=discrete, net_arch=tuple(net_arch),
            activation_fn=activation_fn, learning_rate=learning_rate, min_std=min_std,
            dual_learning_rate=dual_learning_rate, initial_lambda=initial_lambda, slack=slack, xavier_init=xavier_init,
            fused_adam=fused_adam, cnn_channels=tuple(cnn_channels), cnn_bf16=cnn_bf16,
        )
        if not min_std > 0:
            raise ValueError(f"min_std must be > 0, got {min_std}")
        self.discrete = discrete
        self.log_min_std = math.log(min_std)
        self.log_std_net: nn.Sequential | None = None
        if not discrete:
            pixels = len(self.state_shape) == 3
            in_dim = self.net[0].output_dim(self.state_shape) if pixels else self.state_shape[0]  # type: ignore[operator]
            self.log_std_net = build_mlp(in_dim, self.skill_dim, net_arch, activation_fn)
            if xavier_init:
                for layer in self.log_std_net:
                    if isinstance(layer, nn.Linear):
                        nn.init.xavier_uniform_(layer.weight)
                        nn.init.zeros_(layer.bias)  # the output's: log(init_std = 1) = 0, garage's _init_std_b
        parameters = [parameter for name, parameter in self.named_parameters() if name != "log_lambda"]
        self.optimizer = th.optim.Adam(parameters, lr=learning_rate, fused=fused_adam)

    def distribution_parameters(self, next_states: th.Tensor) -> tuple[th.Tensor, th.Tensor | None]:
        """q's output for s': the logits (discrete; log std ``None``), or the mean and clamped log std."""
        if self.log_std_net is None:
            return self.net(next_states), None
        if len(self.state_shape) == 3:
            features = self.net[0](next_states)
            mean = self.net[1:](features)
        else:
            features, mean = next_states, self.net(next_states)
        return mean, self.log_std_net(features).clamp(min=self.log_min_std)

    def log_likelihood(self, next_states: th.Tensor, skills: th.Tensor) -> th.Tensor:
        """log q(z|s') per transition, shape ``(B,)`` (the METRA code's ``inner=0`` reward).

        :param next_states: s', shape ``(B, *state_shape)``.
        :param skills: z: one-hot (or centred one-hot: only the argmax is read) for discrete skills,
            the skill vectors for continuous ones.
        """
        mean, log_std = self.distribution_parameters(next_states)
        if log_std is None:
            # -F.cross_entropy(logits, z.argmax(1), reduction="none") in iod/metra.py
            return mean.log_softmax(dim=-1).gather(-1, skills.argmax(dim=-1, keepdim=True)).squeeze(-1)
        # Independent(Normal(mean, std), 1).log_prob(z)
        return (-0.5 * ((skills - mean) / log_std.exp()).pow(2) - log_std - 0.5 * math.log(2 * math.pi)).sum(dim=-1)

    def skill_reward(self, states: th.Tensor, next_states: th.Tensor, reward_skills: th.Tensor) -> th.Tensor:
        """log q(z|s'), one value per transition (``states`` is not read: DIAYN rewards the state reached)."""
        return self.log_likelihood(next_states, reward_skills)

    def losses(
        self, states: th.Tensor, next_states: th.Tensor, reward_skills: th.Tensor, weights: th.Tensor | None = None
    ) -> PhiLosses:
        """``loss = -mean(w log q(z|s'))`` (``_update_loss_te`` with ``dual_reg=0``; w = 1 unguided, FoG's
        f(s') guided); the penalty and lambda loss are zeros (no constraint)."""
        log_q = self.log_likelihood(next_states, reward_skills)
        objective = log_q if weights is None else weights * log_q
        zeros = th.zeros_like(log_q)
        return PhiLosses(-objective.mean(), log_q.new_zeros(()), log_q, zeros, objective)


class DIAYN(METRA):
    """Diversity Is All You Need (Eysenbach et al., 2019), as the official METRA code runs it
    (``--inner 0 --unit_length 0 --dual_reg 0``); the score is ignored, as in METRA.

    Per gradient step (:meth:`sb3_fog.METRA.train`, unchanged): a discriminator step on
    ``-mean(log q(z|s'))`` (:class:`DIAYNPhi`), then the rewards relabelled with the updated
    discriminator, ``r = log q(z|s') - log p(z)`` (DIAYN's eq. 3; :meth:`relabel_rewards`), then
    METRA's SAC steps. Train it on skills from N(0, I) as the code does
    (``FoGWrapper(env, skill_dim=2, unit_length=False)``), or on discrete ones (``discrete=True``).

    The METRA code's reward is ``log q(z|s')`` alone: log p(z) is a constant (discrete skills) or
    fixed for a trajectory (its skill), which with fixed-length episodes shifts every action's value
    alike. It is kept here by default because FoG multiplies the reward by f(s') (:class:`GuidedDIAYN`):
    ``f log q`` with ``log q <= 0`` would pay an f = 0 state most, while ``f (log q - log p)`` is
    positive where the skill is recognised better than chance. ``subtract_log_prior=False`` gives
    the code's reward exactly.

    Example::

        >>> import gymnasium as gym
        >>> from sb3_fog import DIAYN, FoGWrapper
        >>> env = FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, unit_length=False)
        >>> model = DIAYN("MlpPolicy", env, learning_starts=200, policy_kwargs={"net_arch": [64, 64]},
        ...               phi_net_arch=(64, 64)).learn(800)

    :param policy: as :class:`sb3_fog.METRA`'s.
    :param env: a :class:`sb3_fog.FoGWrapper`-wrapped env (or a VecEnv of them).
    :param subtract_log_prior: the reward is ``log q(z|s') - log p(z)`` (DIAYN's paper); ``False``:
        ``log q(z|s')`` (the METRA code's).
    :param phi_min_std: the discriminator Gaussian's smallest std (METRA's code: 1e-6).
    Every other parameter and default is :class:`sb3_fog.METRA`'s; ``phi_net_arch`` and
    ``phi_learning_rate`` are the discriminator's, and ``initial_lambda``, ``dual_slack`` and
    ``dual_learning_rate`` have no effect (no dual term).
    """

    phi_class = DIAYNPhi

    def __init__(
        self,
        policy: Any,
        env: Any,
        *args: Any,
        subtract_log_prior: bool = True,
        phi_min_std: float = 1e-6,
        **kwargs: Any,
    ) -> None:
        self.subtract_log_prior = subtract_log_prior
        self.phi_min_std = phi_min_std
        super().__init__(policy, env, *args, **kwargs)

    def _phi_kwargs(self) -> dict[str, Any]:
        return {"discrete": isinstance(self.skill_space, DiscreteSkills), "min_std": self.phi_min_std}

    def relabel_rewards(self, batch: Samples) -> tuple[th.Tensor, th.Tensor]:
        """``f(s') (log q(z|s') - log p(z))`` with the CURRENT discriminator (f = 1 here; FoG's score in
        :class:`GuidedDIAYN`); without ``subtract_log_prior``, ``f(s') log q(z|s')``.

        :return: rewards of shape ``(B, 1)`` and the scores used, shape ``(B,)``.
        """
        _, skills = self.split_observations(batch.observations)
        next_states, _ = self.split_observations(batch.next_observations)
        with th.no_grad():
            scores = self.transition_scores(batch)
            rewards = self.phi.log_likelihood(next_states, skills)  # type: ignore[attr-defined]
            if self.subtract_log_prior:
                rewards = rewards - skill_log_prior(self.skill_space, skills)
        return (scores * rewards).unsqueeze(-1), scores


class GuidedDIAYN(ScoreGuidance, DIAYN):
    """DIAYN guided by a score f(s') in [0, 1] the way FoG guides METRA (:class:`sb3_fog.fog.fog.ScoreGuidance`).

    - reward: ``r = f(s') (log q(z|s') - log p(z))``: an f = 0 transition is paid 0, a recognised
      skill in a desirable state a positive amount;
    - discriminator: ``-mean(f(s') log q(z|s'))`` (``weighted_phi_objective=True``, the default).
      The argument of FoG's appendix A carries: DIAYN's representation objective IS its reward's
      expectation (``te_obj = rewards`` in the METRA code), a variational lower bound on I(S'; Z);
      re-weighting the reward re-weights that objective, and maximising it over q (with pi) is the
      supremum of the re-weighted objective, whose maximiser is the posterior of z under the
      f-weighted state distribution: q learns to tell skills apart where f is high.

    :param weighted_phi_objective: re-weight the discriminator's likelihood by f(s') too; ``False``:
        only the reward sees f.
    Every other parameter and default is :class:`DIAYN`'s.
    """
