from sb3_fog.diayn.diayn import DIAYN, DIAYNPhi, GuidedDIAYN, skill_log_prior

__all__ = ["DIAYN", "DIAYNPhi", "GuidedDIAYN", "skill_log_prior"]
