"""What the maintained benchmarks share: the HalfCheetah model they time, the machine they ran on,
interleaved chunk timing, and the results file.

The scripts beside this file import it (``python benchmarks/x.py`` puts ``benchmarks/`` first on
``sys.path``); no script imports another script. The model is built with sb3_fog's public API
(:class:`sb3_fog.METRA`, :class:`sb3_fog.FoG`, :class:`sb3_fog.FoGWrapper`), not through the
experiment configs (:mod:`sb3_fog.experiments.builders`), on purpose: the bit-identity and
before/after timings run the same call against an older sb3_fog checkout on ``PYTHONPATH``
(``parameter_hash.py``, ``official_comparison.py --before``), and a config key that checkout lacks
would refuse the run. Keyword arguments that older code does not know (``bf16_matmuls``,
``intrinsic_reward``, fused Adam's flag) are passed only when asked for.
"""

from __future__ import annotations

import json
import os
import platform
import statistics
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import torch as th
from stable_baselines3 import SAC
from stable_baselines3.common.env_util import make_vec_env

from sb3_fog import METRA, FoG, FoGWrapper
from sb3_fog.envs import HALFCHEETAH_ID
from sb3_fog.scores import halfcheetah_front_tip_upright

if TYPE_CHECKING:
    from sb3_fog.scores import Score

__all__ = [
    "EPISODE",
    "EPOCH",
    "RESULTS",
    "TRAJECTORIES",
    "build_halfcheetah",
    "build_timing_model",
    "cpu_model",
    "load_average",
    "learn_chunk",
    "machine",
    "median_rates",
    "timed_chunks",
    "write_json",
]

#: Where the results files go (``benchmarks/results/``).
RESULTS = Path(__file__).resolve().parent / "results"
#: METRA's epoch on HalfCheetah: 8 trajectories of 200 steps, then 50 gradient steps.
EPISODE = 200
TRAJECTORIES = 8
EPOCH = EPISODE * TRAJECTORIES


