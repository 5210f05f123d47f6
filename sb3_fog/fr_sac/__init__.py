from sb3_fog.fr_sac.fr_sac import FRSAC

__all__ = ["FRSAC"]
