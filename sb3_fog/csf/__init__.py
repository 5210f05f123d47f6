from sb3_fog.csf.csf import CSF, ContrastivePhi, CSFMultiInputPolicy, CSFPolicy, GuidedCSF, successor_feature_head

__all__ = ["CSF", "CSFMultiInputPolicy", "CSFPolicy", "ContrastivePhi", "GuidedCSF", "successor_feature_head"]
