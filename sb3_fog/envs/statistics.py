"""Fixed per-dimension state statistics, as METRA normalises its state observations.

METRA feeds the policy, the critics and phi ``(s - mean) / std`` with statistics fixed before
training (its "preset" normaliser), taken from random-action rollouts. :data:`STATE_STATISTICS`
holds ours for the state envs, computed with :func:`compute_state_statistics` (10,000 random
rollouts of 50 steps each, no early termination, seed 0)::

    python -m sb3_fog.envs.statistics sb3_fog/HalfCheetah-v0 sb3_fog/Ant-v0

Scores and metrics never see these: they read the raw state in ``info["state"]``.
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import gymnasium as gym
import numpy as np


@dataclass(frozen=True)
class StateStatistics:
    """The mean and standard deviation of each state dimension.

    :param mean: per-dimension mean.
    :param std: per-dimension standard deviation (all > 0).
    """

    mean: tuple[float, ...]
    std: tuple[float, ...]

    def __post_init__(self) -> None:
        if len(self.mean) != len(self.std):
            raise ValueError(f"mean has {len(self.mean)} dims but std has {len(self.std)}")
        if not all(np.isfinite(self.mean)) or not all(np.isfinite(self.std)) or min(self.std, default=1.0) <= 0:
            raise ValueError("state statistics must be finite with std > 0")

    @property
    def dim(self) -> int:
        return len(self.mean)

    @cached_property
    def _arrays(self) -> tuple[np.ndarray, np.ndarray]:
        # float32, built once: normalize runs on every env step
        return np.asarray(self.mean, dtype=np.float32), np.asarray(self.std, dtype=np.float32)

    def normalize(self, states: np.ndarray) -> np.ndarray:
        """``(states - mean) / std`` over the last axis, as float32 (a state or a batch)."""
        mean, std = self._arrays
        return (np.asarray(states, dtype=np.float32) - mean) / std


#: Per-env statistics (see the module docstring for how they were computed).
STATE_STATISTICS: dict[str, StateStatistics] = {
    "sb3_fog/HalfCheetah-v0": StateStatistics(
        mean=(-0.0670323, -0.0865764, 0.0922945, 0.00936196, 0.0283266, -0.00816951, 0.0127992, -0.0562473, -0.0483318, -0.0668259, -0.0509105, 0.0470014, 0.0239111, -0.0492569, 0.0302808, 0.00883365, 0.0106658, -0.00894778),
        std=(0.405932, 0.0763527, 0.247846, 0.25057, 0.270252, 0.262347, 0.321702, 0.291813, 0.277742, 0.735417, 0.775692, 1.58038, 5.51831, 6.67654, 6.83573, 6.27113, 6.43063, 5.9447),
    ),
    "sb3_fog/Ant-v0": StateStatistics(
        mean=(-0.000746441, 0.00561537, 0.712546, 0.83879, 0.000168091, -0.00245925, 0.00193577, 0.00021574, 0.857371, 0.000149219, -0.858708, -0.000539069, -0.857354, 0.00102852, 0.857768, 0.000979543, 0.00100167, -0.0214121, -0.000881251, -0.00502848, 2.85093e-05, -0.000903797, 0.272675, 0.000464674, -0.271933, -0.000940137, -0.2714, 0.000396003, 0.272258),
        std=(0.63942, 0.634101, 0.172382, 0.293053, 0.205694, 0.206823, 0.354513, 0.402419, 0.310931, 0.402709, 0.310716, 0.40255, 0.310548, 0.402445, 0.310619, 0.820851, 0.821008, 0.98089, 1.74253, 1.74849, 1.85933, 4.50808, 4.37603, 4.50468, 4.37162, 4.50743, 4.36931, 4.51608, 4.36707),
    ),
}
#: Same body and state layout as HalfCheetah-v0 (only the floor and the camera differ).
STATE_STATISTICS["sb3_fog/HalfCheetahFrames-v0"] = STATE_STATISTICS["sb3_fog/HalfCheetah-v0"]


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


def preset_statistics(env_id: str | None) -> StateStatistics:
    """The :data:`STATE_STATISTICS` entry of ``env_id``, or a ``KeyError`` naming the known ids."""
    if env_id not in STATE_STATISTICS:
        raise KeyError(
            f"no preset state statistics for env id {env_id!r} (known: {sorted(STATE_STATISTICS)}); pass "
            "StateStatistics(mean, std) yourself, e.g. from compute_state_statistics(env_id)"
        )
    return STATE_STATISTICS[env_id]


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
    parser = argparse.ArgumentParser(description="Print state statistics of random rollouts (for STATE_STATISTICS).")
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
