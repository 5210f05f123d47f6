"""METRA's pixel encoder, the feature extractor for ``{"pixels", "skill"}`` observations, and layers of its MLPs."""

from __future__ import annotations

import gymnasium as gym
import torch as th
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

METRA_CNN_CHANNELS = (48, 96, 192, 384)


class _SigmoidTanh(th.autograd.Function):
    """tanh through the logistic function, with tanh's own backward (from the output: 1 - y^2)."""

    @staticmethod
    def forward(ctx: th.autograd.function.FunctionCtx, inputs: th.Tensor) -> th.Tensor:  # type: ignore[override]
        outputs = th.sigmoid(2.0 * inputs).mul_(2.0).sub_(1.0)
        ctx.save_for_backward(outputs)
        return outputs

    @staticmethod
    def backward(ctx: th.autograd.function.FunctionCtx, grad: th.Tensor) -> th.Tensor:  # type: ignore[override]
        (outputs,) = ctx.saved_tensors  # type: ignore[attr-defined]
        return th.ops.aten.tanh_backward(grad, outputs)


class FastTanh(nn.Module):
    """``tanh(x)`` computed as ``2 sigmoid(2x) - 1``: a drop-in for ``nn.Tanh`` where PyTorch's tanh is slow.

    It has tanh's backward and differs from ``th.tanh`` by a few float32 ulps, so results are not
    bit-identical to ``nn.Tanh``'s. Experimental, off by default.

    Example (METRA's actor uses tanh)::

        METRA("MlpPolicy", env, policy_kwargs={"actor_activation_fn": FastTanh})
    """

    def forward(self, inputs: th.Tensor) -> th.Tensor:
        return _SigmoidTanh.apply(inputs)


class AutocastSequential(nn.Sequential):
    """An ``nn.Sequential`` whose layers run under bf16 autocast; its output is float32 again.

    The same children and state-dict keys as the plain ``nn.Sequential`` it replaces, so models with
    and without it load each other's weights.
    """

    def forward(self, inputs: th.Tensor) -> th.Tensor:  # type: ignore[override]
        with th.autocast(device_type=inputs.device.type, dtype=th.bfloat16):
            outputs = super().forward(inputs)
        return outputs.float()


class MetraCNN(nn.Module):
    """METRA's encoder: 4 conv layers (kernel 4, stride 2, no padding, ELU), 48-96-192-384 channels.

    Takes frames channels first ``(B, C, H, W)`` (C = 3 x stacked frames), either ``uint8`` (scaled to
    [0, 1] here) or floats already in [0, 1] (what SB3's ``preprocess_obs`` gives policies), and
    returns the flattened features: 1536 for 64x64 frames (384 channels x 2 x 2).

    Example::

        >>> MetraCNN(in_channels=9)(th.zeros(2, 9, 64, 64, dtype=th.uint8)).shape
        torch.Size([2, 1536])

    :param in_channels: C.
    :param channels: the conv widths.
    :param bf16: run the convolutions under bf16 autocast (features float32 again; same weights and
        state-dict keys as without). For a GPU, or a CPU with bf16 instructions: elsewhere autocast
        works but is slower than float32 (:class:`sb3_fog.METRA` refuses it there).
    """

    def __init__(self, in_channels: int, channels: tuple[int, ...] = METRA_CNN_CHANNELS, bf16: bool = False) -> None:
        super().__init__()
        self.bf16 = bf16
        layers: list[nn.Module] = []
        last = in_channels
        for width in channels:
            layers += [nn.Conv2d(last, width, kernel_size=4, stride=2), nn.ELU()]
            last = width
        self.net = (AutocastSequential if bf16 else nn.Sequential)(*layers, nn.Flatten())

    def forward(self, frames: th.Tensor) -> th.Tensor:
        if frames.dtype == th.uint8:
            frames = frames.float() / 255.0
        return self.net(frames)

    def output_dim(self, frame_shape: tuple[int, ...]) -> int:
        with th.no_grad():
            return int(self(th.zeros(1, *frame_shape, dtype=th.uint8)).shape[1])


class PixelExtractor(BaseFeaturesExtractor):
    """SB3 features extractor for plain pixel observations ``Box(uint8, (C, H, W))``: ``MetraCNN(pixels)``.

    The encoder of :class:`sb3_fog.metra.policies.MetraCnnPolicy` (FR-SAC on pixels: METRA's CNN
    with no skill to append). One per network, as :class:`PixelSkillExtractor`.

    :param observation_space: the frames, channels first (SB3 transposes channels-last images).
    :param channels: the conv widths.
    :param bf16: the CNN under bf16 autocast (:class:`MetraCNN`).
    """

    def __init__(self, observation_space: gym.spaces.Box, channels: tuple[int, ...] = METRA_CNN_CHANNELS, bf16: bool = False) -> None:
        cnn = MetraCNN(observation_space.shape[0], channels, bf16=bf16)
        super().__init__(observation_space, features_dim=cnn.output_dim(observation_space.shape))
        self.cnn = cnn

    def forward(self, observations: th.Tensor) -> th.Tensor:
        return self.cnn(observations)


class PixelSkillExtractor(BaseFeaturesExtractor):
    """SB3 features extractor for FoGWrapper's pixel observations: ``[MetraCNN(pixels), skill]``.

    SB3 builds one per network that has its own encoder (the actor, each Q with
    :class:`sb3_fog.fog.MetraMultiInputPolicy`), so no encoder is shared, as in METRA.

    :param observation_space: ``Dict(pixels=Box(uint8, (C, H, W)), skill=Box(D))``.
    :param channels: the conv widths.
    :param bf16: the CNN under bf16 autocast (:class:`MetraCNN`).
    """

    def __init__(
        self, observation_space: gym.spaces.Dict, channels: tuple[int, ...] = METRA_CNN_CHANNELS, bf16: bool = False
    ) -> None:
        pixels, skill = observation_space["pixels"], observation_space["skill"]
        cnn = MetraCNN(pixels.shape[0], channels, bf16=bf16)
        features = cnn.output_dim(pixels.shape) + int(skill.shape[0])
        super().__init__(observation_space, features_dim=features)
        self.cnn = cnn

    def forward(self, observations: dict[str, th.Tensor]) -> th.Tensor:
        # SB3's preprocess_obs has already scaled the pixels to [0, 1] floats.
        return th.cat([self.cnn(observations["pixels"]), observations["skill"].float()], dim=1)
