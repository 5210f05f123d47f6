"""Roll out evaluation skills of a model in memory and measure them (METRA: 48 deterministic skills).

For saved model files (loading, the `sb3-fog eval` command line) see :mod:`sb3_fog.applications.saved_models`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

import gymnasium as gym
import numpy as np

from sb3_fog.envs import StateLayout, layout_of
from sb3_fog.envs.statistics import check_same_state_normalization
from sb3_fog.evaluation.metrics import (
    Region,
    flip_percentage,
    kitchen_task_coverage,
    max_abs_pitches,
    region_share,
    region_state_share,
    safe_state_coverage,
    state_coverage,
    upside_down_percentage,
)
from sb3_fog.info_keys import RAW_OBSERVATION, raw_observation_of, score_of, task_reward_of
from sb3_fog.phi import MetraPhi
from sb3_fog.phi_training import attach_phi
from sb3_fog.wrappers.access import computes_intrinsic_reward, set_skill, skill_space_of


class Predictor(Protocol):
    def predict(self, observation: np.ndarray, deterministic: bool = ...) -> tuple[np.ndarray, Any]: ...


@dataclass
class SkillTrajectory:
    """One evaluation rollout: the skill, the states the metrics read (start included), scores, task
    rewards, and (Franka Kitchen) the tasks achieved at any step."""

    skill: np.ndarray
    states: np.ndarray
    scores: np.ndarray
    task_rewards: np.ndarray
    tasks_achieved: set[str] = field(default_factory=set)


@dataclass
class SkillEvaluation:
    """Metrics of a set of evaluation rollouts (definitions in :mod:`sb3_fog.evaluation.metrics`)."""

    trajectories: list[SkillTrajectory]
    state_coverage: int
    flip_percentage: float | None
    region_share: float | None
    mean_score: float
    mean_episode_length: float
    extra: dict[str, float] = field(default_factory=dict)
    safe_state_coverage: int | None = None
    task_coverage: int | None = None
    #: percentage of all evaluation states upside down (envs with a pitch)
    upside_down_percentage: float | None = None
    #: share of all evaluation states (not cells) in the region
    region_state_share: float | None = None
    #: each trajectory's largest |pitch| in rad (envs with a pitch)
    max_abs_pitch: list[float] | None = None

    def metrics(self) -> dict[str, float]:
        """The scalar metrics (those the env has), as floats."""
        values: dict[str, float | None] = {
            "state_coverage": self.state_coverage,
            "flip_percentage": self.flip_percentage,
            "upside_down_percentage": self.upside_down_percentage,
            "mean_max_abs_pitch": float(np.mean(self.max_abs_pitch)) if self.max_abs_pitch else None,
            "region_share": self.region_share,
            "region_state_share": self.region_state_share,
            "safe_state_coverage": self.safe_state_coverage,
            "task_coverage": self.task_coverage,
            "mean_score": self.mean_score,
            "mean_episode_length": self.mean_episode_length,
        }
        return {key: float(value) for key, value in {**values, **self.extra}.items() if value is not None}

    def per_trajectory(self) -> dict[str, list[float]]:
        """Metrics with one value per evaluation trajectory (in skill order)."""
        return {"max_abs_pitch": self.max_abs_pitch} if self.max_abs_pitch is not None else {}


def use_model_phi(model: Any, env: gym.Env) -> None:
    """Let ``env``'s reward read ``model.phi``, frozen, if the model has one and the env computes a reward."""
    phi = getattr(model, "phi", None)
    if isinstance(phi, MetraPhi) and computes_intrinsic_reward(env):
        attach_phi(env, phi)


