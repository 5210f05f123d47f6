"""LSD (Park et al., 2022): METRA's inner-product reward with a 1-Lipschitz phi and no dual term; and LSD guided by a score."""

from __future__ import annotations

from typing import Any

from sb3_fog.fog.fog import ScoreGuidance
from sb3_fog.metra.metra import METRA


class LSD(METRA):
    """Lipschitz-constrained Skill Discovery, as the METRA code runs it (``dual_reg`` off,
    spectral normalisation on).

    phi maximises ``(phi(s') - phi(s))^T z`` with every linear layer spectrally normalised, which
    makes phi 1-Lipschitz in the Euclidean distance of states (the distance LSD maximises) instead of
    METRA's temporal distance; lambda is not used. The score is ignored, as in METRA. Everything else
    (SAC, schedule, relabelling, save/load) is :class:`sb3_fog.METRA`'s, and so are the parameters
    (``initial_lambda`` and ``dual_slack`` have no effect).
    """

    def _phi_kwargs(self) -> dict[str, Any]:
        return {"use_dual": False, "spectral_normalization": True}


class GuidedLSD(ScoreGuidance, LSD):
    """LSD guided by a score f(s') in [0, 1] the way FoG guides METRA (:class:`sb3_fog.fog.fog.ScoreGuidance`).

    - reward: ``r = f(s') (phi(s') - phi(s))^T z``: an f = 0 transition is paid 0;
    - phi: ``f(s') (phi(s') - phi(s))^T z`` under LSD's 1-Lipschitz phi (``weighted_phi_objective=True``,
      the default). The argument of FoG's appendix A carries unchanged: LSD's objective is METRA's
      inner product with another constraint on phi (spectral normalisation instead of the dual
      term), and the supremum over pi and phi of the re-weighted objective re-weights phi's term.

    :param weighted_phi_objective: re-weight phi's objective by f(s') too; ``False``: only the reward sees f.
    Every other parameter and default is :class:`LSD`'s.
    """
