"""A replay buffer that stores each transition's score f(s'); rewards are relabelled at sample time."""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import ReplayBuffer
from stable_baselines3.common.vec_env import VecNormalize


class SkillReplayBufferSamples(NamedTuple):
    """SB3's replay samples plus the stored score of each transition (shape ``(B, 1)``)."""

    observations: th.Tensor
    actions: th.Tensor
    next_observations: th.Tensor
    dones: th.Tensor
    rewards: th.Tensor
    scores: th.Tensor
    discounts: th.Tensor | None = None


class SkillReplayBuffer(ReplayBuffer):
    """SB3's ``ReplayBuffer`` that also keeps ``info["score"]`` of every transition.

    The reward the env returned is stored but never used for learning: :class:`sb3_fog.FoG`
    recomputes ``f(s') (phi(s') - phi(s))^T z`` for every minibatch with the current phi (METRA
    relabels the same way), using the score stored here. Transitions whose info has no score (an env
    without a score) get 1, which makes FoG's reward METRA's.

    Parameters are those of SB3's ``ReplayBuffer``.
    """

    def __init__(
        self,
        buffer_size: int,
        observation_space: spaces.Space,
        action_space: spaces.Space,
        device: th.device | str = "auto",
        n_envs: int = 1,
        optimize_memory_usage: bool = False,
        handle_timeout_termination: bool = True,
    ) -> None:
        super().__init__(
            buffer_size,
            observation_space,
            action_space,
            device=device,
            n_envs=n_envs,
            optimize_memory_usage=optimize_memory_usage,
            handle_timeout_termination=handle_timeout_termination,
        )
        self.scores = np.ones((self.buffer_size, self.n_envs), dtype=np.float32)

    def add(
        self,
        obs: np.ndarray,
        next_obs: np.ndarray,
        action: np.ndarray,
        reward: np.ndarray,
        done: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        # Written before super().add() advances self.pos.
        self.scores[self.pos] = np.array([info.get("score", 1.0) for info in infos], dtype=np.float32)
        super().add(obs, next_obs, action, reward, done, infos)

    def _get_samples(self, batch_inds: np.ndarray, env: VecNormalize | None = None) -> SkillReplayBufferSamples:  # type: ignore[override]
        # SB3 draws the env indices inside its _get_samples, so the scores could not be matched to
        # them after a call to super(): draw (index, env) pairs once here for every field.
        env_indices = np.random.randint(0, high=self.n_envs, size=(len(batch_inds),))
        if self.optimize_memory_usage:
            next_obs = self.observations[(batch_inds + 1) % self.buffer_size, env_indices, :]
        else:
            next_obs = self.next_observations[batch_inds, env_indices, :]
        timeouts = self.timeouts[batch_inds, env_indices]
        data = (
            self._normalize_obs(self.observations[batch_inds, env_indices, :], env),
            self.actions[batch_inds, env_indices, :],
            self._normalize_obs(next_obs, env),
            (self.dones[batch_inds, env_indices] * (1 - timeouts)).reshape(-1, 1),
            self._normalize_reward(self.rewards[batch_inds, env_indices].reshape(-1, 1), env),
            self.scores[batch_inds, env_indices].reshape(-1, 1),
        )
        return SkillReplayBufferSamples(*tuple(map(self.to_torch, data)))
