"""Experiments from YAML configs: the ``sb3-fog`` command line (train, eval, sweep, report, validate).

Layering (imports point down): ``config`` (schema, YAML, profiles, overrides) -> ``registry``
(methods, scores, regions) -> ``algo_checks`` -> ``env_section`` (the env's module, layout and
statistics) -> ``validation`` -> ``loading`` (read and validate)
-> ``builders`` (env, score, model)
-> ``checkpoints`` -> ``resume`` (the newest checkpoint that loads) and ``locking`` (one trainer per
run folder) -> ``runner`` (train / resume one run) -> ``sweep`` and ``report`` -> ``export`` -> ``cli``.
"""

from sb3_fog.experiments.checkpoints import CheckpointError
from sb3_fog.experiments.config import (
    ConfigError,
    EnvConfig,
    EvalConfig,
    ExperimentConfig,
    ScoreConfig,
)
from sb3_fog.experiments.export import ExportedRun, ExportError, export_results
from sb3_fog.experiments.loading import config_from_dict, load_config
from sb3_fog.experiments.locking import RunLockedError
from sb3_fog.experiments.report import write_report
from sb3_fog.experiments.resume import CheckpointWarning
from sb3_fog.experiments.runner import RunExistsError, RunResult, train
from sb3_fog.experiments.sweep import RunOutcome, RunSpec, SweepConfig, expand_sweep, run_sweep
from sb3_fog.experiments.validation import budget_timesteps, validate_config

__all__ = [
    "CheckpointError",
    "CheckpointWarning",
    "ConfigError",
    "EnvConfig",
    "EvalConfig",
    "ExperimentConfig",
    "ExportError",
    "ExportedRun",
    "RunExistsError",
    "RunLockedError",
    "RunOutcome",
    "RunResult",
    "RunSpec",
    "ScoreConfig",
    "SweepConfig",
    "budget_timesteps",
    "config_from_dict",
    "expand_sweep",
    "export_results",
    "load_config",
    "run_sweep",
    "train",
    "validate_config",
    "write_report",
]
