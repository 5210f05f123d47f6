"""DoDont and DoDont+: METRA guided by a classifier of do / don't demonstrations."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch as th

from sb3_fog.dodont.instruction import frame_pairs
from sb3_fog.fog.fog import FoG
from sb3_fog.metra.metra import Samples
from sb3_fog.scores.base import Score, checked_scores


class DoDont(FoG):
    """DoDont: METRA's reward times ``instruction_coefficient x p(s, s')`` (the frozen instruction net).

    Train an :class:`~sb3_fog.dodont.InstructionNetwork` first (:func:`train_instruction_network`),
    give the env ``FoGWrapper(env, score=InstructionScore(network))``, and train this: the stored
    score of each transition is the network's output, scaled by the coefficient (2 in the DoDont
    paper) at relabelling. With pixel envs both the classifier and the policy see pixels (the FoG
    paper's setting); for state policies, score frames rendered beside the state.

    :param instruction_coefficient: the scale of the instruction network's output.
    :param weighted_phi_objective: re-weight phi's objective by the (scaled) instruction network too,
        as FoG does (the default). DoDont uses the network as the distance of
        distance-maximising skill discovery, and as for FoG (the FoG paper's appendix A) the
        objective with that distance is a supremum over pi and phi of the re-weighted
        ``p(s, s') (phi(s') - phi(s))^T z``: phi trains on it as the policy does. ``False`` trains phi
        on METRA's unweighted objective (an earlier default: CHANGELOG.md).
    Other parameters are :class:`sb3_fog.FoG`'s (so :class:`sb3_fog.METRA`'s).
    """

    def __init__(
        self,
        policy: Any,
        env: Any,
        instruction_coefficient: float = 2.0,
        weighted_phi_objective: bool = True,
        **kwargs: Any,
    ) -> None:
        if instruction_coefficient <= 0:
            raise ValueError(f"instruction_coefficient must be > 0, got {instruction_coefficient}")
        self.instruction_coefficient = float(instruction_coefficient)
        super().__init__(policy, env, weighted_phi_objective=weighted_phi_objective, **kwargs)

    def transition_scores(self, batch: Samples) -> th.Tensor:
        return self.instruction_coefficient * batch.scores.squeeze(-1)


#: The FoG paper's DoDont+ labels are about 70% right (CLIP on the demonstration frames, appendix
#: "Baseline Details"): the accuracy ``sb3-fog dodont train`` gives its relabelling judge.
PAPER_LABEL_ACCURACY = 0.7


@dataclass
class Relabelled:
    """DoDont+'s demonstrations after relabelling by a score, and how often the score agreed."""

    do_pairs: np.ndarray
    dont_pairs: np.ndarray
    accuracy: float  #: share of pairs whose new label equals its video's label
    moved_to_dont: int
    moved_to_do: int
    #: share of the new labels that equal the judge's verdicts (1 without ``label_accuracy`` noise)
    label_accuracy: float = 1.0


def judge_verdicts(pairs: np.ndarray, score: Score) -> np.ndarray:
    """Whether ``score`` calls the reached frame ``s'`` of each pair ``(N, 6, H, W)`` desirable (> 0.5)."""
    reached = np.ascontiguousarray(pairs[:, 3:].transpose(0, 2, 3, 1))  # s' channels last
    return checked_scores(score, reached) > 0.5


def relabel_demonstrations(
    do_episodes: Sequence[np.ndarray],
    dont_episodes: Sequence[np.ndarray],
    score: Score,
    label_accuracy: float = 1.0,
    seed: int | None = 0,
) -> Relabelled:
    """DoDont+: relabel demonstration pairs with a foundation-model score (e.g. a binary CLIPScore).

    Pairs of "do" videos whose reached frame scores <= 0.5 move to "don't", and pairs of "don't"
    videos scoring > 0.5 move to "do" (the FoG paper's appendix; it reports ~70% agreement).

    :param label_accuracy: keep each verdict with this probability, else flip it
        (:func:`relabel_pairs`): 1 for a real foundation model, whose own errors are the noise.
    :param seed: seed of the flips.
    """
    do_pairs, dont_pairs = frame_pairs(do_episodes), frame_pairs(dont_episodes)
    return relabel_pairs(do_pairs, dont_pairs, judge_verdicts(do_pairs, score), judge_verdicts(dont_pairs, score),
                         label_accuracy=label_accuracy, seed=seed)


def noisy_verdicts(verdicts: np.ndarray, label_accuracy: float, rng: np.random.Generator) -> np.ndarray:
    """``verdicts`` with each flipped with probability ``1 - label_accuracy`` (NoisyScore's noise, b = 1 - accuracy)."""
    if not 0.0 <= label_accuracy <= 1.0:
        raise ValueError(f"label_accuracy must be in [0, 1], got {label_accuracy}")
    return verdicts ^ (rng.random(len(verdicts)) >= label_accuracy)


def relabel_pairs(
    do_pairs: np.ndarray,
    dont_pairs: np.ndarray,
    do_ok: np.ndarray,
    dont_bad: np.ndarray,
    label_accuracy: float = 1.0,
    seed: int | None = 0,
) -> Relabelled:
    """DoDont+'s relabelling with the judge's verdicts given: ``do_ok[i]`` / ``dont_bad[i]`` say that
    pair ``i`` of the "do" / "don't" videos reaches a desirable state (e.g. the scores stored by
    ``sb3-fog dodont record``, where a state score stands in for CLIP).

    A true state score is a far better judge than the paper's CLIP (its DoDont+ labels are about 70%
    right, :data:`PAPER_LABEL_ACCURACY`): ``label_accuracy`` < 1 keeps each verdict with that
    probability and flips it otherwise, so that DoDont+ tests what the paper's does, a classifier
    trained on foundation-model labels, not a cleaner DoDont.

    :param label_accuracy: the chance that each label is the judge's verdict (1: all are).
    :param seed: seed of the flips.
    """
    do_ok, dont_bad = np.asarray(do_ok, dtype=bool), np.asarray(dont_bad, dtype=bool)
    if do_ok.shape != (len(do_pairs),) or dont_bad.shape != (len(dont_pairs),):
        raise ValueError(
            f"need one verdict per pair: {len(do_pairs)} 'do' and {len(dont_pairs)} 'don't' pairs, "
            f"got {do_ok.shape} and {dont_bad.shape}"
        )
    rng = np.random.default_rng(seed)
    clean = np.concatenate([do_ok, dont_bad])
    do_ok, dont_bad = noisy_verdicts(do_ok, label_accuracy, rng), noisy_verdicts(dont_bad, label_accuracy, rng)
    agreement = (do_ok.sum() + (~dont_bad).sum()) / (len(do_pairs) + len(dont_pairs))
    return Relabelled(
        do_pairs=np.concatenate([do_pairs[do_ok], dont_pairs[dont_bad]]),
        dont_pairs=np.concatenate([do_pairs[~do_ok], dont_pairs[~dont_bad]]),
        accuracy=float(agreement),
        moved_to_dont=int((~do_ok).sum()),
        moved_to_do=int(dont_bad.sum()),
        label_accuracy=float(np.mean(np.concatenate([do_ok, dont_bad]) == clean)),
    )
