from sb3_fog.metra.metra import METRA
from sb3_fog.metra.policies import MetraMultiInputPolicy, MetraPolicy

__all__ = ["METRA", "MetraMultiInputPolicy", "MetraPolicy"]
