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


def halfcheetah_is_upright(state: np.ndarray) -> bool:
    """True while the cheetah's torso is not upside down.

    The paper's LLM-written function calls the cheetah flipped when its front-tip angle exceeds
    1.57 rad. The root pitch hinge is unlimited, so after a full roll the raw angle is near 2 pi
    while the body is upright again; comparing ``cos(pitch) >= 0`` (``|wrapped angle| <= pi/2``)
    gives the paper's threshold without that error.
    """
    return bool(np.cos(state[HALFCHEETAH_PITCH_INDEX]) >= 0.0)


def ant_is_north(state: np.ndarray) -> bool:
    """True when the ant is in the north half of the plane (y > 0); it starts at the origin."""
    return bool(state[ANT_Y_INDEX] > 0.0)


def halfcheetah_not_flipped(alpha: float = 0.0) -> StateScore:
    """The paper's HalfCheetah score: 1 while upright, ``alpha`` when flipped over."""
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
