"""Fixed per-dimension state statistics, as METRA normalises its state observations: computing them
from random-action rollouts, finding those an env (or a VecEnv) normalises with, and comparing a
model's with an env's.

The preset statistics of each env id are in its record (:data:`sb3_fog.envs.records.ENV_RECORDS`);
:data:`STATE_STATISTICS` is a read-only view of them. Print the statistics of random rollouts::

    python -m sb3_fog.envs.statistics sb3_fog/HalfCheetah-v0 sb3_fog/Ant-v0
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np

# StateStatistics lives beside StateLayout, and the presets in the env records (which need both);
# both stay importable from here
from sb3_fog.envs.layout import StateStatistics
from sb3_fog.envs.records import STATE_STATISTICS, preset_statistics

__all__ = [
    "STATE_STATISTICS",
    "StateStatistics",
    "check_same_state_normalization",
    "compute_state_statistics",
    "preset_statistics",
    "state_normalization_of",
]


def state_normalization_of(env: Any) -> StateStatistics | None:
    """The fixed statistics a FoGWrapper-wrapped env (or a VecEnv of them) normalises states with, or ``None``."""
    if hasattr(env, "get_attr") and hasattr(env, "num_envs"):  # a SB3 VecEnv
        try:
            statistics = env.get_attr("state_normalization")
        except AttributeError:
            return None
        if any(entry != statistics[0] for entry in statistics):
            raise ValueError("all envs must normalise their states with the same statistics")
        return statistics[0]
    try:
        return env.get_wrapper_attr("state_normalization")
    except AttributeError:
        return None


def check_same_state_normalization(model: Any, env: Any) -> None:
    """Raise if ``env`` normalises states unlike the env ``model`` was trained on.

    The model's own record (:attr:`sb3_fog.FoG.state_normalization`) counts first; a stock SB3 model
    is compared with its training env when it has one. A preset-normalised policy fed raw states
    (or the reverse) acts on inputs it never saw, and its metrics would mean nothing.
    """
    if model is None:
        return
    if hasattr(model, "state_normalization"):
        expected = model.state_normalization
    else:
        training_env = model.get_env() if hasattr(model, "get_env") else None
        if training_env is None:
            return
        expected = state_normalization_of(training_env)
    actual = state_normalization_of(env)
    if actual != expected:
        def describe(statistics: StateStatistics | None) -> str:
            return "raw states" if statistics is None else f"states normalised with {statistics.dim}-dim fixed statistics"

        raise ValueError(
            f"the evaluation env feeds the policy {describe(actual)}, but the model was trained on {describe(expected)}: "
            "build it with the training env's FoGWrapper(state_normalization=...)"
        )


def compute_state_statistics(
    env_id: str,
    n_rollouts: int = 10_000,
    rollout_length: int = 50,
    seed: int = 0,
    min_std: float = 1e-6,
    make_kwargs: Mapping[str, Any] | None = None,
) -> StateStatistics:
    """Mean and std of the states of ``n_rollouts`` uniform-random rollouts of ``rollout_length`` steps.

    Rollouts restart at the end of an episode only when ``rollout_length`` is reached (an env that
    terminates earlier ends its rollout there). Reset states are included.

    :param env_id: a registered Gymnasium id with a flat Box observation.
    :param n_rollouts: the number of rollouts.
    :param rollout_length: steps per rollout.
    :param seed: seeds the env resets and the action sampling.
    :param min_std: floor for dimensions that never move (a constant dimension would divide by 0).
    :param make_kwargs: ``gym.make`` arguments (the env as it is trained, e.g. an experiment config's ``env.kwargs``).
    """
    env = gym.make(env_id, **(make_kwargs or {}))
    env.action_space.seed(seed)
    total = np.zeros(env.observation_space.shape, dtype=np.float64)
    total_sq = np.zeros_like(total)
    count = 0
    for rollout in range(n_rollouts):
        state, _ = env.reset(seed=seed * n_rollouts + rollout)
        for step in range(rollout_length + 1):
            state = np.asarray(state, dtype=np.float64)
            total += state
            total_sq += state**2
            count += 1
            if step == rollout_length:
                break
            state, _, terminated, truncated, _ = env.step(env.action_space.sample())
            if terminated or truncated:
                break
    env.close()
    mean = total / count
    std = np.sqrt(np.maximum(total_sq / count - mean**2, 0.0))
    return StateStatistics(tuple(float(v) for v in mean), tuple(float(max(v, min_std)) for v in std))


def _main() -> None:
    parser = argparse.ArgumentParser(description="Print state statistics of random rollouts (for an env's record, sb3_fog.envs.records).")
    parser.add_argument("env_ids", nargs="+")
    parser.add_argument("--rollouts", type=int, default=10_000)
    parser.add_argument("--length", type=int, default=50)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    # The ids are registered: importing this module ran sb3_fog.envs (its package) first.
    for env_id in args.env_ids:
        stats = compute_state_statistics(env_id, args.rollouts, args.length, args.seed)
        print(f'"{env_id}": StateStatistics(')
        print(f"    mean=({', '.join(f'{v:.6g}' for v in stats.mean)}),")
        print(f"    std=({', '.join(f'{v:.6g}' for v in stats.std)}),")
        print("),")


if __name__ == "__main__":
    _main()
