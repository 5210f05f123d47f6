"""LLM-written state scores (paper section 3.2, "State-based"): prompt, checks, confined worker, files."""

from sb3_fog.llm.checks import CheckReport, check_source, extract_code
from sb3_fog.llm.client import LLMError, complete
from sb3_fog.llm.prompt import DESCRIPTIONS, EnvDescription, build_prompt, describe_env, random_rollout_states
from sb3_fog.llm.sandbox import TrialReport, trial_run
from sb3_fog.llm.sandboxed_score import SandboxedScore
from sb3_fog.llm.score_files import (
    GeneratedScore,
    ScoreRejected,
    accept_score_answer,
    generate_state_score,
    load_score_file,
    validate_source,
)
from sb3_fog.llm.worker import Sandbox, SandboxUnavailable, ScoreWorker, WorkerFailure

__all__ = [
    "DESCRIPTIONS",
    "CheckReport",
    "EnvDescription",
    "GeneratedScore",
    "LLMError",
    "Sandbox",
    "SandboxUnavailable",
    "SandboxedScore",
    "ScoreWorker",
    "ScoreRejected",
    "TrialReport",
    "WorkerFailure",
    "accept_score_answer",
    "build_prompt",
    "check_source",
    "complete",
    "describe_env",
    "extract_code",
    "generate_state_score",
    "load_score_file",
    "random_rollout_states",
    "trial_run",
    "validate_source",
]