def build_halfcheetah(
    method: str,
    width: int,
    *,
    n_envs: int = 1,
    vectorize: bool | None = None,
    vec_seed: int | None = None,
    skill_dim: int = 16,
    score: Score | None = None,
    score_every: int = 1,
    state_normalization: str | None = None,
    intrinsic_reward: bool = True,
    learning_starts: int = EPOCH,
    seed: int = 0,
    bf16: bool = False,
    plain_adam: bool = False,
) -> METRA | FoG | SAC:
    """METRA, FoG or stock SB3 SAC on ``sb3_fog/HalfCheetah-v0`` at METRA's schedule.

    Actor, critics and phi are 2 x ``width``; batch 256, 50 gradient steps, Adam 1e-4 (METRA's
    defaults, passed explicitly because SAC's differ). ``n_envs`` envs step the epoch's 8
    trajectories together (``train_freq = (1600 / n_envs, "step")``); one env runs them one after
    the other (``(8, "episode")``).

    :param method: ``metra``, ``fog`` or ``sac`` (SAC on the raw env, no skills, no wrapper).
    :param vectorize: put the envs in a DummyVecEnv; ``None``: only when ``n_envs > 1``.
    :param vec_seed: ``make_vec_env``'s seed (``None``: not passed).
    :param score: FoG's score (FoG needs one; METRA's wrapper gets it too when given).
    :param score_every: the wrapper's ``score_every`` (passed only when not 1).
    :param state_normalization: the wrapper's ``state_normalization`` (``"preset"``; passed only when given).
    :param intrinsic_reward: ``False`` passes ``intrinsic_reward=False`` to the wrapper.
    :param bf16: ``policy_kwargs={"bf16_matmuls": True}``.
    :param plain_adam: fused Adam off for the policy and phi (the one change that rounds differently).
    """
    if method not in ("metra", "fog", "sac"):
        raise ValueError(f"method must be metra, fog or sac, got {method!r}")
    if method == "fog" and score is None:
        raise ValueError("FoG needs a score")
    policy_kwargs: dict[str, Any] = {"net_arch": [width, width]}
    if bf16:
        policy_kwargs["bf16_matmuls"] = True
    if plain_adam:
        policy_kwargs["optimizer_kwargs"] = {"fused": False}  # also accepted by code without fused Adam
    vectorize = n_envs > 1 if vectorize is None else vectorize
    train_freq = (EPOCH // n_envs, "step") if n_envs > 1 else (TRAJECTORIES, "episode")
    schedule: dict[str, Any] = {
        "learning_starts": learning_starts,
        "batch_size": 256,
        "train_freq": train_freq,
        "gradient_steps": 50,
        "learning_rate": 1e-4,
        "seed": seed,
        "device": "cpu",
        "policy_kwargs": policy_kwargs,
    }

    if method == "sac":

        def make() -> gym.Env:
            return gym.make(HALFCHEETAH_ID)
    else:
        wrapper_kwargs: dict[str, Any] = {"skill_dim": skill_dim, "score": score}
        if score_every != 1:
            wrapper_kwargs["score_every"] = score_every
        if state_normalization is not None:
            wrapper_kwargs["state_normalization"] = state_normalization
        if not intrinsic_reward:
            wrapper_kwargs["intrinsic_reward"] = False

        def make() -> gym.Env:
            return FoGWrapper(gym.make(HALFCHEETAH_ID), **wrapper_kwargs)

    vec_kwargs = {} if vec_seed is None else {"seed": vec_seed}
    env = make_vec_env(make, n_envs=n_envs, **vec_kwargs) if vectorize else make()
    if method == "sac":
        return SAC("MlpPolicy", env, **schedule)
    algorithm = FoG if method == "fog" else METRA
    model = algorithm("MlpPolicy", env, phi_net_arch=(width, width), **schedule)
    if plain_adam:
        for group in model.phi.optimizer.param_groups:  # read at every step, also by older code
            group["fused"] = False
    return model


def build_timing_model(
    method: str,
    width: int,
    n_envs: int,
    seed: int,
    learning_starts: int = 10_000,
    bf16: bool = False,
    plain_adam: bool = False,
) -> METRA | FoG:
    """The model the step timings and the bit-identity check use: METRA, or FoG with the paper's
    HalfCheetah score at N = 2; 16-D skills, preset state normalisation (``metra_epoch_timing.py``,
    ``parameter_hash.py``, ``step_floor.py``)."""
    score = halfcheetah_front_tip_upright() if method == "fog" else None
    return build_halfcheetah(
        method,
        width,
        n_envs=n_envs,
        skill_dim=16,
        score=score,
        score_every=2,
        state_normalization="preset",
        learning_starts=learning_starts,
        seed=seed,
        bf16=bf16,
        plain_adam=plain_adam,
    )


def cpu_model() -> str:
    """``lscpu``'s model line, as the run folders name a CPU (:func:`sb3_fog.evaluation.reevaluation.cpu_model`).

    An older sb3_fog on ``PYTHONPATH`` (the before side of a comparison) may lack that function:
    then the platform's processor name.
    """
    try:
        from sb3_fog.evaluation.reevaluation import cpu_model as library_cpu_model
    except ImportError:
        return platform.processor() or platform.machine() or "unknown CPU"
    return library_cpu_model()


def load_average() -> float | None:
    """The 1-minute load average (``None`` where the system has none)."""
    try:
        return os.getloadavg()[0]
    except (AttributeError, OSError):
        return None


def machine(threads: int | None = None) -> dict[str, Any]:
    """The host a result was measured on: ``lscpu``'s model line, torch's version and threads, the load."""
    return {
        "cpu": cpu_model(),
        "torch": th.__version__,
        "torch_threads": th.get_num_threads() if threads is None else threads,
        "load_average": load_average(),
        "date": time.strftime("%Y-%m-%d"),
    }


def timed_chunks(runs: Mapping[str, Callable[[], float]], repeats: int) -> dict[str, list[float]]:
    """Call every run in turn, ``repeats`` rounds, so that a drifting machine hits all alike.

    Each run does one chunk of work and returns how many units it did (env steps, say); the result
    is, per run, the units per second of each chunk.
    """
    rates: dict[str, list[float]] = {name: [] for name in runs}
    for _ in range(repeats):
        for name, run in runs.items():
            start = time.perf_counter()
            units = run()
            rates[name].append(units / (time.perf_counter() - start))
    return rates


def learn_chunk(model: Any, steps: int) -> Callable[[], float]:
    """A run for :func:`timed_chunks`: ``model.learn(steps)`` on from where it stopped; the units are env steps."""

    def run() -> float:
        start_steps = model.num_timesteps
        model.learn(steps, reset_num_timesteps=False)
        return model.num_timesteps - start_steps

    return run


def median_rates(rates: Mapping[str, Sequence[float]]) -> dict[str, float]:
    """The median chunk of each run."""
    return {name: float(statistics.median(values)) for name, values in rates.items()}


def write_json(path: str | Path, data: Any) -> Path:
    """Write a results file (folders made as needed, 2-space indent) and say where."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2) + "\n")
    print(f"wrote {path}", flush=True)
    return path
