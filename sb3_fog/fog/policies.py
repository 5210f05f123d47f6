"""METRA's SAC networks: 2 x 1024, tanh in the actor, ReLU in the twin critics."""

from __future__ import annotations

from typing import Any

from gymnasium import spaces
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.common.type_aliases import Schedule
from stable_baselines3.sac.policies import Actor, SACPolicy
from torch import nn


class MetraPolicy(SACPolicy):
    """SB3's ``SACPolicy`` with METRA's defaults and a separate actor activation.

    METRA's official code uses 2 x 1024 hidden layers with tanh in the policy and ReLU in the
    critics, no layer norm, and a tanh-squashed Gaussian with log-std clamped at 2 (as SB3's actor).

    :param actor_activation_fn: hidden activation of the actor (METRA: tanh); ``activation_fn`` is
        the critics'.
    Other parameters are those of ``SACPolicy``; ``net_arch`` defaults to ``[1024, 1024]``.
    """

    def __init__(
        self,
        observation_space: spaces.Space,
        action_space: spaces.Box,
        lr_schedule: Schedule,
        net_arch: list[int] | dict[str, list[int]] | None = None,
        activation_fn: type[nn.Module] = nn.ReLU,
        actor_activation_fn: type[nn.Module] = nn.Tanh,
        **kwargs: Any,
    ) -> None:
        self.actor_activation_fn = actor_activation_fn
        super().__init__(
            observation_space,
            action_space,
            lr_schedule,
            net_arch=[1024, 1024] if net_arch is None else net_arch,
            activation_fn=activation_fn,
            **kwargs,
        )

    def make_actor(self, features_extractor: BaseFeaturesExtractor | None = None) -> Actor:
        actor_kwargs = self._update_features_extractor(self.actor_kwargs, features_extractor)
        actor_kwargs["activation_fn"] = self.actor_activation_fn
        return Actor(**actor_kwargs).to(self.device)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data["actor_activation_fn"] = self.actor_activation_fn
        return data


MlpPolicy = MetraPolicy
