"""DoDont and DoDont+ (the paper's demonstration-guided baselines)."""

from sb3_fog.dodont.dodont import (
    PAPER_LABEL_ACCURACY,
    DoDont,
    Relabelled,
    judge_verdicts,
    relabel_demonstrations,
    relabel_pairs,
)
from sb3_fog.dodont.instruction import (
    InstructionNetwork,
    InstructionScore,
    TrainingReport,
    frame_pairs,
    load_instruction_network,
    make_instruction_score,
    pair_accuracy,
    random_shift,
    save_instruction_network,
    train_instruction_network,
)

__all__ = [
    "PAPER_LABEL_ACCURACY",
    "DoDont",
    "InstructionNetwork",
    "InstructionScore",
    "Relabelled",
    "TrainingReport",
    "frame_pairs",
    "judge_verdicts",
    "load_instruction_network",
    "make_instruction_score",
    "pair_accuracy",
    "random_shift",
    "relabel_demonstrations",
    "relabel_pairs",
    "save_instruction_network",
    "train_instruction_network",
]
