"""The old home of METRA's networks, now :mod:`sb3_fog.metra.policies`.

Kept because saved models record their policy class by module: files saved before the move name
``sb3_fog.fog.policies.MetraPolicy`` and load through this module.
"""

from sb3_fog.metra.policies import (
    AutocastSequential,
    MetraMultiInputPolicy,
    MetraPolicy,
    MlpPolicy,
    MultiInputPolicy,
    SeparateEncoderCritic,
)

__all__ = [
    "AutocastSequential",
    "MetraMultiInputPolicy",
    "MetraPolicy",
    "MlpPolicy",
    "MultiInputPolicy",
    "SeparateEncoderCritic",
]