def rollout_skills(
    model: Predictor | None,
    env: gym.Env,
    skills: np.ndarray,
    deterministic: bool = True,
    seed: int = 0,
    state_key: str = RAW_OBSERVATION,
) -> list[SkillTrajectory]:
    """Run one episode per skill with the skill fixed (``model=None``: uniform random actions).

    :param model: anything with SB3's ``predict`` (a trained SAC / FoG), or ``None``.
    :param env: a :class:`sb3_fog.SkillEnv` (or :class:`sb3_fog.FoGWrapper`)-wrapped env (not vectorised).
    :param skills: shape ``(n, D)``.
    :param deterministic: use the policy's mean action (METRA's evaluation).
    :param seed: episode ``i`` is reset with seed ``seed + i``.
    :param state_key: the info key recorded as the trajectory's states (``"true_state"`` for pixel
        envs, so that frames are not kept).
    """
    skill_space_of(env)  # a clear error for an env that cannot fix skills
    action_rng = np.random.default_rng(seed)
    trajectories = []
    try:
        for index, skill in enumerate(skills):
            set_skill(env, skill)
            obs, info = env.reset(seed=seed + index)
            states, scores, rewards = [raw_observation_of(info, state_key)], [], []
            tasks = set(info.get("tasks_achieved", ()))
            done = False
            while not done:
                if model is None:
                    low, high = env.action_space.low, env.action_space.high
                    action = action_rng.uniform(low, high).astype(env.action_space.dtype)
                else:
                    action, _ = model.predict(obs, deterministic=deterministic)
                obs, _, terminated, truncated, info = env.step(action)
                states.append(raw_observation_of(info, state_key))
                scores.append(score_of(info))
                rewards.append(task_reward_of(info))
                tasks.update(info.get("tasks_achieved", ()))
                done = terminated or truncated
            trajectories.append(
                SkillTrajectory(np.asarray(skill), np.stack(states), np.asarray(scores), np.asarray(rewards), tasks)
            )
    finally:
        set_skill(env, None)
    return trajectories


def evaluate_skills(
    model: Predictor | None,
    env: gym.Env,
    n_skills: int = 48,
    layout: StateLayout | None = None,
    region: Region | None = None,
    deterministic: bool = True,
    seed: int = 0,
    safe_region: Region | None = None,
) -> SkillEvaluation:
    """Roll out ``n_skills`` evaluation skills and compute the metrics.

    Continuous skill spaces use ``n_skills`` fresh unit skills (drawn with ``seed``), discrete ones
    round-robin one-hots, as METRA evaluates.

    Example::

        >>> import gymnasium as gym
        >>> from sb3_fog import SkillEnv
        >>> env = SkillEnv(gym.make("sb3_fog/PointNav-v0"), skill_dim=2)
        >>> result = evaluate_skills(None, env, n_skills=4, region=lambda cells: cells[:, 1] > 0)
        >>> result.state_coverage > 0
        True

    :param model: the policy (``None``: uniform random actions, a baseline).
    :param env: a :class:`sb3_fog.SkillEnv` (or FoGWrapper)-wrapped env; it must normalise states as the model's training env did
        (``ValueError`` otherwise). If it computes FoG's reward and the model has a ``phi`` (a stock
        model trained with :class:`sb3_fog.PhiTrainingCallback`), it reads that phi, frozen.
    :param n_skills: number of evaluation skills (METRA: 48).
    :param layout: where position and pitch lie in the raw state; looked up for registered ids.
    :param region: a vectorised predicate on cell centres; gives :attr:`SkillEvaluation.region_share`.
    :param deterministic: mean actions.
    :param seed: seed of the skills and of the episode resets.
    :param safe_region: DoDont's safe region (a vectorised predicate on cell centres); gives
        :attr:`SkillEvaluation.safe_state_coverage`.
    """
    check_same_state_normalization(model, env)
    use_model_phi(model, env)
    layout = layout or layout_of(env)
    skills = skill_space_of(env).evaluation_skills(n_skills, np.random.default_rng(seed))
    trajectories = rollout_skills(model, env, skills, deterministic=deterministic, seed=seed, state_key=layout.state_key)
    positions = [t.states[:, list(layout.position_dims)] for t in trajectories]
    flips = upside_down = max_pitches = None
    if layout.pitch_dim is not None:
        pitches = [t.states[:, layout.pitch_dim] for t in trajectories]
        flips, upside_down, max_pitches = flip_percentage(pitches), upside_down_percentage(pitches), max_abs_pitches(pitches)
    return SkillEvaluation(
        trajectories=trajectories,
        state_coverage=state_coverage(positions),
        flip_percentage=flips,
        upside_down_percentage=upside_down,
        max_abs_pitch=max_pitches,
        region_share=region_share(positions, region) if region is not None else None,
        region_state_share=region_state_share(positions, region) if region is not None else None,
        safe_state_coverage=safe_state_coverage(positions, safe_region) if safe_region is not None else None,
        task_coverage=kitchen_task_coverage([t.tasks_achieved for t in trajectories]) if layout.counts_tasks else None,
        mean_score=float(np.mean(np.concatenate([t.scores for t in trajectories]))),
        mean_episode_length=float(np.mean([len(t.scores) for t in trajectories])),
    )


