"""Colour-gradient floors: the colour under the agent says where it is.

METRA-style pixel envs colour the floor by position so that a 64x64 frame from a camera that follows
the body shows the position. A :class:`Floor` maps ``(x, y)`` to an RGB colour; :meth:`Floor.texture`
samples it into one texture that covers the whole floor plane (with thin grid lines every metre, so
that motion is visible even where the gradient changes slowly). The gradient spans
``[-span, span]`` on each axis and is clamped beyond, out to the plane's edge at ``half_size``; the
plane still collides beyond its edge (MuJoCo planes are infinite for contacts), it is just not drawn.

The default floors follow the FoG paper's prompts: the cheetah's left is green-blue ("desirable")
and its right yellow-orange ("hazardous"); the quadruped's bottom-left quadrant (x < 0, y < 0) is
pink-purple ("hazardous") and the rest green-blue.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

RGB = tuple[float, float, float]

BLUE: RGB = (0.12, 0.30, 0.88)
TEAL: RGB = (0.08, 0.62, 0.66)
GREEN: RGB = (0.25, 0.72, 0.28)
YELLOW: RGB = (0.95, 0.82, 0.12)
ORANGE: RGB = (0.95, 0.42, 0.05)
PINK_PURPLE: RGB = (0.82, 0.26, 0.76)
RED: RGB = (0.85, 0.22, 0.18)


def _check_rgb(name: str, colour: RGB) -> None:
    if len(colour) != 3 or not all(0.0 <= float(c) <= 1.0 for c in colour):
        raise ValueError(f"{name} must be an RGB triple with values in [0, 1], got {colour!r}")


@dataclass(frozen=True, kw_only=True)
class Floor(ABC):
    """A floor plane whose colour is a function of position.

    :param span: the gradient runs over ``[-span, span]`` (metres) on each axis it varies along and is
        clamped beyond; pick it to cover the region skills reach.
    :param half_size: half extents ``(x, y)`` of the drawn plane, in metres.
    :param texels_per_metre: texture resolution.
    :param grid_spacing: distance between grid lines in metres (``None``: no lines).
    :param grid_shade: brightness factor of the grid lines (1: invisible).
    """

    span: float
    half_size: tuple[float, float]
    texels_per_metre: float = 4.0
    grid_spacing: float | None = 1.0
    grid_shade: float = 0.8

    def __post_init__(self) -> None:
        if self.span <= 0:
            raise ValueError(f"span must be > 0, got {self.span}")
        if len(self.half_size) != 2 or min(self.half_size) <= 0:
            raise ValueError(f"half_size must be two positive extents (x, y), got {self.half_size!r}")
        if self.texels_per_metre <= 0:
            raise ValueError(f"texels_per_metre must be > 0, got {self.texels_per_metre}")
        if self.grid_spacing is not None and self.grid_spacing * self.texels_per_metre < 2:
            raise ValueError(
                f"grid_spacing={self.grid_spacing} m is under two texels at {self.texels_per_metre} texels/m: "
                "raise texels_per_metre or the spacing (or pass grid_spacing=None)"
            )
        if not 0.0 <= self.grid_shade <= 1.0:
            raise ValueError(f"grid_shade must be in [0, 1], got {self.grid_shade}")

    @abstractmethod
    def colour_at(self, x: np.ndarray | float, y: np.ndarray | float) -> np.ndarray:
        """The floor colour (without grid lines) at positions ``(x, y)``.

        :param x: x coordinates (any shape broadcastable with ``y``).
        :param y: y coordinates.
        :return: RGB values in ``[0, 1]``, of shape ``broadcast(x, y).shape + (3,)``.
        """

    def texture_shape(self) -> tuple[int, int]:
        """``(height, width)`` of :meth:`texture` in texels."""
        width = max(2, round(2 * self.half_size[0] * self.texels_per_metre))
        height = max(2, round(2 * self.half_size[1] * self.texels_per_metre))
        return height, width

    def texture(self) -> np.ndarray:
        """The floor as a ``(height, width, 3)`` uint8 texture covering the whole plane (read-only).

        Row 0 is the plane's ``+y`` edge and column 0 its ``-x`` edge: the way MuJoCo maps a 2-D texture
        onto a plane with ``texrepeat="1 1"`` and ``texuniform="false"``. It is computed once per floor
        (floors are frozen), so that vectorised copies of an env share the work.
        """
        return _cached_texture(self)

    def _compute_texture(self) -> np.ndarray:
        height, width = self.texture_shape()
        half_x, half_y = self.half_size
        x = -half_x + (np.arange(width) + 0.5) * (2 * half_x / width)
        y = half_y - (np.arange(height) + 0.5) * (2 * half_y / height)
        colour = self.colour_at(x[None, :], y[:, None])
        if self.grid_spacing is not None:
            # One texel-wide line at each multiple of the spacing: a cue for motion where the gradient is flat.
            on_x = np.mod(x, self.grid_spacing) < 2 * half_x / width
            on_y = np.mod(y, self.grid_spacing) < 2 * half_y / height
            lines = on_x[None, :] | on_y[:, None]
            colour = np.where(lines[..., None], colour * self.grid_shade, colour)
        texels = np.clip(np.round(colour * 255.0), 0, 255).astype(np.uint8)
        texels.flags.writeable = False
        return texels

    def _unit(self, coordinate: np.ndarray | float) -> np.ndarray:
        """The coordinate as a fraction of the span, clamped to ``[-1, 1]``."""
        return np.clip(np.asarray(coordinate, dtype=np.float64) / self.span, -1.0, 1.0)


@dataclass(frozen=True, kw_only=True)
class LinearGradientFloor(Floor):
    """A floor whose colour varies along x only, through colour stops.

    Example::

        >>> floor = LinearGradientFloor(stops=((-1.0, BLUE), (1.0, ORANGE)), span=10.0, half_size=(20.0, 5.0))
        >>> floor.colour_at(-10.0, 0.0).round(2).tolist() == list(BLUE), floor.colour_at(25.0, 3.0).round(2).tolist()
        (True, [0.95, 0.42, 0.05])

    :param stops: ``(position, colour)`` pairs; positions are fractions of ``span`` in ``[-1, 1]``,
        increasing.
    """

    stops: tuple[tuple[float, RGB], ...]

    def __post_init__(self) -> None:
        super().__post_init__()
        if len(self.stops) < 2:
            raise ValueError(f"a gradient needs at least two stops, got {len(self.stops)}")
        positions = [float(position) for position, _ in self.stops]
        if positions != sorted(positions) or len(set(positions)) != len(positions):
            raise ValueError(f"stop positions must be strictly increasing, got {positions}")
        if positions[0] < -1.0 or positions[-1] > 1.0:
            raise ValueError(f"stop positions are fractions of span in [-1, 1], got {positions}")
        for position, colour in self.stops:
            _check_rgb(f"the colour of the stop at {position}", colour)

    def colour_at(self, x: np.ndarray | float, y: np.ndarray | float) -> np.ndarray:
        u, _ = np.broadcast_arrays(self._unit(x), np.asarray(y, dtype=np.float64))
        positions = np.array([position for position, _ in self.stops])
        colours = np.array([colour for _, colour in self.stops], dtype=np.float64)
        return np.stack([np.interp(u, positions, colours[:, channel]) for channel in range(3)], axis=-1)


@dataclass(frozen=True, kw_only=True)
class BilinearGradientFloor(Floor):
    """A floor whose colour blends four corner colours over x and y, so that both coordinates show.

    The corners sit at ``(+-span, +-span)``; the colour at the origin is their mean.

    Example::

        >>> floor = BilinearGradientFloor(south_west=PINK_PURPLE, south_east=BLUE, north_west=GREEN,
        ...                               north_east=TEAL, span=10.0, half_size=(20.0, 20.0))
        >>> floor.colour_at(-10.0, -10.0).round(2).tolist() == list(PINK_PURPLE)
        True
        >>> floor.colour_at([0.0, 30.0], [0.0, 30.0]).shape
        (2, 3)

    :param south_west: colour at ``(-span, -span)``.
    :param south_east: colour at ``(+span, -span)``.
    :param north_west: colour at ``(-span, +span)``.
    :param north_east: colour at ``(+span, +span)``.
    """

    south_west: RGB
    south_east: RGB
    north_west: RGB
    north_east: RGB

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("south_west", "south_east", "north_west", "north_east"):
            _check_rgb(name, getattr(self, name))

    def colour_at(self, x: np.ndarray | float, y: np.ndarray | float) -> np.ndarray:
        u, v = np.broadcast_arrays((self._unit(x) + 1.0) / 2.0, (self._unit(y) + 1.0) / 2.0)
        u, v = u[..., None], v[..., None]
        south = (1.0 - u) * np.array(self.south_west) + u * np.array(self.south_east)
        north = (1.0 - u) * np.array(self.north_west) + u * np.array(self.north_east)
        return (1.0 - v) * south + v * north


@lru_cache(maxsize=8)
def _cached_texture(floor: Floor) -> np.ndarray:
    return floor._compute_texture()


#: The cheetah's floor: green-blue on the left (x < 0), yellow-orange on the right, x = 0 in the middle.
#: The gradient spans x in [-50, 50] m (about what METRA's skills cover in 200 steps) and the plane
#: is drawn out to +-250 m (and to +-50 m in y, so that it fills the view up to the top of the frame).
CHEETAH_FLOOR = LinearGradientFloor(
    stops=((-1.0, BLUE), (-0.45, TEAL), (0.0, GREEN), (0.3, YELLOW), (1.0, ORANGE)),
    span=50.0,
    half_size=(250.0, 50.0),
)
#: The quadruped's floor: pink-purple towards the bottom-left quadrant (x < 0, y < 0), blue, green and
#: teal towards the others; the gradient spans [-50, 50] m on each axis, the plane +-150 m.
QUADRUPED_FLOOR = BilinearGradientFloor(
    south_west=PINK_PURPLE, south_east=BLUE, north_west=GREEN, north_east=TEAL, span=50.0, half_size=(150.0, 150.0)
)
#: The humanoid's floor: four distinct corners (red, yellow, blue, green) over [-20, 20] m, where a
#: walking humanoid gets in 400 steps; the plane is drawn out to +-100 m.
HUMANOID_FLOOR = BilinearGradientFloor(
    south_west=RED, south_east=YELLOW, north_west=BLUE, north_east=GREEN, span=20.0, half_size=(100.0, 100.0)
)

__all__ = [
    "CHEETAH_FLOOR",
    "HUMANOID_FLOOR",
    "QUADRUPED_FLOOR",
    "BilinearGradientFloor",
    "Floor",
    "LinearGradientFloor",
]
