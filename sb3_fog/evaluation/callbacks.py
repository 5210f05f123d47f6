"""SkillEvaluationCallback: evaluate skills during training and log metrics, figures and videos."""

from __future__ import annotations

import json
import warnings
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import Figure

from sb3_fog.envs import StateLayout, layout_of
from sb3_fog.envs.statistics import check_same_state_normalization, state_normalization_of
from sb3_fog.evaluation.metrics import Region
from sb3_fog.evaluation.plotting import evaluation_summary, plot_skill_trajectories
from sb3_fog.evaluation.rollouts import SkillEvaluation, evaluate_skills
from sb3_fog.evaluation.video import VIDEO_SUFFIXES, EnvSource, RenderingUnavailable, record_skill_video, render_spec_of
from sb3_fog.extras import MissingExtra, available
from sb3_fog.wrappers.access import is_skill_env, pass_task_reward, skill_space_of

# A figure goes to TensorBoard only: the text formats cannot hold it.
_FIGURE_EXCLUDE = ("stdout", "log", "json", "csv")


def _passed_multiple(last: int, now: int, every: int) -> bool:
    """Whether a multiple of ``every`` lies in ``(last, now]``: the schedule is counted from step 0, so a
    run resumed at any step evaluates where the uninterrupted run does (with n envs, at the first step
    at or past each multiple)."""
    return now // every > last // every


