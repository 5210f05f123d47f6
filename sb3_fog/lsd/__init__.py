from sb3_fog.lsd.lsd import LSD

__all__ = ["LSD"]
