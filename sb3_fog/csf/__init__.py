from sb3_fog.csf.csf import CSF, ContrastivePhi, CSFPolicy, GuidedCSF, successor_feature_head

__all__ = ["CSF", "CSFPolicy", "ContrastivePhi", "GuidedCSF", "successor_feature_head"]
