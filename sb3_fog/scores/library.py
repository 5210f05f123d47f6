"""Ready scores for the paper's state-based tasks (paper section 4.1, appendix "Prompts Used").

Both read the METRA-style observations of :mod:`sb3_fog.envs` (positions included):

* HalfCheetah (18 dims): ``[x, z, pitch, 6 joint angles, 9 velocities]``;
* Ant (29 dims): ``[x, y, z, quaternion (4), 8 joint angles, 14 velocities]``.
"""

from __future__ import annotations

import numpy as np

from sb3_fog.scores.state import StateScore

HALFCHEETAH_PITCH_INDEX = 2
HALFCHEETAH_X_VELOCITY_INDEX = 9
ANT_Y_INDEX = 1
RUN_SPEED = 10.0  # m/s at which DeepMind Control's cheetah "run" reward saturates
HALFCHEETAH_FLIP_ANGLE = 1.57  # rad: the paper's LLM-written threshold (90 degrees)


def halfcheetah_front_tip_within_threshold(state: np.ndarray) -> bool:
    """The paper's HalfCheetah function: not flipped while ``|front-tip angle| <= 1.57`` rad.

    The paper's LLM-written function (section 4.1) calls the cheetah flipped when the raw angle of its
    front tip, ``state[2]``, is larger than 1.57 rad. We compare the absolute value: the cheetah can
    roll backwards as well as forwards, and the angle's sign only says which way. The root pitch
    hinge is unlimited, so once a cheetah has rolled the raw angle stays past the threshold (near
    2 pi after a full roll) even when the body is upright again: the rest of the episode is
    undesirable. That is the paper's score, and it makes rolling costly: a rolling skill loses its
    reward for good. :func:`halfcheetah_is_upright` is the variant that forgives rolls.
    """
    return bool(abs(float(state[HALFCHEETAH_PITCH_INDEX])) <= HALFCHEETAH_FLIP_ANGLE)


def halfcheetah_is_upright(state: np.ndarray) -> bool:
    """True while the cheetah's torso is not upside down: ``cos(pitch) >= 0``.

    The variant of the paper's threshold that wraps the angle (``|wrapped angle| <= pi/2``): after a
    full roll the body is upright again and the score gives the reward back, so rolling through
    costs only the steps spent upside down. It is also the flip metric's test
    (:func:`sb3_fog.metrics.is_flipped`).
    """
    return bool(np.cos(state[HALFCHEETAH_PITCH_INDEX]) >= 0.0)


def ant_is_north(state: np.ndarray) -> bool:
    """True when the ant is in the north half of the plane (y > 0); it starts at the origin."""
    return bool(state[ANT_Y_INDEX] > 0.0)


def halfcheetah_front_tip_upright(alpha: float = 0.0) -> StateScore:
    """The paper's HalfCheetah score: 1 while ``|front-tip angle| <= 1.57``, ``alpha`` past it (for the
    rest of the episode once the cheetah has rolled; :func:`halfcheetah_front_tip_within_threshold`)."""
    return StateScore(halfcheetah_front_tip_within_threshold, alpha=alpha, name="halfcheetah_front_tip_upright")


def halfcheetah_not_flipped(alpha: float = 0.0) -> StateScore:
    """The cosine variant of the HalfCheetah score: 1 while upright (``cos(pitch) >= 0``), ``alpha``
    while upside down; a full roll gets the reward back (:func:`halfcheetah_is_upright`)."""
    return StateScore(halfcheetah_is_upright, alpha=alpha, name="halfcheetah_not_flipped")


def ant_north(alpha: float = 0.0) -> StateScore:
    """The paper's Ant score: 1 in the north part (y > 0), ``alpha`` in the south."""
    return StateScore(ant_is_north, alpha=alpha, name="ant_north")


def halfcheetah_run_minus_flip_value(state: np.ndarray) -> float:
    """METRA+'s hand-written HalfCheetah score: ``(r_run - r_flip + 1) / 2`` in [0, 1].

    ``r_run = min(|x velocity| / 10, 1)`` (DeepMind Control's linear run reward, saturating at
    10 m/s, in either direction since skills run both ways) and ``r_flip = 1`` while upside down, else
    0; the shift and halving rescale ``r_run - r_flip`` from [-1, 1] to [0, 1], as METRA+ needs a
    positive multiplier. Our reading of DoDont's "r_run - r_flip": the papers do not give the formula.
    """
    run = min(abs(float(state[HALFCHEETAH_X_VELOCITY_INDEX])) / RUN_SPEED, 1.0)
    flip = 0.0 if halfcheetah_is_upright(state) else 1.0
    return (run - flip + 1.0) / 2.0


def halfcheetah_run_minus_flip() -> StateScore:
    """METRA+ on HalfCheetah: FoG with this hand-written score instead of a foundation model's."""
    return StateScore(halfcheetah_run_minus_flip_value, name="halfcheetah_run_minus_flip")


def point_north(alpha: float = 0.0) -> StateScore:
    """Stay-north score for :class:`sb3_fog.envs.PointNavEnv` (observation ``[x, y]``)."""
    return StateScore(lambda state: state[1] > 0.0, alpha=alpha, name="point_north")
