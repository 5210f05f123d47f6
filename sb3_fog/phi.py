"""phi and its dual multiplier: METRA's representation objective (paper eqs. 3-5).

The official METRA code differs from the paper's notation in three places, all followed here:

* the temporal-distance constraint uses the MEAN over latent dims of ``(phi(s') - phi(s))^2``,
  not the norm: ``penalty = min(eps, 1 - mean_d (phi(s') - phi(s))_d^2)``;
* lambda is stored as ``log lambda`` (initial lambda 30) and its loss is
  ``log_lambda * mean(penalty.detach())``: a violated constraint (negative penalty) raises lambda;
* phi's objective uses ``lambda.detach()``: ``r_skill + lambda * penalty``, maximised.

FoG re-weights that objective (paper appendix A, eq. ``dsd_fog_1``): the supremum over pi AND phi of
``f(s') (phi(s') - phi(s))^T z`` under the same constraint, so phi maximises
``f(s') r_skill + lambda * penalty`` (pass the scores as ``weights``). In METRA's code phi's loss is built
from the very reward tensor the policy gets, which is where a score re-weighting lands.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
import torch as th
from torch import nn
from torch.nn.utils.parametrizations import spectral_norm

from sb3_fog.networks import METRA_CNN_CHANNELS, MetraCNN


class PhiLosses(NamedTuple):
    """What one evaluation of METRA's objective gives."""

    phi_loss: th.Tensor  #: minus the mean of r_skill + lambda * penalty (to minimise)
    lambda_loss: th.Tensor  #: log_lambda * mean(penalty), penalty detached
    skill_reward: th.Tensor  #: (phi(s') - phi(s))^T z per transition (not detached)
    penalty: th.Tensor  #: min(eps, 1 - mean((phi(s') - phi(s))^2)) per transition
    objective_reward: th.Tensor  #: the reward phi's objective maximises: f(s') r_skill (r_skill unweighted)


def metra_losses(
    phi_states: th.Tensor,
    phi_next_states: th.Tensor,
    reward_skills: th.Tensor,
    log_lambda: th.Tensor,
    slack: float = 1e-3,
    weights: th.Tensor | None = None,
) -> PhiLosses:
    """METRA's phi and lambda losses for a minibatch (paper eqs. 3-4, as the official code does).

    With ``weights`` (FoG's scores f(s')) the skill reward in phi's objective is re-weighted
    (appendix A, eq. ``dsd_fog_1``); the constraint term is not: a transition with f = 0 still
    keeps phi's steps within the temporal distance.

    :param phi_states: phi(s), shape ``(B, D)``.
    :param phi_next_states: phi(s'), shape ``(B, D)``.
    :param reward_skills: the skill vectors of the reward (centred one-hot for discrete skills).
    :param log_lambda: the scalar log of the dual multiplier.
    :param slack: the slack epsilon of the constraint.
    :param weights: per-transition weights of the skill reward, shape ``(B,)`` (FoG: f(s')); ``None``: 1.
    """
    delta = phi_next_states - phi_states
    skill_reward = (delta * reward_skills).sum(dim=-1)  # eq. 5
    objective_reward = skill_reward if weights is None else weights * skill_reward  # eq. 6 / dsd_fog_1
    penalty = th.clamp(1.0 - delta.pow(2).mean(dim=-1), max=slack)  # min(eps, d(s, s') - ...), mean over dims
    phi_objective = objective_reward + log_lambda.exp().detach() * penalty  # eq. 3
    lambda_loss = log_lambda * penalty.detach().mean()  # eq. 4
    return PhiLosses(-phi_objective.mean(), lambda_loss, skill_reward, penalty, objective_reward)


def build_mlp(in_dim: int, out_dim: int, net_arch: Sequence[int], activation_fn: type[nn.Module]) -> nn.Sequential:
    """A plain MLP: ``in -> [Linear, activation] * len(net_arch) -> Linear -> out``."""
    layers: list[nn.Module] = []
    last = in_dim
    for width in net_arch:
        layers += [nn.Linear(last, width), activation_fn()]
        last = width
    layers.append(nn.Linear(last, out_dim))
    return nn.Sequential(*layers)


