"""Factories from a validated config: the score, the training VecEnv, the evaluation env and the model."""

from __future__ import annotations

import copy
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv

from sb3_fog.evaluation.metrics import Region, named_region
from sb3_fog.experiments.config import ExperimentConfig
from sb3_fog.experiments.env_section import computed_settings, prepare_env, state_layout
from sb3_fog.experiments.registry import build_score, torch_module_class
from sb3_fog.registry import METHODS
from sb3_fog.scores import Score
from sb3_fog.skills import make_skill_space
from sb3_fog.wrappers import SkillEnv, SkillFreeObservation
from sb3_fog.wrappers.score_reward import ScoreReward
from sb3_fog.wrappers.vec_state_scoring import VecStateScoring

__all__ = [
    "SkillFreeObservation",
    "algo_kwargs_for",
    "build_eval_env",
    "build_model",
    "build_score",
    "build_train_env",
    "eval_region",
    "eval_seed",
    "load_model",
]


def _make_base(config: ExperimentConfig) -> gym.Env:
    # A SubprocVecEnv worker is a new process: its registries lack the user's id and layout.
    prepare_env(config.env)
    return gym.make(config.env.id, **config.env.kwargs)


def _statistics(config: ExperimentConfig) -> str | dict[str, Any] | None:
    """``env.state_normalization`` as SkillEnv takes it: ``preset``, ``{mean, std}`` or ``None``."""
    if computed_settings(config.env) is not None:
        raise ValueError(
            "env.state_normalization is 'computed': compute the statistics once first "
            "(sb3_fog.experiments.env_section.with_run_statistics, as train does), not in every env"
        )
    return config.env.state_normalization


def _skill_env_factory(config: ExperimentConfig, score: Score | None) -> Callable[[], gym.Env]:
    env = config.env

    def make() -> gym.Env:
        return SkillEnv(
            _make_base(config),
            skill_dim=env.skill_dim,
            discrete=env.discrete,
            unit_length=env.unit_length,
            score=score,
            score_every=env.score_every,
            score_key=env.score_key,
            state_normalization=_statistics(config),
        )  # the methods relabel every reward with their own phi: no reward layer, no phi here

    return make


def build_train_env(config: ExperimentConfig, score: Score | None, seed: int) -> VecEnv:
    """The training VecEnv: ``n_envs`` SkillEnvs (FR-SAC: ScoreRewards), each in a Monitor.

    With ``env.vec_scoring`` the score runs once per step on the states of all envs
    (:class:`sb3_fog.wrappers.VecStateScoring`) instead of inside each env; so does a score that
    :attr:`~sb3_fog.scores.Score.prefers_batches` (an LLM-written one: a worker round trip per call)
    for a skill method with several envs.

    :param config: a validated config, ``computed`` statistics replaced by numbers
        (:func:`~sb3_fog.experiments.env_section.with_run_statistics`).
    :param score: the built score (shared, so that a CLIP model is loaded once).
    :param seed: seed of the envs (env ``i`` resets with ``seed + i``).
    """
    env = config.env
    learns_skills = METHODS[config.method].learns_skills
    batched = env.vec_scoring or (score is not None and score.prefers_batches and learns_skills and env.n_envs > 1)
    if learns_skills:
        factory = _skill_env_factory(config, None if batched else score)
    else:
        assert score is not None  # validated: a method without skills (FR-SAC) is rewarded with the score

        def factory() -> gym.Env:
            return ScoreReward(_make_base(config), score, score_every=env.score_every)

    vec_env_cls = SubprocVecEnv if env.vec_env == "subproc" else DummyVecEnv
    venv = make_vec_env(factory, n_envs=env.n_envs, seed=seed, vec_env_cls=vec_env_cls)
    if batched and score is not None:
        venv = VecStateScoring(venv, score, score_every=env.score_every, score_key=env.score_key)
    return venv


