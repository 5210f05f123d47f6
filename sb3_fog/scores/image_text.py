"""Scores from an image-text model: the paper's pixel-based f(s) (eqs. fs, softmax, multi_fs).

An *intention* is a pair of texts: what the agent should look like and what it should not. For an
image embedding ``E_s`` and text embeddings ``E_t1`` (desirable) and ``E_t2`` (undesirable):

* binary (eq. fs): ``f(s) = 1 if cos(E_s, E_t1) > cos(E_s, E_t2) else alpha``;
* softmax (eq. softmax): ``f(s) = exp(c1) / (exp(c1) + exp(c2))`` with ``c_i = cos(E_s, E_ti) / T``
  (the paper uses ``T = 1``);
* several intentions (eq. multi_fs): binary is 1 only when every intention holds, else ``alpha``;
  softmax multiplies the intentions' probabilities (an AND of independent events).

:class:`ImageTextScore` holds that math; a model plugs in by implementing ``embed_images`` and
``embed_texts``. :class:`sb3_fog.scores.CLIPScore` is the open_clip implementation.
"""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import torch as th

from sb3_fog.scores.base import Score

MODES = ("binary", "softmax")


class Intention(NamedTuple):
    """A desirable and an undesirable description, e.g. ("agent stands normally", "agent flips over")."""

    desirable: str
    undesirable: str


def as_intentions(intentions: Intention | tuple[str, str] | Sequence[Intention | tuple[str, str]]) -> list[Intention]:
    """Accept one (desirable, undesirable) pair or a list of them."""
    if isinstance(intentions, tuple) and len(intentions) == 2 and all(isinstance(t, str) for t in intentions):
        intentions = [intentions]  # type: ignore[list-item]
    result = []
    for pair in intentions:  # type: ignore[union-attr]
        if not (isinstance(pair, (tuple, list)) and len(pair) == 2 and all(isinstance(t, str) and t.strip() for t in pair)):
            raise ValueError(f"an intention is a (desirable, undesirable) pair of non-empty texts, got {pair!r}")
        result.append(Intention(*pair))
    if not result:
        raise ValueError("give at least one (desirable, undesirable) intention")
    return result


def scores_from_similarities(
    similarities: th.Tensor, mode: str = "binary", alpha: float = 0.0, temperature: float = 1.0
) -> th.Tensor:
    """Turn cosine similarities of shape ``(B, n_intentions, 2)`` (desirable, undesirable) into scores."""
    if mode == "binary":
        holds = (similarities[..., 0] > similarities[..., 1]).all(dim=-1)
        return th.where(holds, th.ones_like(holds, dtype=th.float32), th.full_like(holds, alpha, dtype=th.float32))
    if mode == "softmax":
        probabilities = th.softmax(similarities.float() / temperature, dim=-1)[..., 0]
        return probabilities.prod(dim=-1)
    raise ValueError(f"mode must be one of {MODES}, got {mode!r}")


def check_mode_arguments(mode: str, alpha: float, temperature: float) -> None:
    """Raise ``ValueError`` for arguments :func:`scores_from_similarities` cannot take."""
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    if not 0.0 <= alpha <= 1.0:
        raise ValueError(f"alpha must be in [0, 1], got {alpha}")
    if not temperature > 0:
        raise ValueError(f"temperature must be > 0, got {temperature}")


def latest_frame(states: np.ndarray) -> np.ndarray:
    """The most recent RGB frame of each state: ``(B, H, W, 3k)`` stacked frames -> ``(B, H, W, 3)``."""
    states = np.asarray(states)
    if states.ndim != 4 or states.shape[-1] % 3 != 0:
        raise ValueError(f"image scores take frames of shape (B, H, W, 3k) (channels last), got {states.shape}")
    return states[..., -3:]


class ImageTextScore(Score):
    """Scores frames against intentions with any image-text embedding model.

    Subclasses implement :meth:`embed_images` (RGB uint8 frames ``(B, H, W, 3)`` -> ``(B, E)``) and
    :meth:`embed_texts` (``n`` texts -> ``(n, E)``). Text embeddings are computed once, at the first
    call. States may hold stacked frames (``3k`` channels): the latest frame is scored.

    :param intentions: one (desirable, undesirable) pair or a list of pairs (AND).
    :param mode: ``"binary"`` (eq. fs / multi_fs) or ``"softmax"`` (eq. softmax).
    :param alpha: the binary score of an undesirable frame.
    :param temperature: divides the cosines before the softmax (paper: 1).
    :param batch_size: frames embedded per forward pass.
    :param name: shown in errors and logs.
    """

    def __init__(
        self,
        intentions: Intention | tuple[str, str] | Sequence[Intention | tuple[str, str]],
        mode: str = "binary",
        alpha: float = 0.0,
        temperature: float = 1.0,
        batch_size: int = 64,
        name: str | None = None,
    ) -> None:
        check_mode_arguments(mode, alpha, temperature)
        if batch_size < 1:
            raise ValueError(f"batch_size must be >= 1, got {batch_size}")
        self.intentions = as_intentions(intentions)
        self.mode = mode
        self.alpha = float(alpha)
        self.temperature = float(temperature)
        self.batch_size = int(batch_size)
        self.name = name or " AND ".join(f"{i.desirable!r} over {i.undesirable!r}" for i in self.intentions)
        self._text_embeddings: th.Tensor | None = None

    @abstractmethod
    def embed_images(self, frames: np.ndarray) -> th.Tensor:
        """Embed RGB uint8 frames ``(B, H, W, 3)``; returns ``(B, E)``."""

    @abstractmethod
    def embed_texts(self, texts: list[str]) -> th.Tensor:
        """Embed texts; returns ``(n, E)``."""

    @property
    def text_embeddings(self) -> th.Tensor:
        """Unit text embeddings, shape ``(n_intentions, 2, E)`` (desirable, undesirable); computed once."""
        if self._text_embeddings is None:
            texts = [text for intention in self.intentions for text in intention]
            embeddings = self.embed_texts(texts).float()
            embeddings = embeddings / embeddings.norm(dim=-1, keepdim=True)
            self._text_embeddings = embeddings.reshape(len(self.intentions), 2, -1)
        return self._text_embeddings

    @th.no_grad()
    def similarities(self, frames: np.ndarray) -> th.Tensor:
        """Cosines of each frame with each text, shape ``(B, n_intentions, 2)``."""
        frames = latest_frame(frames)
        texts = self.text_embeddings
        chunks = []
        for start in range(0, len(frames), self.batch_size):
            images = self.embed_images(frames[start : start + self.batch_size]).float()
            images = images / images.norm(dim=-1, keepdim=True)
            chunks.append(th.einsum("be,nte->bnt", images, texts.to(images.device)))
        return th.cat(chunks).cpu()

    def score_batch(self, states: np.ndarray) -> np.ndarray:
        return scores_from_similarities(self.similarities(states), self.mode, self.alpha, self.temperature).numpy()
