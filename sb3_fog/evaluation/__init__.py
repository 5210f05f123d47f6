"""The evaluation layer: what measures and shows the skills of a trained model, on the core alone.

* :mod:`~sb3_fog.evaluation.rollouts`: roll out evaluation skills and measure them (:func:`evaluate_skills`,
  :func:`rollout_skills`), and DoDont's demonstrations (:func:`record_demonstrations`); re-exported here;
* :mod:`~sb3_fog.evaluation.metrics`: state coverage, flips, region shares, the Kitchen tasks, the named regions;
* :mod:`~sb3_fog.evaluation.plotting` (``skills.png``), :mod:`~sb3_fog.evaluation.video` (skill videos);
* :mod:`~sb3_fog.evaluation.callbacks`: :class:`~sb3_fog.evaluation.callbacks.SkillEvaluationCallback`,
  the evaluation during training;
* :mod:`~sb3_fog.evaluation.diagnostics`: a score along episodes, and its accuracy against labels;
* :mod:`~sb3_fog.evaluation.reevaluation`: a run's recorded metrics against a re-evaluation on another CPU.

It imports the core only (``tests/test_import_graph.py``); the applications (:mod:`sb3_fog.applications`,
:mod:`sb3_fog.experiments`, :mod:`sb3_fog.judge`) build on it. See docs/architecture.md.
"""

from sb3_fog.evaluation.rollouts import (
    Demonstration,
    Predictor,
    SkillEvaluation,
    SkillTrajectory,
    evaluate_skills,
    record_demonstrations,
    rollout_skills,
    use_model_phi,
)

__all__ = [
    "Demonstration",
    "Predictor",
    "SkillEvaluation",
    "SkillTrajectory",
    "evaluate_skills",
    "record_demonstrations",
    "rollout_skills",
    "use_model_phi",
]
