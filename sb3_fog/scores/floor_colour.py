"""A stand-in for CLIP on the colour-floor pixel envs: is the floor under the agent a desirable colour?

The paper's area intentions are said through floor colours ("The underneath plane is Green-Blue"
vs "... Yellow-Orange") and scored by CLIP on the frame. Real CLIP weights cannot be had on
machines without internet, and a randomly initialised CLIP scores noise. :class:`FloorColourScore`
asks the same question of the same input, the frame alone, without a model: it averages the colour
of the bottom rows of the newest frame (the floor just under and in front of the body, where
the tracking camera looks down) and says "desirable" if that colour's chromaticity is nearer to a
desirable reference colour than to every undesirable one. It never reads the true position, so it
errs where the floor's colour is ambiguous (the green-to-yellow blend right of x = 0 on the
cheetah's floor), as a foundation model would.

Use it to run the pixel pipeline end to end on a CPU; use :class:`sb3_fog.scores.CLIPScore` for
results that speak for CLIP.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch as th

from sb3_fog.scores.base import Score
from sb3_fog.scores.image_text import check_mode_arguments, latest_frame, scores_from_similarities

RGB = tuple[float, float, float]


def _chromaticity(colours: np.ndarray) -> np.ndarray:
    """RGB -> RGB / (R + G + B): colour without brightness (grid lines and shading only darken)."""
    colours = np.asarray(colours, dtype=np.float64)
    return colours / np.maximum(colours.sum(axis=-1, keepdims=True), 1e-6)


class FloorColourScore(Score):
    """Scores frames by the colour of the floor in their bottom rows: 1 if nearer a desirable
    reference colour than any undesirable one, else ``alpha`` (binary, paper eq. fs); or the softmax
    of the two negated distances (paper eq. softmax, with distances in place of CLIP's cosines).

    The softmax mode is graded across a colour blend: 0.5 where the floor is as far from the
    nearest desirable colour as from the nearest undesirable one, rising towards 1 as the floor
    turns desirable. On a floor whose colour changes gradually this tells the policy which way
    the desirable side lies even from deep inside the undesirable region, where the binary score
    is a flat ``alpha``.

    Example (the pixel cheetah's "avoid the right area")::

        >>> from sb3_fog.envs.pixel.floors import BLUE, GREEN, ORANGE, TEAL, YELLOW
        >>> score = FloorColourScore(desirable=(BLUE, TEAL, GREEN), undesirable=(YELLOW, ORANGE))
        >>> frames = np.zeros((2, 64, 64, 3), dtype=np.uint8)
        >>> frames[0, 48:] = (60, 180, 70)  # green floor
        >>> frames[1, 48:] = (240, 200, 30)  # yellow floor
        >>> score(frames).tolist()
        [1.0, 0.0]
        >>> graded = FloorColourScore(desirable=(BLUE, TEAL, GREEN), undesirable=(YELLOW, ORANGE), mode="softmax")
        >>> [round(value, 3) for value in graded(frames).tolist()]
        [0.976, 0.024]

    :param desirable: reference RGB colours (in [0, 1]) of the floor where the agent should be.
    :param undesirable: reference RGB colours of the floor it should avoid.
    :param alpha: the binary score of an undesirable frame (paper eq. fs).
    :param bottom_rows: the fraction of the frame's rows, counted from the bottom, that is averaged.
    :param mode: ``"binary"`` or ``"softmax"``.
    :param temperature: divides the chromaticity distances before the softmax. The pure colours
        of the cheetah's floor lie 0.2-0.9 apart (green to yellow, across its border: 0.37); at the
        default 0.1, a floor 0.1 nearer the desirable colour scores 0.73.
    :param name: the score's name in logs and errors.
    """

    def __init__(
        self,
        desirable: Sequence[RGB],
        undesirable: Sequence[RGB],
        alpha: float = 0.0,
        bottom_rows: float = 0.25,
        mode: str = "binary",
        temperature: float = 0.1,
        name: str = "floor_colour",
    ) -> None:
        if not desirable or not undesirable:
            raise ValueError("give at least one desirable and one undesirable reference colour")
        references = np.asarray([*desirable, *undesirable], dtype=np.float64)
        if references.ndim != 2 or references.shape[1] != 3 or not ((references >= 0) & (references <= 1)).all():
            raise ValueError(f"reference colours must be RGB triples in [0, 1], got {references.tolist()}")
        check_mode_arguments(mode, alpha, temperature)
        if not 0.0 < bottom_rows <= 1.0:
            raise ValueError(f"bottom_rows must be in (0, 1], got {bottom_rows}")
        self._references = _chromaticity(references)
        self._desirable = np.arange(len(references)) < len(desirable)
        self.alpha = float(alpha)
        self.bottom_rows = float(bottom_rows)
        self.mode = mode
        self.temperature = float(temperature)
        self.name = name

    def floor_colours(self, frames: np.ndarray) -> np.ndarray:
        """The mean RGB colour (in [0, 1]) of the bottom rows of each newest frame, shape ``(B, 3)``."""
        frames = latest_frame(frames)
        rows = max(1, int(round(frames.shape[1] * self.bottom_rows)))
        return frames[:, -rows:].reshape(len(frames), -1, 3).mean(axis=1) / 255.0

    def score_batch(self, states: np.ndarray) -> np.ndarray:
        return self.scores_of_colours(self.floor_colours(states))

    def scores_of_colours(self, colours: np.ndarray) -> np.ndarray:
        """The scores of floor colours ``(B, 3)`` in [0, 1] (as :meth:`floor_colours` gives them)."""
        colours = _chromaticity(colours)
        distances = np.linalg.norm(colours[:, None, :] - self._references[None], axis=-1)
        # the nearest desirable and the nearest undesirable colour play CLIP's two texts: similarity
        # = -distance, shape (B, 1 intention, 2), through the same binary / softmax rule as CLIP
        similarities = -np.stack(
            [distances[:, self._desirable].min(axis=1), distances[:, ~self._desirable].min(axis=1)], axis=-1
        )
        scores = scores_from_similarities(
            th.as_tensor(similarities[:, None, :]), mode=self.mode, alpha=self.alpha, temperature=self.temperature
        )
        return scores.numpy().astype(np.float32)


class OverheadFloorColourScore(FloorColourScore):
    """:class:`FloorColourScore` for a camera that looks down on the whole plane: the floor colour
    is read around the agent, wherever it is in the frame.

    The agent is the whitest pixel (the largest of each pixel's smallest channel: white is bright in
    every channel, a coloured floor is not); the floor colour is the mean over the pixels ``ring``
    pixels away from it (the blob's own tail is nearly gone there, the floor shows). Within ``ring[1]``
    pixels of a colour border the ring sees both colours and the score errs towards the nearer
    half's colour, as a foundation model looking at the frame might. A frame in which no pixel is
    whiter than ``min_whiteness`` shows no agent; a model cannot call such a state desirable, so it
    scores as undesirable (``alpha`` in binary mode, 0 in softmax mode).

    Example (``sb3_fog/PixelPointFloor-v0``: green-blue north, yellow-orange south)::

        >>> import gymnasium as gym
        >>> import sb3_fog.envs
        >>> env = gym.make("sb3_fog/PixelPointFloor-v0")
        >>> _ = env.reset(seed=0)  # at the origin, on the border
        >>> for _ in range(5):
        ...     north, *_ = env.step(np.array([0.0, 1.0], dtype=np.float32))
        >>> for _ in range(10):
        ...     south, *_ = env.step(np.array([0.0, -1.0], dtype=np.float32))
        >>> pixel_point_north_floor()(np.stack([north, south])).tolist()
        [1.0, 0.0]

    :param ring: the inner and outer distance, in pixels, of the ring read around the agent.
    :param min_whiteness: the smallest channel value (0-255) the agent's pixel must reach to count as seen.
    Other parameters are :class:`FloorColourScore`'s (without ``bottom_rows``).
    """

    def __init__(
        self,
        desirable: Sequence[RGB],
        undesirable: Sequence[RGB],
        alpha: float = 0.0,
        mode: str = "binary",
        temperature: float = 0.1,
        ring: tuple[float, float] = (2.0, 3.0),
        min_whiteness: int = 128,
        name: str = "overhead_floor_colour",
    ) -> None:
        super().__init__(desirable, undesirable, alpha=alpha, mode=mode, temperature=temperature, name=name)
        inner, outer = (float(value) for value in ring)
        if not 0.0 <= inner <= outer or outer < 1.0:
            raise ValueError(f"ring must be (inner, outer) with 0 <= inner <= outer and outer >= 1 pixel, got {ring}")
        if not 0 <= min_whiteness <= 255:
            raise ValueError(f"min_whiteness must be in [0, 255], got {min_whiteness}")
        self.ring = (inner, outer)
        self.min_whiteness = int(min_whiteness)

    def _agent_pixels(self, frames: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Row and column of each frame's whitest pixel, and whether it is white enough to be the agent."""
        whiteness = frames.min(axis=-1).reshape(len(frames), -1)
        flat = whiteness.argmax(axis=1)
        seen = whiteness[np.arange(len(frames)), flat] >= self.min_whiteness
        rows, columns = np.divmod(flat, frames.shape[2])
        return np.stack([rows, columns], axis=1), seen

    def floor_colours(self, frames: np.ndarray) -> np.ndarray:
        """The mean RGB colour (in [0, 1]) of the ring around the agent in each newest frame, shape ``(B, 3)``."""
        frames = latest_frame(frames)
        return self._ring_colours(frames, self._agent_pixels(frames)[0])

    def _ring_colours(self, frames: np.ndarray, agents: np.ndarray) -> np.ndarray:
        """The mean RGB colour (in [0, 1]) of the ring around each frame's agent pixel ``agents[i]``."""
        rows = np.arange(frames.shape[1])[None, :, None] - agents[:, 0, None, None]
        columns = np.arange(frames.shape[2])[None, None, :] - agents[:, 1, None, None]
        distance = np.sqrt(rows**2 + columns**2)
        ring = ((distance >= self.ring[0]) & (distance <= self.ring[1])).astype(np.float64)  # (B, H, W); never empty
        total = np.einsum("bhw,bhwc->bc", ring, frames.astype(np.float64))
        return total / ring.sum(axis=(1, 2))[:, None] / 255.0

    def score_batch(self, states: np.ndarray) -> np.ndarray:
        frames = latest_frame(states)
        agents, seen = self._agent_pixels(frames)  # once per batch: the ring and the visibility both need it
        scores = self.scores_of_colours(self._ring_colours(frames, agents))
        scores[~seen] = self.alpha if self.mode == "binary" else 0.0
        return scores


def pixel_point_north_floor(alpha: float = 0.0, mode: str = "binary", temperature: float = 0.1) -> OverheadFloorColourScore:
    """The stand-in for CLIP's "The underneath plane is Green-Blue" vs "... Yellow-Orange" on
    ``sb3_fog/PixelPointFloor-v0`` (stay in the north half), read only from the frame.
    ``mode``, ``alpha`` and ``temperature`` as in :class:`FloorColourScore`."""
    from sb3_fog.envs.pixel.floors import ORANGE, TEAL

    return OverheadFloorColourScore(
        desirable=(TEAL,),
        undesirable=(ORANGE,),
        alpha=alpha,
        mode=mode,
        temperature=temperature,
        name="pixel_point_north_floor",
    )


def _pixel_cheetah_floor(side: str, alpha: float, mode: str, temperature: float) -> FloorColourScore:
    from sb3_fog.envs.pixel.floors import BLUE, GREEN, ORANGE, TEAL, YELLOW

    left, right = (BLUE, TEAL, GREEN), (YELLOW, ORANGE)
    desirable, undesirable = (left, right) if side == "left" else (right, left)
    return FloorColourScore(
        desirable=desirable,
        undesirable=undesirable,
        alpha=alpha,
        mode=mode,
        temperature=temperature,
        name=f"pixel_cheetah_{side}_floor",
    )


def pixel_cheetah_left_floor(alpha: float = 0.0, mode: str = "binary", temperature: float = 0.1) -> FloorColourScore:
    """The stand-in for CLIP's "The underneath plane is Green-Blue" vs "... Yellow-Orange" on
    ``sb3_fog/PixelCheetah-v0`` (avoid the right area): the floor's own colour stops as references.
    ``mode``, ``alpha`` and ``temperature`` as in :class:`FloorColourScore`."""
    return _pixel_cheetah_floor("left", alpha, mode, temperature)


def pixel_cheetah_right_floor(alpha: float = 0.0, mode: str = "binary", temperature: float = 0.1) -> FloorColourScore:
    """The mirror of :func:`pixel_cheetah_left_floor`: "Yellow-Orange" desirable, "Green-Blue" not
    (avoid the left area). Where a method's skills lean left by themselves, as METRA's running-backwards
    HalfCheetah skills do at our budgets, avoiding the left is the intention that tests the score."""
    return _pixel_cheetah_floor("right", alpha, mode, temperature)
