from sb3_fog.fog.fog import FoG
from sb3_fog.metra.policies import MetraPolicy, MlpPolicy

__all__ = ["FoG", "MetraPolicy", "MlpPolicy"]
