"""METRA: FoG without a score (every f(s') = 1)."""

from __future__ import annotations

import torch as th

from sb3_fog.fog.fog import FoG, Samples


class METRA(FoG):
    """METRA (Park et al., 2024): :class:`sb3_fog.FoG` with the score fixed to 1.

    Any score the env's wrapper computes is ignored, so METRA and FoG can train on the same env.
    All parameters are :class:`sb3_fog.FoG`'s.
    """

    def transition_scores(self, batch: Samples) -> th.Tensor:
        return th.ones_like(batch.scores.squeeze(-1))
