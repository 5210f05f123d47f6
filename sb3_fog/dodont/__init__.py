"""DoDont and DoDont+ (the paper's demonstration-guided baselines)."""

from sb3_fog.dodont.dodont import (
    PAPER_LABEL_ACCURACY,
    Demonstration,
    DoDont,
    Relabelled,
    judge_verdicts,
    record_demonstrations,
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
    "Demonstration",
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
    "record_demonstrations",
    "relabel_demonstrations",
    "relabel_pairs",
    "save_instruction_network",
    "train_instruction_network",
]
