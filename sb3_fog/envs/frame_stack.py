"""FrameStack: the last few camera frames, stacked along channels, as the pixel envs observe them."""

from __future__ import annotations

import numpy as np


class FrameStack:
    """The last ``n_frames`` frames, oldest first, concatenated along the channel axis.

    Example::

        >>> stack = FrameStack(n_frames=3, height=2, width=2)
        >>> first = stack.reset(np.zeros((2, 2, 3), np.uint8))
        >>> stacked = stack.push(np.full((2, 2, 3), 7, np.uint8))
        >>> stacked.shape, stacked[0, 0].tolist()
        ((2, 2, 9), [0, 0, 0, 0, 0, 0, 7, 7, 7])

    :param n_frames: how many frames to keep.
    :param height: frame height.
    :param width: frame width.
    :param channels: channels per frame.
    """

    def __init__(self, n_frames: int, height: int, width: int, channels: int = 3) -> None:
        if n_frames < 1:
            raise ValueError(f"n_frames must be >= 1, got {n_frames}")
        self.channels = channels
        self._frames = np.zeros((height, width, channels * n_frames), dtype=np.uint8)

    @property
    def shape(self) -> tuple[int, int, int]:
        """The shape of the stacked observation."""
        return self._frames.shape  # type: ignore[return-value]

    def reset(self, frame: np.ndarray) -> np.ndarray:
        """Fill the stack with ``frame``; returns a copy of the stack."""
        self._frames[:] = np.tile(frame, (1, 1, self._frames.shape[-1] // self.channels))
        return self._frames.copy()

    def push(self, frame: np.ndarray) -> np.ndarray:
        """Drop the oldest frame and append ``frame``; returns a copy of the stack."""
        self._frames[..., : -self.channels] = self._frames[..., self.channels :]
        self._frames[..., -self.channels :] = frame
        return self._frames.copy()


__all__ = ["FrameStack"]
