"""METRA's SAC networks: 2 x 1024, tanh in the actor, ReLU in the twin critics; a CNN each for pixels."""

from __future__ import annotations

from typing import Any

import torch as th
from gymnasium import spaces
from stable_baselines3.common.policies import ContinuousCritic
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.common.type_aliases import Schedule
from stable_baselines3.sac.policies import Actor, SACPolicy
from torch import nn

from sb3_fog.networks import AutocastSequential, PixelExtractor, PixelSkillExtractor


def fused_adam_kwargs(optimizer_class: type[th.optim.Optimizer], optimizer_kwargs: dict[str, Any] | None) -> dict[str, Any]:
    """Adam's kwargs with ``fused=True`` unless the caller chose: one kernel per step instead of a
    loop over the parameters (a seventh of a 2 x 1024 gradient step on the CPU). It rounds in its
    own order, so results differ from SB3's default Adam in the last bits; ``fused=False`` restores it."""
    kwargs = dict(optimizer_kwargs or {})
    if optimizer_class in (th.optim.Adam, th.optim.AdamW) and "foreach" not in kwargs:
        kwargs.setdefault("fused", True)
    return kwargs


def cpu_has_bf16() -> bool:
    """Whether this CPU has bf16 matrix instructions (AVX512-BF16 or AMX-BF16; read from /proc/cpuinfo)."""
    try:
        with open("/proc/cpuinfo") as cpuinfo:
            flags = cpuinfo.read()
    except OSError:
        return False
    return "avx512_bf16" in flags or "amx_bf16" in flags


def bf16_available() -> bool:
    """Whether bf16 autocast pays here: a GPU, or a CPU with bf16 instructions (:func:`cpu_has_bf16`)."""
    return th.cuda.is_available() or cpu_has_bf16()


def require_bf16(option: str) -> None:
    """Refuse the bf16 option ``option`` where :func:`bf16_available` says it would only be slower.

    :raises ValueError: no GPU and no bf16 instructions.
    """
    if not bf16_available():
        raise ValueError(f"{option}=True needs a GPU or a CPU with bf16 instructions (AVX512-BF16 / AMX-BF16); this one has none")


