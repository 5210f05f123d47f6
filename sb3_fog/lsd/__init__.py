from sb3_fog.lsd.lsd import LSD, GuidedLSD

__all__ = ["LSD", "GuidedLSD"]
