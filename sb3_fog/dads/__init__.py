from sb3_fog.dads.dads import DADS, GuidedDADS, SkillDynamics, sample_skills

__all__ = ["DADS", "GuidedDADS", "SkillDynamics", "sample_skills"]