def build_eval_env(config: ExperimentConfig, score: Score | None) -> gym.Env:
    """One :class:`~sb3_fog.wrappers.SkillEnv` for skill evaluation, with the model's skill space.

    FR-SAC's policy takes no skill: it gets a one-dimensional skill space, removed from its
    observations by :class:`SkillFreeObservation`.
    """
    env = config.env
    scoring = score if config.eval.with_score else None
    learns_skills = METHODS[config.method].learns_skills
    if learns_skills:
        skills = make_skill_space(env.skill_dim, env.discrete, env.unit_length)
    else:
        skills = make_skill_space(1)
    base = _make_base(config)
    # validation allows state_normalization for skill methods only
    wrapped: gym.Env = SkillEnv(
        base,
        skills=skills,
        score=scoring,
        score_every=env.score_every,
        score_key=env.score_key,
        state_normalization=_statistics(config),
    )
    if not learns_skills:
        wrapped = SkillFreeObservation(wrapped, base.observation_space)
    return wrapped


def eval_region(config: ExperimentConfig) -> Region | None:
    """The evaluation region's predicate, or ``None``."""
    return named_region(config.eval.region, state_layout(config.env)) if config.eval.region else None


def eval_seed(config: ExperimentConfig) -> int:
    """The seed of the evaluation skills: ``eval.seed``, or 1000 + the run's seed (apart from the training seeds)."""
    return config.eval.seed if config.eval.seed is not None else 1000 + config.seed


def algo_kwargs_for(config: ExperimentConfig) -> dict[str, Any]:
    """``algo_kwargs`` as the constructor takes them: YAML lists become the tuples SB3 expects.

    ``train_freq: [8, episode]`` must reach SB3 as a tuple (a list would be read as a number of
    steps); ``policy_kwargs.activation_fn: ReLU`` (or ``actor_activation_fn``) names a ``torch.nn`` class.
    """
    # A deep copy: SB3 writes into policy_kwargs (e.g. use_sde), which must not change the config.
    kwargs = copy.deepcopy(config.algo_kwargs)
    if isinstance(kwargs.get("train_freq"), list):
        kwargs["train_freq"] = tuple(kwargs["train_freq"])
    policy_kwargs = kwargs.get("policy_kwargs")
    if isinstance(policy_kwargs, dict):
        for key, value in policy_kwargs.items():
            # activation_fn, actor_activation_fn (MetraPolicy): "ReLU", "nn.ReLU" or "torch.nn.ReLU"
            if key.endswith("activation_fn") and isinstance(value, str):
                module = torch_module_class(value)
                if module is None:  # validate_config checks this first
                    raise ValueError(f"algo_kwargs.policy_kwargs.{key}: torch.nn has no module class {value!r}")
                policy_kwargs[key] = module
    return kwargs


def build_model(config: ExperimentConfig, env: VecEnv, tensorboard_log: str | Path | None) -> BaseAlgorithm:
    """A new model: ``METHODS[method].algorithm(policy, env, seed=..., tensorboard_log=..., **algo_kwargs)``."""
    cls = METHODS[config.method].algorithm
    return cls(
        config.policy,
        env,
        seed=config.seed,
        tensorboard_log=None if tensorboard_log is None else str(tensorboard_log),
        verbose=config.verbose,
        **algo_kwargs_for(config),
    )


def load_model(
    config: ExperimentConfig,
    model_path: str | Path,
    env: VecEnv,
    tensorboard_log: str | Path | None,
    replay_buffer_path: str | Path | None = None,
    seed: int | None = None,
) -> BaseAlgorithm:
    """A checkpointed model on ``env``, with its replay buffer, re-seeded with ``seed`` (if given).

    :param config: the run's config (the method and the device come from it).
    :param model_path: the checkpoint's ``.zip``.
    :param env: the training VecEnv.
    :param tensorboard_log: where TensorBoard logs go now (the run folder may have moved).
    :param replay_buffer_path: the checkpoint's buffer ``.pkl``.
    :param seed: seeds torch, numpy and the action space, so that the resumed session does not
        replay the random draws of the first one.
    """
    cls = METHODS[config.method].algorithm
    model = cls.load(
        model_path,
        env=env,
        device=config.algo_kwargs.get("device", "auto"),
        tensorboard_log=None if tensorboard_log is None else str(tensorboard_log),
        verbose=config.verbose,
    )
    if replay_buffer_path is not None:
        model.load_replay_buffer(replay_buffer_path)  # type: ignore[attr-defined]
    if seed is not None:
        model.set_random_seed(seed)
    return model
