"""Ready scores for the paper's state-based tasks (paper section 4.1, appendix "Prompts Used").

Each reads named coordinates of the raw state (the pitch, y, the x velocity), by default where the
METRA-style observations of :mod:`sb3_fog.envs` keep them (positions included):

* HalfCheetah (18 dims): ``[x, z, pitch, 6 joint angles, 9 velocities]``;
* Ant (29 dims): ``[x, y, z, quaternion (4), 8 joint angles, 14 velocities]``.

On another layout a ready score adapts or refuses (:class:`ReadyStateScore`): the wrappers that
score states hand it the env's :class:`~sb3_fog.envs.coordinates.StateCoordinates`. On Gymnasium's
``HalfCheetah-v5``, which leaves x out of the observation, the HalfCheetah scores read the pitch at
``obs[1]``; on Gymnasium's ``Ant-v5`` (no x, y) ``ant_north`` stops with an error, as on any env whose
layout is unknown.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from functools import partial
from typing import Any

import numpy as np

from sb3_fog.envs.coordinates import StateCoordinates
from sb3_fog.scores.state import StateScore

HALFCHEETAH_PITCH_INDEX = 2
HALFCHEETAH_X_VELOCITY_INDEX = 9
ANT_Y_INDEX = 1
POINT_Y_INDEX = 1
RUN_SPEED = 10.0  # m/s at which DeepMind Control's cheetah "run" reward saturates
HALFCHEETAH_FLIP_ANGLE = 1.57  # rad: the paper's LLM-written threshold (90 degrees)

#: Where the ready scores read when no env says otherwise: the layouts of sb3_fog's envs.
HALFCHEETAH_COORDINATES = StateCoordinates(
    "sb3_fog/HalfCheetah-v0",
    "[x, z, pitch, 6 joint angles, 9 velocities]",
    {"x": 0, "pitch": HALFCHEETAH_PITCH_INDEX, "x_velocity": HALFCHEETAH_X_VELOCITY_INDEX},
)
ANT_COORDINATES = StateCoordinates(
    "sb3_fog/Ant-v0", "[x, y, z, quaternion (4), 8 joint angles, 14 velocities]", {"x": 0, "y": ANT_Y_INDEX}
)
POINT_COORDINATES = StateCoordinates("sb3_fog/PointNav-v0", "[x, y]", {"x": 0, "y": POINT_Y_INDEX})


class ReadyStateScore(StateScore):
    """A :class:`StateScore` of named coordinates of the raw state, read where the scored env keeps them.

    ``function(state, <name>_dim=index, ...)`` gets the index of each coordinate it ``reads``.
    :class:`~sb3_fog.wrappers.StateScoring` (so :class:`sb3_fog.FoGWrapper`) and
    :class:`~sb3_fog.wrappers.VecStateScoring` call :meth:`for_coordinates` with the env's layout:
    the score then reads that layout's indices, or stops with a ``ValueError`` naming the env and
    the layout when the env's state lacks a coordinate or its layout is unknown. Called directly,
    it reads ``coordinates``.

    :param function: a module-level function of one raw state and the indices (it pickles by name).
    :param reads: the coordinates it reads: ``"pitch"``, ``"x_velocity"``, ``"y"``, ...
    :param coordinates: where they are by default (sb3_fog's env layout).
    :param alpha: the score of an undesirable state (flags), as :class:`StateScore`'s.
    :param name: shown in errors and logs.
    """

    def __init__(
        self,
        function: Callable[..., Any],
        reads: Sequence[str],
        coordinates: StateCoordinates,
        alpha: float = 0.0,
        name: str | None = None,
    ) -> None:
        name = name or function.__name__
        self.function = function
        self.reads = tuple(reads)
        self.coordinates = coordinates
        missing = [coordinate for coordinate in self.reads if coordinate not in coordinates.indices]
        if missing:
            raise ValueError(_missing_message(name, missing, coordinates))
        indices = {f"{coordinate}_dim": coordinates.indices[coordinate] for coordinate in self.reads}
        super().__init__(partial(function, **indices), alpha=alpha, name=name)

    def for_coordinates(self, coordinates: StateCoordinates) -> ReadyStateScore:
        """This score reading ``coordinates`` (itself when the indices are the same).

        :raises ValueError: if the layout is unknown or lacks a coordinate this score reads.
        """
        if not coordinates.known:
            raise ValueError(
                f"score {self.name!r} reads the {' and the '.join(self.reads)} of the raw state, and the layout of env "
                f"{coordinates.env} is unknown, so nothing says where they are (ready scores know sb3_fog's envs and "
                "Gymnasium's HalfCheetah and Ant, with or without positions, unwrapped observations); for this env write "
                f"StateScore(functools.partial(sb3_fog.scores.library.{self.function.__name__}, "
                f"{', '.join(f'{coordinate}_dim=...' for coordinate in self.reads)}))"
            )
        if all(coordinates.indices.get(key) == self.coordinates.indices.get(key) for key in self.reads):
            return self
        return ReadyStateScore(self.function, self.reads, coordinates, alpha=self.alpha, name=self.name)


def _missing_message(name: str, missing: list[str], coordinates: StateCoordinates) -> str:
    return (
        f"score {name!r} reads the {' and the '.join(missing)} of the raw state, which env {coordinates.env} does not "
        f"keep (its layout: {coordinates.layout}); use it on an env whose state has them (Gymnasium's MuJoCo envs keep "
        "their position with exclude_current_positions_from_observation=False, as sb3_fog/HalfCheetah-v0 and sb3_fog/Ant-v0 do)"
    )


def halfcheetah_front_tip_within_threshold(state: np.ndarray, pitch_dim: int = HALFCHEETAH_PITCH_INDEX) -> bool:
    """The paper's HalfCheetah function: not flipped while ``|front-tip angle| <= 1.57`` rad.

    The paper's LLM-written function (section 4.1) calls the cheetah flipped when the raw angle of its
    front tip, ``state[2]``, is larger than 1.57 rad. We compare the absolute value: the cheetah can
    roll backwards as well as forwards, and the angle's sign only says which way. The root pitch
    hinge is unlimited, so once a cheetah has rolled the raw angle stays past the threshold (near
    2 pi after a full roll) even when the body is upright again: the rest of the episode is
    undesirable. That is the paper's score, and it makes rolling costly: a rolling skill loses its
    reward for good. :func:`halfcheetah_is_upright` is the variant that forgives rolls.

    :param pitch_dim: where the state keeps the pitch (2 in ``sb3_fog/HalfCheetah-v0``).
    """
    return bool(abs(float(state[pitch_dim])) <= HALFCHEETAH_FLIP_ANGLE)


def halfcheetah_is_upright(state: np.ndarray, pitch_dim: int = HALFCHEETAH_PITCH_INDEX) -> bool:
    """True while the cheetah's torso is not upside down: ``cos(pitch) >= 0``.

    The variant of the paper's threshold that wraps the angle (``|wrapped angle| <= pi/2``): after a
    full roll the body is upright again and the score gives the reward back, so rolling through
    costs only the steps spent upside down. It is also the flip metric's test
    (:func:`sb3_fog.evaluation.metrics.is_flipped`).

    :param pitch_dim: where the state keeps the pitch (2 in ``sb3_fog/HalfCheetah-v0``).
    """
    return bool(np.cos(state[pitch_dim]) >= 0.0)


def ant_is_north(state: np.ndarray, y_dim: int = ANT_Y_INDEX) -> bool:
    """True when the ant is in the north half of the plane (y > 0); it starts at the origin."""
    return bool(state[y_dim] > 0.0)


def point_is_north(state: np.ndarray, y_dim: int = POINT_Y_INDEX) -> bool:
    """True when the point is in the north half of the plane (y > 0)."""
    return bool(state[y_dim] > 0.0)


def halfcheetah_front_tip_upright(alpha: float = 0.0) -> ReadyStateScore:
    """The paper's HalfCheetah score: 1 while ``|front-tip angle| <= 1.57``, ``alpha`` past it (for the
    rest of the episode once the cheetah has rolled; :func:`halfcheetah_front_tip_within_threshold`)."""
    return ReadyStateScore(
        halfcheetah_front_tip_within_threshold,
        ("pitch",),
        HALFCHEETAH_COORDINATES,
        alpha=alpha,
        name="halfcheetah_front_tip_upright",
    )


def halfcheetah_not_flipped(alpha: float = 0.0) -> ReadyStateScore:
    """The cosine variant of the HalfCheetah score: 1 while upright (``cos(pitch) >= 0``), ``alpha``
    while upside down; a full roll gets the reward back (:func:`halfcheetah_is_upright`)."""
    return ReadyStateScore(
        halfcheetah_is_upright, ("pitch",), HALFCHEETAH_COORDINATES, alpha=alpha, name="halfcheetah_not_flipped"
    )


def ant_north(alpha: float = 0.0) -> ReadyStateScore:
    """The paper's Ant score: 1 in the north part (y > 0), ``alpha`` in the south."""
    return ReadyStateScore(ant_is_north, ("y",), ANT_COORDINATES, alpha=alpha, name="ant_north")


