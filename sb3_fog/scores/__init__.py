"""Scores f(s) in [0, 1] that FoG multiplies into METRA's reward."""

from sb3_fog.scores.base import Score, ScoreError, checked_scores
from sb3_fog.scores.library import ant_north, halfcheetah_not_flipped, point_north
from sb3_fog.scores.state import StateScore

__all__ = [
    "Score",
    "ScoreError",
    "StateScore",
    "ant_north",
    "checked_scores",
    "halfcheetah_not_flipped",
    "point_north",
]
