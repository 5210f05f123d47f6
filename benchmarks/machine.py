"""What machine a benchmark ran on, for its results file (imported by the scripts beside it).

The name is the library's own (:func:`sb3_fog.reevaluation.cpu_model`), so benchmarks and run folders
name a CPU alike.
"""

from __future__ import annotations

from sb3_fog.reevaluation import cpu_model

__all__ = ["cpu_model"]
