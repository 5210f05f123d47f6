from sb3_fog.metra.metra import METRA

__all__ = ["METRA"]
