"""Scores f(s) in [0, 1] that FoG multiplies into METRA's reward."""

from sb3_fog.scores.base import Score, ScoreError, checked_scores
from sb3_fog.scores.clip import CLIPScore, CLIPWeightsError, load_clip
from sb3_fog.scores.floor_colour import (
    FloorColourScore,
    OverheadFloorColourScore,
    pixel_cheetah_left_floor,
    pixel_cheetah_right_floor,
    pixel_point_north_floor,
)
from sb3_fog.scores.image_text import ImageTextScore, Intention, scores_from_similarities
from sb3_fog.scores.library import (
    ReadyStateScore,
    ant_north,
    halfcheetah_front_tip_upright,
    halfcheetah_not_flipped,
    halfcheetah_run_minus_flip,
    point_north,
)
from sb3_fog.scores.noisy import NoisyScore
from sb3_fog.scores.state import StateScore

__all__ = [
    "CLIPScore",
    "CLIPWeightsError",
    "FloorColourScore",
    "ImageTextScore",
    "Intention",
    "NoisyScore",
    "OverheadFloorColourScore",
    "ReadyStateScore",
    "Score",
    "ScoreError",
    "StateScore",
    "ant_north",
    "checked_scores",
    "halfcheetah_front_tip_upright",
    "halfcheetah_not_flipped",
    "halfcheetah_run_minus_flip",
    "load_clip",
    "pixel_cheetah_left_floor",
    "pixel_cheetah_right_floor",
    "pixel_point_north_floor",
    "point_north",
    "scores_from_similarities",
]