def halfcheetah_run_minus_flip_value(
    state: np.ndarray, x_velocity_dim: int = HALFCHEETAH_X_VELOCITY_INDEX, pitch_dim: int = HALFCHEETAH_PITCH_INDEX
) -> float:
    """METRA+'s hand-written HalfCheetah score: the paper's ``r_run - r_flip``, clipped to [0, 1].

    ``r_run = clip(x velocity / 10, 0, 1)`` (DeepMind Control's cheetah run reward: linear in the
    forward speed, saturating at 10 m/s, 0 backwards) and ``r_flip = 1`` while upside down, else 0.
    The FoG paper (appendix, "Baseline Details") uses ``r_run - r_flip`` as the score, after DoDont;
    METRA+ multiplies METRA's reward by it, which needs it in [0, 1]. Clipping the negative part keeps
    its order where it matters: a flip scores 0 at any speed (its difference is <= 0), an upright
    cheetah scores its run reward. Rescaling ``(d + 1) / 2`` instead (:func:`halfcheetah_run_minus_flip_rescaled_value`)
    pays a fast flip 0.5, as much as standing upright.
    """
    run = float(np.clip(float(state[x_velocity_dim]) / RUN_SPEED, 0.0, 1.0))
    flip = 0.0 if halfcheetah_is_upright(state, pitch_dim) else 1.0
    return max(run - flip, 0.0)