class SkillEvaluationCallback(BaseCallback):
    """At every multiple of ``eval_freq`` env steps, roll out ``n_skills`` deterministic evaluation skills and log them.

    The skills are :func:`sb3_fog.evaluate_skills`'s (METRA: 48 fresh unit skills drawn with
    ``seed``, or round-robin one-hots), the same at every evaluation, so that the numbers follow
    training rather than the draw. Metrics, on the trajectories of the evaluation skills (the start
    state and every next state, the final one included):

    - ``eval/state_coverage``: number of distinct 1x1 cells floor(x, y) (Ant, Quadruped, Humanoid)
      or floor(x) (HalfCheetah, Cheetah) visited by the evaluation trajectories, final next-state
      included;
    - ``eval/flip_percentage`` (when the layout has a pitch): share (in %) of evaluation
      trajectories whose torso is upside down (cos(root pitch) < 0) at any step;
    - ``eval/region_share`` (when ``region`` is given): share of the visited cells whose centre
      lies in the region;
    - ``eval/safe_state_coverage`` (when ``region`` is given, as DoDont's safe region): coverage of
      cells in the safe region minus coverage of cells in the hazardous region (outside it);
    - ``eval/mean_episode_length`` and ``eval/mean_score`` (mean f(s') over all evaluation steps;
      1 when the eval env has no score).

    They go to SB3's logger (so to TensorBoard, CSV, ... as configured) and, with the number of env
    steps, as one JSON line per evaluation to ``log_dir/evaluations.jsonl``. The trajectory figure
    (:func:`sb3_fog.evaluation.plotting.plot_skill_trajectories`) goes to the logger as ``eval/skills``
    (TensorBoard only) and to ``log_dir/skills_{num_timesteps}.png``. With ``video_freq > 0`` a video
    of the first ``video_skills`` evaluation skills is written to
    ``log_dir/skills_{num_timesteps}.mp4`` (or ``.gif``) every ``video_freq`` env steps; an env
    that cannot render ``rgb_array`` frames (e.g. the point env) gets no videos and a warning.

    Example::

        env = FoGWrapper(gym.make("sb3_fog/HalfCheetah-v0"), skill_dim=4, score=halfcheetah_not_flipped())
        eval_env = FoGWrapper(gym.make("sb3_fog/HalfCheetah-v0"), skill_dim=4, score=halfcheetah_not_flipped())
        callback = SkillEvaluationCallback(eval_env, eval_freq=50_000, log_dir="runs/fog", video_freq=200_000)
        FoG("MlpPolicy", env, tensorboard_log="runs/fog").learn(2_000_000, callback=callback)

    :param eval_env: a :class:`sb3_fog.SkillEnv` (or :class:`sb3_fog.FoGWrapper`)-wrapped env with the model's skill space and
        state normalisation (``ValueError`` otherwise; not the training env: evaluation must not cut
        training episodes). Its online reward is switched
        off: evaluation does not need it.
    :param eval_freq: env steps between evaluations: at the first step at or past each multiple of it,
        counted as ``model.num_timesteps`` from 0, also when training continues a saved model.
    :param n_skills: evaluation skills per evaluation (METRA: 48).
    :param log_dir: where the figures, videos and ``evaluations.jsonl`` go (created if missing).
    :param layout: where position and pitch lie in the raw state; looked up for registered ids.
    :param region: a vectorised predicate on cell centres (e.g. ``lambda c: c[:, 1] > 0``: the
        north); gives ``region_share`` and ``safe_state_coverage``.
    :param video_freq: env steps between videos (multiples of it, as ``eval_freq``); 0 for none.
    :param video_skills: skills in each video.
    :param video_env: what renders the videos: an env id, :class:`EnvSpec` or factory (see
        :func:`sb3_fog.evaluation.video.record_skill_video`); by default the eval env's base env with its
        time limit, made with ``render_mode="rgb_array"``.
    :param video_suffix: ``".mp4"`` (needs imageio-ffmpeg, the ``report`` extra; without it: ``".gif"``,
        with a warning) or ``".gif"``.
    :param render_kwargs: ``gym.make`` arguments of the render env (default 160 x 120 frames).
    :param deterministic: evaluate the policy's mean actions (METRA's evaluation).
    :param seed: seed of the evaluation skills and of the episode resets.
    :param verbose: 1 prints the metrics of each evaluation.
    """

    def __init__(
        self,
        eval_env: gym.Env,
        eval_freq: int = 10_000,
        n_skills: int = 48,
        log_dir: str | Path = "skill_evaluations",
        layout: StateLayout | None = None,
        region: Region | None = None,
        video_freq: int = 0,
        video_skills: int = 4,
        video_env: EnvSource | None = None,
        video_suffix: str = ".mp4",
        render_kwargs: dict[str, Any] | None = None,
        deterministic: bool = True,
        seed: int = 0,
        verbose: int = 0,
    ) -> None:
        super().__init__(verbose=verbose)
        if eval_freq < 1 or n_skills < 1:
            raise ValueError(f"eval_freq and n_skills must be >= 1, got {eval_freq} and {n_skills}")
        if video_freq < 0 or video_skills < 1:
            raise ValueError(f"need video_freq >= 0 and video_skills >= 1, got {video_freq} and {video_skills}")
        if video_suffix not in VIDEO_SUFFIXES:
            raise ValueError(f"video_suffix must be one of {VIDEO_SUFFIXES}, got {video_suffix!r}")
        if video_freq and video_suffix == ".mp4" and not available("imageio_ffmpeg"):
            # told now, not by the first video hours into the run
            warnings.warn(f"{MissingExtra('mp4 videos', 'imageio_ffmpeg')}; writing .gif videos instead", stacklevel=2)
            video_suffix = ".gif"
        if not is_skill_env(eval_env):
            raise TypeError("eval_env must be wrapped in sb3_fog.SkillEnv or sb3_fog.FoGWrapper (it fixes the skills)")
        self.eval_env = eval_env
        self.eval_freq = eval_freq
        self.n_skills = n_skills
        self.log_dir = Path(log_dir)
        self.layout = layout or layout_of(eval_env)
        self.region = region
        self.video_freq = video_freq
        self.video_skills = video_skills
        self.video_env = video_env
        self.video_suffix = video_suffix
        self.render_kwargs = render_kwargs
        self.deterministic = deterministic
        self.seed = seed
        self.last_evaluation: SkillEvaluation | None = None
        self._last_eval_step = 0
        self._last_video_step = 0

    def _init_callback(self) -> None:
        self.log_dir.mkdir(parents=True, exist_ok=True)
        model_skills = getattr(self.model, "skill_space", None)
        env_skills = skill_space_of(self.eval_env)
        if model_skills is not None and model_skills != env_skills:
            raise ValueError(f"the eval env's skills {env_skills} differ from the model's {model_skills}")
        check_same_state_normalization(self.model, self.eval_env)
        # Rollouts ignore rewards: spare the eval env's phi its online updates.
        pass_task_reward(self.eval_env)
        # The model's counter: SB3 sets the callback's own num_timesteps only from the first step on.
        # A run continued with learn(..., reset_num_timesteps=False) keeps the schedule of step 0.
        self._last_eval_step = self._last_video_step = self.model.num_timesteps

    def _on_step(self) -> bool:
        if _passed_multiple(self._last_eval_step, self.num_timesteps, self.eval_freq):
            self._last_eval_step = self.num_timesteps
            self.evaluate()
        if self.video_freq > 0 and _passed_multiple(self._last_video_step, self.num_timesteps, self.video_freq):
            self._last_video_step = self.num_timesteps
            self.record_video()
        return True

    def evaluate(self) -> SkillEvaluation:
        """Evaluate now: log the metrics and figure, and append them to ``evaluations.jsonl``."""
        evaluation = evaluate_skills(
            self.model,
            self.eval_env,
            n_skills=self.n_skills,
            layout=self.layout,
            region=self.region,
            deterministic=self.deterministic,
            seed=self.seed,
            safe_region=self.region,
        )
        self.last_evaluation = evaluation
        metrics = evaluation.metrics()
        for key, value in metrics.items():
            self.logger.record(f"eval/{key}", value)
        figure_path = self.log_dir / f"skills_{self.num_timesteps}.png"
        figure = plot_skill_trajectories(
            evaluation, self.layout, path=figure_path, title=f"{self.num_timesteps:,} steps: {evaluation_summary(evaluation)}"
        )
        self.logger.record("eval/skills", Figure(figure, close=True), exclude=_FIGURE_EXCLUDE)
        with open(self.log_dir / "evaluations.jsonl", "a", encoding="utf-8") as file:
            line = {"timesteps": self.num_timesteps, **metrics, **evaluation.per_trajectory(), "figure": figure_path.name}
            file.write(json.dumps(line) + "\n")
        if self.verbose >= 1:
            print(f"Skill evaluation at {self.num_timesteps} steps: " + ", ".join(f"{k}={v:.4g}" for k, v in metrics.items()))
        # Write now, at this step (as SB3's EvalCallback does), not at the next log interval.
        self.logger.record("time/total_timesteps", self.num_timesteps, exclude="tensorboard")
        self.logger.dump(self.num_timesteps)
        return evaluation

    def record_video(self) -> Path | None:
        """Write a video of the first ``video_skills`` evaluation skills; ``None`` if the env cannot render."""
        skill_space = skill_space_of(self.eval_env)
        skills = skill_space.evaluation_skills(self.n_skills, np.random.default_rng(self.seed))[: self.video_skills]
        path = self.log_dir / f"skills_{self.num_timesteps}{self.video_suffix}"
        try:
            source = self.video_env if self.video_env is not None else render_spec_of(self.eval_env)
            record_skill_video(
                self.model,
                source,
                skills,
                path,
                max_skills=self.video_skills,
                render_kwargs=self.render_kwargs,
                skill_space=skill_space,
                deterministic=self.deterministic,
                seed=self.seed,
                state_normalization=state_normalization_of(self.eval_env),  # as the evaluation feeds the policy
            )
        except RenderingUnavailable as error:
            # Not fatal: training goes on without videos.
            warnings.warn(f"SkillEvaluationCallback: no skill videos, the env cannot render: {error}", stacklevel=2)
            self.video_freq = 0
            return None
        if self.verbose >= 1:
            print(f"Skill video written to {path}")
        return path
