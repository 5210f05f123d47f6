"""CLIP scores on frames with open_clip (the paper uses ViT-L-14 with OpenAI's weights)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from torch.nn import functional as F

from sb3_fog.extras import require
from sb3_fog.scores.clip_weights import unknown_tag_problem, weights_help, weights_source
from sb3_fog.scores.image_text import ImageTextScore, Intention

PRECISIONS = ("fp32", "bf16", "fp16")


class CLIPWeightsError(RuntimeError):
    """The CLIP weights could not be loaded; the message says how to provide them."""


def load_clip(
    model_name: str = "ViT-L-14",
    pretrained: str | None = "openai",
    device: str | th.device = "cpu",
    precision: str = "fp32",
    cache_dir: str | None = None,
) -> tuple[th.nn.Module, Any]:
    """Load an open_clip model and its tokenizer, or raise :class:`CLIPWeightsError` saying how to get them.

    :param model_name: an open_clip model name (``"ViT-L-14"``, ``"ViT-B-32"``) or
        ``"local-dir:/path"`` for a folder with ``open_clip_config.json`` and weights.
    :param pretrained: a pretrained tag (``"openai"``), a checkpoint file path, or ``None`` for random
        weights (tests and timing only).
    :param device: torch device.
    :param precision: ``"fp32"``, ``"bf16"`` or ``"fp16"``.
    :param cache_dir: where open_clip keeps downloaded weights.
    """
    open_clip = require("open_clip", "CLIP scores")

    if precision not in PRECISIONS:
        raise ValueError(f"precision must be one of {PRECISIONS}, got {precision!r}")
    source = weights_source(model_name, pretrained)
    if source == "file" and not Path(str(pretrained)).is_file():
        raise CLIPWeightsError(weights_help(model_name, pretrained, FileNotFoundError(f"no file {pretrained}")))
    if source == "tag" and unknown_tag_problem(model_name, str(pretrained)) is not None:
        raise CLIPWeightsError(weights_help(model_name, pretrained))  # before open_clip would try the network
    try:
        model = open_clip.create_model(
            model_name,
            pretrained=None if model_name.startswith("local-dir:") else pretrained,
            precision=precision,
            device=device,
            cache_dir=cache_dir,
        )
        tokenizer = open_clip.get_tokenizer(model_name, cache_dir=cache_dir)
    except Exception as error:  # network, missing file, bad checkpoint: all need the same advice
        raise CLIPWeightsError(weights_help(model_name, pretrained, error)) from error
    model.eval()
    return model, tokenizer


class CLIPScore(ImageTextScore):
    """The paper's CLIP score on frames (eqs. fs, softmax, multi_fs) with open_clip.

    Frames are resized (shorter side to the model's image size, bicubic with antialiasing, centre
    crop) and normalised with the model's own mean and std, on the score's device, in batches of
    ``batch_size``. Text embeddings are computed once. Combine with ``score_every=N`` in
    :class:`sb3_fog.FoGWrapper` to score every N-th frame (paper ablation N = 1, 10, 20), and with
    :class:`sb3_fog.wrappers.VecStateScoring` to batch the frames of a vectorised env.

    Example (the paper's Cheetah "no flip" score; needs the weights, see :func:`load_clip`)::

        score = CLIPScore(("The simulated two-leg robot stands normally",
                           "The simulated two-leg robot flips over"),
                          model_name="ViT-L-14", pretrained="openai", device="cuda", precision="bf16")

    :param intentions: one (desirable, undesirable) pair or a list of pairs (AND).
    :param model_name: open_clip model name, or ``"local-dir:/path"``.
    :param pretrained: pretrained tag or checkpoint file; ``None`` for random weights.
    :param mode: ``"binary"`` or ``"softmax"``.
    :param alpha: the binary score of an undesirable frame.
    :param temperature: softmax temperature (paper: 1).
    :param device: where the model runs.
    :param precision: ``"fp32"``, ``"bf16"`` or ``"fp16"``.
    :param batch_size: frames per forward pass.
    :param cache_dir: open_clip's download cache.
    :param model: an already loaded open_clip model (skips loading; give ``tokenizer`` too).
    :param tokenizer: its tokenizer.
    """

    def __init__(
        self,
        intentions: Intention | tuple[str, str] | Sequence[Intention | tuple[str, str]],
        model_name: str = "ViT-L-14",
        pretrained: str | None = "openai",
        mode: str = "binary",
        alpha: float = 0.0,
        temperature: float = 1.0,
        device: str | th.device = "cpu",
        precision: str = "fp32",
        batch_size: int = 64,
        cache_dir: str | None = None,
        model: th.nn.Module | None = None,
        tokenizer: Any = None,
    ) -> None:
        super().__init__(intentions, mode=mode, alpha=alpha, temperature=temperature, batch_size=batch_size)
        if (model is None) != (tokenizer is None):
            raise ValueError("pass both model and tokenizer, or neither")
        if model is None:
            model, tokenizer = load_clip(model_name, pretrained, device, precision, cache_dir)
        self.model = model.eval()
        self.tokenizer = tokenizer
        self.device = th.device(device)
        # open_clip's "bf16"/"fp16" cast the matmul weights and keep embeddings and norms in fp32:
        # feed the images in the dtype of the image tower's largest weight.
        tower = getattr(model, "visual", model)
        self.dtype = max(tower.parameters(), key=lambda parameter: parameter.numel()).dtype
        open_clip = require("open_clip", "CLIP scores")

        config = open_clip.get_model_preprocess_cfg(model)
        size = config.get("size", 224)
        self.image_size = (size, size) if isinstance(size, int) else tuple(size)
        self.mean = th.tensor(config.get("mean", open_clip.OPENAI_DATASET_MEAN), device=self.device).view(1, 3, 1, 1)
        self.std = th.tensor(config.get("std", open_clip.OPENAI_DATASET_STD), device=self.device).view(1, 3, 1, 1)

    def preprocess(self, frames: np.ndarray) -> th.Tensor:
        """uint8 ``(B, H, W, 3)`` -> the model's normalised ``(B, 3, size, size)`` input."""
        images = th.as_tensor(np.ascontiguousarray(frames), device=self.device).permute(0, 3, 1, 2).float() / 255.0
        height, width = images.shape[-2:]
        scale = max(self.image_size[0] / height, self.image_size[1] / width)
        resized = (max(self.image_size[0], round(height * scale)), max(self.image_size[1], round(width * scale)))
        images = F.interpolate(images, size=resized, mode="bicubic", antialias=True, align_corners=False)
        top, left = (resized[0] - self.image_size[0]) // 2, (resized[1] - self.image_size[1]) // 2
        images = images[..., top : top + self.image_size[0], left : left + self.image_size[1]].clamp(0.0, 1.0)
        return ((images - self.mean) / self.std).to(self.dtype)

    def embed_images(self, frames: np.ndarray) -> th.Tensor:
        return self.model.encode_image(self.preprocess(frames))

    @th.no_grad()
    def embed_texts(self, texts: list[str]) -> th.Tensor:
        return self.model.encode_text(self.tokenizer(texts).to(self.device))
