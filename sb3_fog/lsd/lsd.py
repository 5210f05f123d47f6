"""LSD (Park et al., 2022): METRA's inner-product reward with a 1-Lipschitz phi and no dual term."""

from __future__ import annotations

from typing import Any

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
