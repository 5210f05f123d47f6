"""Gymnasium wrappers, one job each, and FoGWrapper that stacks them."""

from sb3_fog.wrappers.fog_wrapper import FoGWrapper
from sb3_fog.wrappers.score_reward import ScoreReward
from sb3_fog.wrappers.skill_free_observation import SkillFreeObservation
from sb3_fog.wrappers.skill_observation import SkillObservation
from sb3_fog.wrappers.skill_reward import SkillReward, TransitionMemory
from sb3_fog.wrappers.state_normalization import StateNormalization
from sb3_fog.wrappers.state_scoring import StateScoring
from sb3_fog.wrappers.vec_state_scoring import VecStateScoring

__all__ = ["FoGWrapper", "ScoreReward", "SkillFreeObservation", "SkillObservation", "SkillReward", "StateNormalization", "StateScoring", "TransitionMemory", "VecStateScoring"]