class MetraPolicy(SACPolicy):
    """SB3's ``SACPolicy`` with METRA's defaults and a separate actor activation.

    METRA's official code uses 2 x 1024 hidden layers with tanh in the policy and ReLU in the
    critics, no layer norm, and a tanh-squashed Gaussian with log-std clamped at 2 (as SB3's actor).

    :param actor_activation_fn: hidden activation of the actor (METRA: tanh); ``activation_fn`` is
        the critics'.
    :param optimizer_class: the actor's and critics' optimiser (METRA: Adam).
    :param optimizer_kwargs: its extra arguments; Adam gets ``fused=True`` unless they say otherwise
        (:func:`fused_adam_kwargs`).
    :param bf16_matmuls: run the actor's hidden layers and the Q networks under bf16 autocast
        (:class:`AutocastSequential`; phi, the action head and every loss stay float32). Experimental,
        off by default; refused on a CPU without bf16 instructions (:func:`cpu_has_bf16`), where it
        would be slower. Its timings and learning checks: docs/methods.md.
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
        optimizer_class: type[th.optim.Optimizer] = th.optim.Adam,
        optimizer_kwargs: dict[str, Any] | None = None,
        bf16_matmuls: bool = False,
        **kwargs: Any,
    ) -> None:
        if bf16_matmuls:
            require_bf16("bf16_matmuls")
        self.actor_activation_fn = actor_activation_fn
        self.bf16_matmuls = bf16_matmuls
        super().__init__(
            observation_space,
            action_space,
            lr_schedule,
            net_arch=[1024, 1024] if net_arch is None else net_arch,
            activation_fn=activation_fn,
            optimizer_class=optimizer_class,
            optimizer_kwargs=fused_adam_kwargs(optimizer_class, optimizer_kwargs),
            **kwargs,
        )

    def make_actor(self, features_extractor: BaseFeaturesExtractor | None = None) -> Actor:
        actor_kwargs = self._update_features_extractor(self.actor_kwargs, features_extractor)
        actor_kwargs["activation_fn"] = self.actor_activation_fn
        actor = Actor(**actor_kwargs)
        if self.bf16_matmuls:
            actor.latent_pi = AutocastSequential(*actor.latent_pi)  # the hidden layers; mu and log std stay fp32
        return actor.to(self.device)

    def make_critic(self, features_extractor: BaseFeaturesExtractor | None = None) -> ContinuousCritic:
        critic = super().make_critic(features_extractor)
        if self.bf16_matmuls:
            use_bf16_q_networks(critic)
        return critic

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data["actor_activation_fn"] = self.actor_activation_fn
        data["bf16_matmuls"] = self.bf16_matmuls
        return data

    def set_training_mode(self, mode: bool) -> None:
        # SB3's predict calls this on every collection step, and Module.train walks every submodule
        # (~12% of a HalfCheetah collection); skip it when actor and critic are in that mode already.
        if self.training == mode and self.actor.training == mode and self.critic.training == mode:
            return
        super().set_training_mode(mode)


MlpPolicy = MetraPolicy


def use_bf16_q_networks(critic: ContinuousCritic) -> None:
    """Run every Q network of ``critic`` under bf16 autocast (same modules and state-dict keys)."""
    for index, q_net in enumerate(critic.q_networks):
        wrapped = AutocastSequential(*q_net)
        critic.q_networks[index] = wrapped
        setattr(critic, f"qf{index}", wrapped)  # SB3 registers each Q as qf0, qf1, ...


class SeparateEncoderCritic(ContinuousCritic):
    """Twin Q networks, each with its own features extractor (METRA: one CNN per Q).

    :param extra_extractors: the extractors of the 2nd, 3rd, ... Q (the first uses
        ``features_extractor``).
    Other parameters are those of SB3's ``ContinuousCritic``.
    """

    def __init__(self, *args: Any, extra_extractors: list[BaseFeaturesExtractor], **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        if len(extra_extractors) != self.n_critics - 1:
            raise ValueError(f"{self.n_critics} critics need {self.n_critics - 1} extra extractors")
        self.extra_extractors = nn.ModuleList(extra_extractors)

    def forward(self, obs: th.Tensor, actions: th.Tensor) -> tuple[th.Tensor, ...]:
        extractors = [self.features_extractor, *self.extra_extractors]
        return tuple(
            q_net(th.cat([self.extract_features(obs, extractor), actions], dim=1))
            for q_net, extractor in zip(self.q_networks, extractors)
        )

    def q1_forward(self, obs: th.Tensor, actions: th.Tensor) -> th.Tensor:
        with th.no_grad():
            return self.q_networks[0](th.cat([self.extract_features(obs, self.features_extractor), actions], dim=1))


class MetraMultiInputPolicy(MetraPolicy):
    """METRA's pixel networks for FoGWrapper's ``{"pixels", "skill"}`` observations.

    Every network has its own encoder, as in METRA: the actor, each of the twin Qs (and their
    targets) get a separate :class:`sb3_fog.networks.MetraCNN` (4 conv layers, 48-96-192-384
    channels) whose 1536 features are concatenated with the skill. phi has its own in
    :class:`sb3_fog.phi.MetraPhi`. Parameters are :class:`MetraPolicy`'s.
    """

    def __init__(
        self,
        observation_space: spaces.Dict,
        action_space: spaces.Box,
        lr_schedule: Schedule,
        net_arch: list[int] | dict[str, list[int]] | None = None,
        activation_fn: type[nn.Module] = nn.ReLU,
        actor_activation_fn: type[nn.Module] = nn.Tanh,
        features_extractor_class: type[BaseFeaturesExtractor] = PixelSkillExtractor,
        **kwargs: Any,
    ) -> None:
        kwargs["share_features_extractor"] = False
        super().__init__(
            observation_space,
            action_space,
            lr_schedule,
            net_arch=net_arch,
            activation_fn=activation_fn,
            actor_activation_fn=actor_activation_fn,
            features_extractor_class=features_extractor_class,
            **kwargs,
        )

    def make_critic(self, features_extractor: BaseFeaturesExtractor | None = None) -> SeparateEncoderCritic:
        critic_kwargs = self._update_features_extractor(self.critic_kwargs, features_extractor)
        extra = [self.make_features_extractor() for _ in range(critic_kwargs["n_critics"] - 1)]
        critic = SeparateEncoderCritic(extra_extractors=extra, **critic_kwargs)
        if self.bf16_matmuls:
            use_bf16_q_networks(critic)
        return critic.to(self.device)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.pop("share_features_extractor", None)
        return data


MultiInputPolicy = MetraMultiInputPolicy


class MetraCnnPolicy(MetraMultiInputPolicy):
    """METRA's pixel networks for plain frame observations (no skill): FR-SAC's ``"CnnPolicy"``.

    As :class:`MetraMultiInputPolicy`, each network (the actor, each Q and its target) has its own
    :class:`sb3_fog.networks.MetraCNN`, through :class:`sb3_fog.networks.PixelExtractor`: the FoG
    paper's FR-SAC is the FoG code with one skill, so METRA's CNN, not SB3's NatureCNN.
    Parameters are :class:`MetraPolicy`'s.
    """

    def __init__(
        self,
        observation_space: spaces.Box,
        action_space: spaces.Box,
        lr_schedule: Schedule,
        features_extractor_class: type[BaseFeaturesExtractor] = PixelExtractor,
        **kwargs: Any,
    ) -> None:
        super().__init__(observation_space, action_space, lr_schedule,  # type: ignore[arg-type]
                         features_extractor_class=features_extractor_class, **kwargs)
