from sb3_fog.dads.dads import DADS, GuidedDADS, SkillDynamics, require_score, sample_skills

__all__ = ["DADS", "GuidedDADS", "SkillDynamics", "require_score", "sample_skills"]
