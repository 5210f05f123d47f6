"""sb3_fog: FoG (Foundation-model Guided skill discovery) on METRA, as a Stable-Baselines3 plugin."""

from sb3_fog import envs  # noqa: F401  (registers the sb3_fog/ env ids)
from sb3_fog.buffers import SkillReplayBuffer
from sb3_fog.csf import CSF, GuidedCSF
from sb3_fog.dads import DADS, GuidedDADS
from sb3_fog.diayn import DIAYN, GuidedDIAYN
from sb3_fog.dodont import DoDont
from sb3_fog.evaluation import SkillEvaluation, evaluate_skills, rollout_skills
from sb3_fog.fog import FoG, MetraPolicy
from sb3_fog.fr_sac import FRSAC
from sb3_fog.lsd import LSD, GuidedLSD
from sb3_fog.metra import METRA
from sb3_fog.phi import MetraPhi
from sb3_fog.phi_training import PhiTrainingCallback, attach_phi
from sb3_fog.scores import Score, ScoreError, StateScore
from sb3_fog.skills import ContinuousSkills, DiscreteSkills, GaussianSkills, SkillSpace
from sb3_fog.wrappers import FoGWrapper, IntrinsicReward, SkillEnv, SkillObservation, SkillReward, StateScoring

__version__ = "0.1.0"

__all__ = [
    "CSF",
    "DADS",
    "DIAYN",
    "FRSAC",
    "DoDont",
    "LSD",
    "METRA",
    "ContinuousSkills",
    "DiscreteSkills",
    "FoG",
    "FoGWrapper",
    "GaussianSkills",
    "GuidedCSF",
    "GuidedDADS",
    "GuidedDIAYN",
    "GuidedLSD",
    "IntrinsicReward",
    "MetraPhi",
    "MetraPolicy",
    "PhiTrainingCallback",
    "Score",
    "ScoreError",
    "SkillEnv",
    "SkillEvaluation",
    "SkillObservation",
    "SkillReplayBuffer",
    "SkillReward",
    "SkillSpace",
    "StateScore",
    "StateScoring",
    "attach_phi",
    "evaluate_skills",
    "rollout_skills",
]