def halfcheetah_run_minus_flip_rescaled_value(
    state: np.ndarray, x_velocity_dim: int = HALFCHEETAH_X_VELOCITY_INDEX, pitch_dim: int = HALFCHEETAH_PITCH_INDEX
) -> float:
    """An earlier METRA+ score: ``(r_run - r_flip + 1) / 2`` with ``r_run = min(|x velocity| / 10, 1)``.

    Speed in either direction and ``r_run - r_flip`` rescaled from [-1, 1] to [0, 1]: an upright
    cheetah standing still and one flipped at 10 m/s both score 0.5. Not the paper's score; kept to
    reproduce results trained with it (``halfcheetah_run_minus_flip(rescaled=True)``; CHANGELOG.md).
    """
    run = min(abs(float(state[x_velocity_dim])) / RUN_SPEED, 1.0)
    flip = 0.0 if halfcheetah_is_upright(state, pitch_dim) else 1.0
    return (run - flip + 1.0) / 2.0


def halfcheetah_run_minus_flip(rescaled: bool = False) -> ReadyStateScore:
    """METRA+ on HalfCheetah: FoG with this hand-written score instead of a foundation model's.

    :param rescaled: ``False``: the paper's ``r_run - r_flip`` clipped to [0, 1], forward speed only
        (:func:`halfcheetah_run_minus_flip_value`); ``True``: the old rescaled score the committed
        METRA+ results trained with (:func:`halfcheetah_run_minus_flip_rescaled_value`).
    """
    if rescaled:
        function, name = halfcheetah_run_minus_flip_rescaled_value, "halfcheetah_run_minus_flip_rescaled"
    else:
        function, name = halfcheetah_run_minus_flip_value, "halfcheetah_run_minus_flip"
    return ReadyStateScore(function, ("x_velocity", "pitch"), HALFCHEETAH_COORDINATES, name=name)


def point_north(alpha: float = 0.0) -> ReadyStateScore:
    """Stay-north score for :class:`sb3_fog.envs.PointNavEnv` (observation ``[x, y]``)."""
    return ReadyStateScore(point_is_north, ("y",), POINT_COORDINATES, alpha=alpha, name="point_north")
