"""A cheap 2-D point-navigation environment for fast tests and demos."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from sb3_fog.envs.pixel.floors import RGB


def _floor_image(size: int, floor: tuple[RGB, RGB]) -> np.ndarray:
    """A ``size x size x 3`` float image in [0, 255]: the top half (north of y = 0) ``floor[0]``, the rest ``floor[1]``."""
    try:
        colours = np.asarray(floor, dtype=np.float32)
    except (TypeError, ValueError):
        colours = np.zeros(0)
    if colours.shape != (2, 3) or not ((colours >= 0) & (colours <= 1)).all():
        raise ValueError(f"floor must be two RGB colours in [0, 1] (north, south), got {floor!r}")
    # row r's centre lies at y = extent * (1 - 2 (r + 0.5) / size): north for the first size / 2 rows
    north = (np.arange(size) + 0.5 < size / 2)[:, None, None]
    return np.broadcast_to(np.where(north, colours[0], colours[1]), (size, size, 3)) * np.float32(255.0)


class PointNavEnv(gym.Env):
    """A point on an open plane: the observation is its position ``[x, y]``.

    An action ``a`` in ``[-1, 1]^2`` moves the point by ``max_step * a``; the start is the origin plus
    uniform noise of ``start_noise``. There is no task reward (0) and no termination: the registered id
    ``sb3_fog/PointNav-v0`` ends episodes after 50 steps. METRA's temporal-distance constraint lets
    phi move by at most ~1 per step, so with ``max_step = 1`` a skill can reach about 50 cells of
    1x1 in one episode: coverage differences between methods show after a few minutes of CPU.

    Example::

        >>> env = PointNavEnv()
        >>> obs, _ = env.reset(seed=0)
        >>> obs, reward, terminated, truncated, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
        >>> float(round(info["x_position"] - obs[0], 6)), reward
        (0.0, 0.0)

    :param max_step: the largest move per step along each axis.
    :param start_noise: half-width of the uniform noise of the start position.
    :param bound: walls: the position is clipped to ``[-bound, bound]`` on each axis after every
        move (``None``: an open plane).
    """

    metadata = {"render_modes": []}

    def __init__(self, max_step: float = 1.0, start_noise: float = 0.1, bound: float | None = None) -> None:
        if max_step <= 0:
            raise ValueError(f"max_step must be > 0, got {max_step}")
        if bound is not None and not bound > start_noise:
            raise ValueError(f"bound must be larger than start_noise ({start_noise}), got {bound}")
        self.max_step = float(max_step)
        self.start_noise = float(start_noise)
        self.bound = None if bound is None else float(bound)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(2,), dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self._position = np.zeros(2, dtype=np.float32)

    def _info(self) -> dict[str, Any]:
        return {"x_position": float(self._position[0]), "y_position": float(self._position[1])}

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        noise = self.np_random.uniform(-self.start_noise, self.start_noise, size=2)
        self._position = noise.astype(np.float32)
        return self._position.copy(), self._info()

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        action = np.clip(np.asarray(action, dtype=np.float32), -1.0, 1.0)
        if action.shape != (2,):
            raise ValueError(f"PointNavEnv takes actions of shape (2,), got {action.shape}")
        self._position = (self._position + self.max_step * action).astype(np.float32)
        if self.bound is not None:
            self._position = np.clip(self._position, -self.bound, self.bound).astype(np.float32)
        return self._position.copy(), 0.0, False, False, self._info()


class PixelPointNavEnv(PointNavEnv):
    """:class:`PointNavEnv` seen from above: the observation is a ``size x size`` RGB frame.

    The frame shows the square ``[-extent, extent]^2`` of the plane, the point drawn as a Gaussian
    blob (sigma of one pixel, white on black) at its continuous position, so that every move changes
    the frame, even by less than a pixel; outside the square the blob is cut off at the edge (the
    point's position is kept exactly). ``info["true_state"]`` is the position ``[x, y]``, which the
    metrics read. A cheap pixel env: no MuJoCo, no rendering backend; for tests and CPU-sized checks
    that phi learns from frames. Registered as
    ``sb3_fog/PixelPointNav-v0`` (50 steps per episode).

    Example::

        >>> env = PixelPointNavEnv(size=16)
        >>> frame, info = env.reset(seed=0)
        >>> frame.shape, frame.dtype.name, info["true_state"].shape
        ((16, 16, 3), 'uint8', (2,))

    With ``floor=(north, south)`` the plane is coloured, as the pixel MuJoCo envs' floors are: every
    pixel whose centre lies north of ``y = 0`` shows the ``north`` colour, the others ``south``, and
    the white blob is blended over it (``floor * (1 - w) + white * w``). The colour around the point
    then says which half it is in, for a score that reads only the frame
    (:func:`sb3_fog.scores.pixel_point_north_floor`). With ``walls=True`` the point cannot leave the
    square the frame shows (its centre stays within the outermost pixel centres), so that every state
    is seen: a skill past the frame's edge would see a frame that no longer changes, and neither phi
    nor a frame score could tell where it is. Registered with both as ``sb3_fog/PixelPointFloor-v0``
    (teal north, orange south, walls).

    :param size: the frame's height and width in pixels.
    :param extent: half the side of the square the frame shows (a skill moves at most 50 per episode).
    :param blob_sigma: the blob's standard deviation in pixels.
    :param floor: ``None`` (black) or the RGB colours (in [0, 1]) of the north and the south half.
    :param walls: keep the point inside the square the frame shows.
    Other parameters are :class:`PointNavEnv`'s.
    """

    def __init__(
        self,
        size: int = 32,
        extent: float = 25.0,
        blob_sigma: float = 1.0,
        max_step: float = 1.0,
        start_noise: float = 0.1,
        floor: tuple[RGB, RGB] | None = None,
        walls: bool = False,
    ) -> None:
        if size < 8 or extent <= 0 or blob_sigma <= 0:
            raise ValueError(f"need size >= 8, extent > 0 and blob_sigma > 0; got {size}, {extent}, {blob_sigma}")
        # the outermost pixel centres lie half a pixel inside the frame's edge
        bound = float(extent) * (1.0 - 1.0 / int(size)) if walls else None
        super().__init__(max_step=max_step, start_noise=start_noise, bound=bound)
        self.size, self.extent, self.blob_sigma = int(size), float(extent), float(blob_sigma)
        self.observation_space = spaces.Box(0, 255, shape=(self.size, self.size, 3), dtype=np.uint8)
        self._pixel_centres = np.arange(self.size, dtype=np.float32) + 0.5
        self.floor = None if floor is None else _floor_image(self.size, floor)

    def frame(self) -> np.ndarray:
        """The current frame: row 0 is the top (largest y)."""
        scale = self.size / (2 * self.extent)
        column = (self._position[0] + self.extent) * scale
        row = (self.extent - self._position[1]) * scale
        across = np.exp(-0.5 * ((self._pixel_centres - column) / self.blob_sigma) ** 2)
        down = np.exp(-0.5 * ((self._pixel_centres - row) / self.blob_sigma) ** 2)
        blob = np.outer(down, across)
        if self.floor is None:
            gray = np.round(255.0 * blob).astype(np.uint8)
            return np.repeat(gray[:, :, None], 3, axis=2)
        blob = blob[:, :, None]
        return np.round(self.floor * (1.0 - blob) + 255.0 * blob).astype(np.uint8)

    def _info(self) -> dict[str, Any]:
        return {**super()._info(), "true_state": self._position.copy()}

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        _, info = super().reset(seed=seed, options=options)
        return self.frame(), info

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        _, reward, terminated, truncated, info = super().step(action)
        return self.frame(), reward, terminated, truncated, info