@dataclass
class Demonstration:
    """One recorded episode: its RGB frames and the env's score of each reached state."""

    frames: np.ndarray  #: ``(T + 1, H, W, 3)`` uint8, the start included
    scores: np.ndarray  #: ``(T,)``: the score of the state reached at each step (1 without a score)


def record_demonstrations(
    policy: Predictor | None,
    env: gym.Env,
    skills: np.ndarray,
    seed: int = 0,
    deterministic: bool = True,
    frames_key: str = "state",
    keep: str | None = None,
    max_episodes: int | None = None,
) -> list[Demonstration]:
    """Roll out ``policy`` (e.g. a trained FoG model; ``None``: random actions) once per skill on a
    FoGWrapper- or SkillEnv-wrapped env and return each episode's RGB frames ``(T + 1, H, W, 3)`` and scores.

    DoDont (:class:`sb3_fog.DoDont`) learns from 4 "do" and 4 "don't" videos; record each set with the skills (or models) that
    show it, or let the env's score pick them: with ``keep="desirable"`` only episodes whose every
    reached state scores > 0.5 are kept (e.g. never flipped), with ``keep="undesirable"`` only those
    with some state scoring <= 0.5; the kept episodes come most desirable (highest mean score) or
    most undesirable (lowest) first, so the ``max_episodes`` returned show the behaviour most clearly
    (a "don't" video that flips for its last few steps says little about flipping).

    :param frames_key: the info entry holding the frames: ``"state"`` for pixel envs (their
        observation), ``"frames"`` for :class:`sb3_fog.envs.pixel.StateWithFrames` (state policies).
    :param keep: ``None`` (every episode), ``"desirable"`` or ``"undesirable"`` (needs a score in the env).
    :param max_episodes: at most this many episodes are returned.
    """
    if keep not in (None, "desirable", "undesirable"):
        raise ValueError(f"keep must be None, 'desirable' or 'undesirable', got {keep!r}")
    if keep is not None and getattr(env, "score", None) is None:
        raise ValueError("keep needs an env with a score: FoGWrapper(..., score=...) judges the episodes")
    trajectories = rollout_skills(policy, env, skills, deterministic=deterministic, seed=seed, state_key=frames_key)
    if keep is not None:
        wanted = keep == "desirable"
        trajectories = [t for t in trajectories if bool((t.scores > 0.5).all()) == wanted]
        if not trajectories:
            raise ValueError(f"none of the {len(skills)} episodes was {keep}: try more skills or another policy")
        sign = -1.0 if wanted else 1.0  # a stable sort: ties keep the skills' order
        trajectories = sorted(trajectories, key=lambda t: sign * float(np.mean(t.scores)))
    trajectories = trajectories[:max_episodes]
    if trajectories[0].states.ndim != 4:
        raise ValueError(f"record_demonstrations needs frames: info[{frames_key!r}] must hold frames (H, W, 3k)")
    return [Demonstration(t.states[..., -3:], np.asarray(t.scores, dtype=np.float32)) for t in trajectories]