class MetraPhi(nn.Module):
    """The state representation phi: S -> R^D with its dual multiplier and optimisers.

    Flat states go through an MLP; frames (``state_shape = (C, H, W)``, ``uint8``) first go through
    METRA's CNN (:class:`sb3_fog.networks.MetraCNN`), then the MLP.

    One module serves both training paths: :class:`sb3_fog.FoG` trains it from replayed minibatches
    and relabels rewards with it; on the stock path an :class:`sb3_fog.online_phi.OnlinePhiTrainer`
    trains it from the transitions of the env (or, with :class:`sb3_fog.PhiTrainingCallback`, of
    every env) and :class:`sb3_fog.wrappers.IntrinsicReward` reads it. It is an ``nn.Module``, so
    that a METRA model saves it as its own parameters; a stock model, whose ``save`` knows nothing
    of it, pickles its ``phi`` attribute, which :meth:`__reduce__` makes portable. Its two Adam
    optimisers are attributes (``optimizer``, ``lambda_optimizer``) like a SB3 policy's.

    Example::

        >>> phi = MetraPhi(state_shape=2, skill_dim=2, net_arch=(32, 32))
        >>> s, s_next, z = th.zeros(8, 2), th.ones(8, 2), th.ones(8, 2) / 2 ** 0.5
        >>> stats = phi.update(s, s_next, z)
        >>> sorted(stats)
        ['lambda', 'lambda_loss', 'penalty', 'phi_loss', 'skill_reward']

    :param state_shape: the shape of what phi reads: ``(state_dim,)`` (an int is accepted) or
        ``(C, H, W)`` frames.
    :param skill_dim: D, the size of phi's output and of the skills.
    :param net_arch: hidden layer widths (METRA: 1024, 1024).
    :param activation_fn: hidden activation (METRA: ReLU).
    :param learning_rate: Adam learning rate of phi (METRA: 1e-4).
    :param dual_learning_rate: Adam learning rate of log lambda (METRA: the same 1e-4).
    :param initial_lambda: lambda at the start (METRA: 30).
    :param slack: the constraint's slack epsilon (METRA: 1e-3).
    :param use_dual: train with the dual constraint (METRA). ``False`` drops the penalty from
        phi's objective and freezes lambda, as LSD does.
    :param spectral_normalization: spectrally normalise every linear and convolutional layer
        (LSD's 1-Lipschitz phi; METRA's code normalises the pixel encoder as well).
    :param xavier_init: initialise the MLP's weights xavier-uniform with zero biases, as METRA's
        code initialises phi; ``False`` keeps PyTorch's default initialisation.
    :param fused_adam: phi's Adam as one fused kernel per step (faster; rounds differently from the
        per-parameter loop in the last bits). lambda's one-number Adam is never fused.
    :param cnn_channels: the widths of the CNN's convolutions, for frames (METRA: 48, 96, 192, 384;
        fewer and narrower layers fit small frames on a CPU, e.g. ``(16, 32, 64)`` for 32 x 32).
    :param cnn_bf16: run the CNN under bf16 autocast (:class:`sb3_fog.networks.MetraCNN`); the MLP,
        the losses and lambda stay float32.
    """

    def __init__(
        self,
        state_shape: int | Sequence[int],
        skill_dim: int,
        net_arch: Sequence[int] = (1024, 1024),
        activation_fn: type[nn.Module] = nn.ReLU,
        learning_rate: float = 1e-4,
        dual_learning_rate: float | None = None,
        initial_lambda: float = 30.0,
        slack: float = 1e-3,
        use_dual: bool = True,
        spectral_normalization: bool = False,
        xavier_init: bool = True,
        fused_adam: bool = True,
        cnn_channels: Sequence[int] = METRA_CNN_CHANNELS,
        cnn_bf16: bool = False,
    ) -> None:
        super().__init__()
        # What __reduce__ rebuilds this phi from (its weights and optimiser states come after).
        self._init_kwargs: dict[str, Any] = dict(
            state_shape=state_shape, skill_dim=skill_dim, net_arch=tuple(net_arch), activation_fn=activation_fn,
            learning_rate=learning_rate, dual_learning_rate=dual_learning_rate, initial_lambda=initial_lambda,
            slack=slack, use_dual=use_dual, spectral_normalization=spectral_normalization, xavier_init=xavier_init,
            fused_adam=fused_adam, cnn_channels=tuple(cnn_channels), cnn_bf16=cnn_bf16,
        )
        if initial_lambda <= 0:
            raise ValueError(f"initial_lambda must be > 0 (it is stored as its log), got {initial_lambda}")
        self.state_shape = (int(state_shape),) if np.isscalar(state_shape) else tuple(int(d) for d in state_shape)
        self.skill_dim = int(skill_dim)
        self.slack = float(slack)
        self.use_dual = use_dual
        if len(self.state_shape) == 3:
            encoder = MetraCNN(self.state_shape[0], tuple(cnn_channels), bf16=cnn_bf16)
            mlp = build_mlp(encoder.output_dim(self.state_shape), self.skill_dim, net_arch, activation_fn)
            self.net = nn.Sequential(encoder, *mlp)
        elif len(self.state_shape) == 1:
            mlp = build_mlp(self.state_shape[0], self.skill_dim, net_arch, activation_fn)
            self.net = mlp
        else:
            raise ValueError(f"phi reads flat states (D,) or frames (C, H, W); got shape {self.state_shape}")
        if xavier_init:
            for layer in mlp:
                if isinstance(layer, nn.Linear):
                    nn.init.xavier_uniform_(layer.weight)
                    nn.init.zeros_(layer.bias)
        if spectral_normalization:
            # Registered in place on every layer with weights, the CNN's convolutions included.
            for layer in [module for module in self.net.modules() if isinstance(module, (nn.Linear, nn.Conv2d))]:
                spectral_norm(layer)
        self.log_lambda = nn.Parameter(th.tensor(math.log(initial_lambda), dtype=th.float32))
        self.optimizer = th.optim.Adam(self.net.parameters(), lr=learning_rate, fused=fused_adam)
        self.lambda_optimizer = th.optim.Adam([self.log_lambda], lr=dual_learning_rate or learning_rate)

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:
        # Pickled as constructor arguments plus CPU copies of the weights and both optimiser states: a
        # stock SB3 model pickles its phi attribute on save, and a phi saved on a GPU must load on a
        # CPU-only machine. deepcopy goes the same way and keeps the device.
        state = {
            "module": self.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "lambda_optimizer": self.lambda_optimizer.state_dict(),
        }
        return _rebuild_phi, (type(self), self._init_kwargs, _on_cpu(state), str(self.log_lambda.device))

    @property
    def lambda_value(self) -> float:
        return float(self.log_lambda.detach().exp())

    def forward(self, states: th.Tensor) -> th.Tensor:
        return self.net(states)

    def embed_pair(self, states: th.Tensor, next_states: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        """phi(s) and phi(s') in one forward pass (one batched matmul instead of two)."""
        both = self.net(th.cat([states, next_states], dim=0))
        return both[: len(states)], both[len(states) :]

    def skill_reward(self, states: th.Tensor, next_states: th.Tensor, reward_skills: th.Tensor) -> th.Tensor:
        """METRA's intrinsic reward ``(phi(s') - phi(s))^T z`` (eq. 5), one value per transition."""
        phi_states, phi_next = self.embed_pair(states, next_states)
        return ((phi_next - phi_states) * reward_skills).sum(dim=-1)

    def losses(
        self, states: th.Tensor, next_states: th.Tensor, reward_skills: th.Tensor, weights: th.Tensor | None = None
    ) -> PhiLosses:
        """METRA's losses on a minibatch; ``weights`` (FoG's f(s')) re-weight the skill reward."""
        phi_states, phi_next = self.embed_pair(states, next_states)
        losses = metra_losses(phi_states, phi_next, reward_skills, self.log_lambda, self.slack, weights)
        if not self.use_dual:
            losses = losses._replace(phi_loss=-losses.objective_reward.mean())
        return losses

    def update(
        self,
        states: th.Tensor,
        next_states: th.Tensor,
        reward_skills: th.Tensor,
        weights: th.Tensor | None = None,
        as_tensors: bool = False,
    ) -> dict[str, Any]:
        """One phi step then one lambda step on a minibatch (METRA's order); returns statistics.

        :param weights: per-transition weights of the skill reward in phi's objective (FoG: the
            scores f(s')); ``None`` for METRA's unweighted objective.
        :param as_tensors: return the statistics as detached 0-d tensors, not floats: no wait for
            the device in every step (a training loop converts them once per ``train``).
        """
        losses = self.losses(states, next_states, reward_skills, weights)
        self.optimizer.zero_grad()
        losses.phi_loss.backward()
        self.optimizer.step()
        if self.use_dual:
            # The lambda loss uses the penalty of the pre-update phi, as METRA computes both together.
            self.lambda_optimizer.zero_grad()
            losses.lambda_loss.backward()
            self.lambda_optimizer.step()
        stats = {
            "phi_loss": losses.phi_loss.detach(),
            "lambda_loss": losses.lambda_loss.detach(),
            "skill_reward": losses.skill_reward.detach().mean(),
            "penalty": losses.penalty.detach().mean(),
            "lambda": self.log_lambda.detach().exp(),
        }
        return stats if as_tensors else {key: value.item() for key, value in stats.items()}


def _on_cpu(value: Any) -> Any:
    """A copy of nested dicts / lists / tensors with every tensor on the CPU."""
    if isinstance(value, th.Tensor):
        return value.detach().to("cpu", copy=True)
    if isinstance(value, dict):
        return {key: _on_cpu(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return type(value)(_on_cpu(item) for item in value)
    return value


def _available(device: str) -> th.device:
    """``device`` if this machine has it, else the CPU (a phi pickled on a GPU, loaded without one)."""
    wanted = th.device(device)
    if wanted.type == "cuda" and not th.cuda.is_available():
        return th.device("cpu")
    if wanted.type == "mps" and not (hasattr(th.backends, "mps") and th.backends.mps.is_available()):
        return th.device("cpu")
    return wanted


def _rebuild_phi(cls: type[MetraPhi], init_kwargs: dict[str, Any], state: dict[str, Any], device: str) -> MetraPhi:
    """Unpickle a :class:`MetraPhi`: construct, then load weights and optimiser states."""
    # Construction draws initial weights that are overwritten at once: keep the global RNG untouched.
    with th.random.fork_rng(devices=[]):
        phi = cls(**init_kwargs)
    phi.load_state_dict(state["module"])
    phi.to(_available(device))
    # After the move, so that Adam's moments land on the parameters' device.
    phi.optimizer.load_state_dict(state["optimizer"])
    phi.lambda_optimizer.load_state_dict(state["lambda_optimizer"])
    return phi
