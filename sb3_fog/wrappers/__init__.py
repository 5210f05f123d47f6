"""Gymnasium wrappers, one job each: the env side of every skill method and FoG's reward for stock SB3.

* :class:`SkillEnv`: :class:`StateScoring` -> :class:`SkillObservation` -> :class:`StateNormalization`,
  no phi: what FoG, METRA, LSD, DIAYN, DoDont and evaluation run on.
* :class:`IntrinsicReward`: FoG's reward from a phi it reads (the stock path); :class:`SkillReward`
  adds an online phi trainer built from ``phi_*`` settings.
* :class:`FoGWrapper`: ``SkillReward(SkillEnv(env))`` in one call.
"""

from sb3_fog.online_phi import OnlinePhiTrainer, TransitionMemory
from sb3_fog.wrappers.fog_wrapper import FoGWrapper
from sb3_fog.wrappers.intrinsic_reward import IntrinsicReward
from sb3_fog.wrappers.score_reward import ScoreReward
from sb3_fog.wrappers.skill_env import SkillEnv
from sb3_fog.wrappers.skill_free_observation import SkillFreeObservation
from sb3_fog.wrappers.skill_observation import SkillObservation
from sb3_fog.wrappers.skill_reward import SkillReward
from sb3_fog.wrappers.state_normalization import StateNormalization
from sb3_fog.wrappers.state_scoring import StateScoring
from sb3_fog.wrappers.vec_state_scoring import VecStateScoring

__all__ = [
    "FoGWrapper",
    "IntrinsicReward",
    "OnlinePhiTrainer",
    "ScoreReward",
    "SkillEnv",
    "SkillFreeObservation",
    "SkillObservation",
    "SkillReward",
    "StateNormalization",
    "StateScoring",
    "TransitionMemory",
    "VecStateScoring",
]
