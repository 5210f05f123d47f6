"""A replay buffer that stores each transition's score f(s'); rewards are relabelled at sample time."""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3.common.buffers import BaseBuffer, ReplayBuffer
from stable_baselines3.common.vec_env import VecNormalize

from sb3_fog.info_keys import scores_of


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
    """SB3's ``ReplayBuffer`` that also keeps the score of every transition (``info["score"]``, :func:`sb3_fog.info_keys.score_of`).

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
        self.scores[self.pos] = scores_of(infos)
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


class SkillDictReplayBufferSamples(NamedTuple):
    """Samples of :class:`SkillDictReplayBuffer`: dict observations plus the stored scores."""

    observations: dict[str, th.Tensor]
    actions: th.Tensor
    next_observations: dict[str, th.Tensor]
    dones: th.Tensor
    rewards: th.Tensor
    scores: th.Tensor
    discounts: th.Tensor | None = None


class SkillDictReplayBuffer(BaseBuffer):
    """Replay buffer for ``{"pixels", "skill"}`` observations that stores each frame once.

    SB3's ``DictReplayBuffer`` keeps a second copy of every observation as the next observation,
    doubling the memory of uint8 frames. Here the next observation of transition ``t`` is read from
    slot ``t + 1``; only the last transition of an episode (whose next observation is the terminal
    one, while slot ``t + 1`` holds the next episode's first) keeps its next observation aside. Like
    :class:`SkillReplayBuffer` it stores each transition's score. Memory: one observation per
    transition, e.g. 300,000 transitions of 64x64x9 frames and a 4-D skill take 300,000 x
    (36,864 + 16) bytes = 11.1 GB of frames (SB3's ``DictReplayBuffer``: 22.1 GB); set
    ``buffer_size`` to fit the machine.

    On a GPU the observations can live in GPU memory (``observations_on_device``): a minibatch is
    then gathered there, and no frames cross from host to device in a gradient step (256 x 2 frames of
    36,864 bytes = 18.9 MB per step otherwise). ``"auto"`` does it when the device is CUDA and the
    observations take at most half of the GPU's free memory. Pickling (``save_replay_buffer``, the
    checkpoints) stores host copies, and loading puts them back on the device when there is one.

    :param observations_on_device: ``True``, ``False`` or ``"auto"`` (see above); ``True`` on a CPU
        device keeps them as CPU tensors (what the tests use).
    Other parameters are those of SB3's ``DictReplayBuffer`` (``optimize_memory_usage`` is implied).
    """

    def __init__(
        self,
        buffer_size: int,
        observation_space: spaces.Dict,
        action_space: spaces.Space,
        device: th.device | str = "auto",
        n_envs: int = 1,
        optimize_memory_usage: bool = True,
        handle_timeout_termination: bool = True,
        observations_on_device: bool | str = "auto",
    ) -> None:
        super().__init__(buffer_size, observation_space, action_space, device, n_envs=n_envs)
        if not isinstance(observation_space, spaces.Dict):
            raise TypeError(f"SkillDictReplayBuffer stores Dict observations, got {observation_space}")
        self.buffer_size = max(buffer_size // n_envs, 1)
        if self.buffer_size < 2:
            raise ValueError("SkillDictReplayBuffer needs room for at least 2 transitions per env")
        self.observations: dict[str, np.ndarray | th.Tensor] = {
            key: np.zeros((self.buffer_size, self.n_envs, *space.shape), dtype=space.dtype)
            for key, space in observation_space.spaces.items()
        }
        self.actions = np.zeros((self.buffer_size, self.n_envs, self.action_dim), dtype=np.float32)
        self.rewards = np.zeros((self.buffer_size, self.n_envs), dtype=np.float32)
        self.dones = np.zeros((self.buffer_size, self.n_envs), dtype=np.float32)
        self.timeouts = np.zeros((self.buffer_size, self.n_envs), dtype=np.float32)
        self.scores = np.ones((self.buffer_size, self.n_envs), dtype=np.float32)
        self.handle_timeout_termination = handle_timeout_termination
        #: (slot, env) -> the next observation of an episode's last transition
        self.final_next_observations: dict[tuple[int, int], dict[str, np.ndarray | th.Tensor]] = {}
        self.observations_on_device = False
        if self._wants_observations_on_device(observations_on_device):
            self._move_to_device()

    def _wants_observations_on_device(self, on_device: bool | str) -> bool:
        """Whether ``on_device`` asks for the observations on ``self.device`` ("auto": CUDA, and they fit)."""
        if on_device not in (True, False, "auto"):
            raise ValueError(f"observations_on_device must be True, False or 'auto', got {on_device!r}")
        if on_device != "auto":
            return bool(on_device)
        if self.device.type != "cuda":
            return False
        free, _ = th.cuda.mem_get_info(self.device)
        return sum(array.nbytes for array in self.observations.values()) <= free // 2

    @property
    def nbytes(self) -> int:
        """Bytes held by the arrays (observations stored once), host and device together."""
        observations = sum(array.nbytes for array in self.observations.values())
        return observations + sum(array.nbytes for array in (self.actions, self.rewards, self.dones, self.timeouts, self.scores))

    def __getstate__(self) -> dict[str, Any]:
        # Host copies: a pickle must load on a machine without this GPU.
        state = self.__dict__.copy()
        if self.observations_on_device:
            state["observations"] = {key: array.cpu().numpy() for key, array in self.observations.items()}
            state["final_next_observations"] = {
                slot: {key: value.cpu().numpy() for key, value in final.items()} for slot, final in self.final_next_observations.items()
            }
            state["device"] = th.device("cpu")
            state["observations_on_device"] = False
            state["_restore_on_device"] = str(self.device)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        saved_device = state.pop("_restore_on_device", None)
        state.setdefault("observations_on_device", False)  # pickled before the option existed
        self.__dict__.update(state)
        if saved_device is not None:
            self.device = th.device(saved_device) if saved_device == "cpu" or th.cuda.is_available() else th.device("cpu")
            self._move_to_device()

    def set_device(self, device: th.device | str) -> None:
        """Serve minibatches on ``device`` (a loaded buffer joins its model's device; observations kept
        on a device move with it)."""
        self.device = th.device(device)
        if self.observations_on_device:
            self._move_to_device()

    def _move_to_device(self) -> None:
        self.observations = {key: th.as_tensor(array).to(self.device) for key, array in self.observations.items()}
        self.final_next_observations = {
            slot: {key: th.as_tensor(value).to(self.device) for key, value in final.items()}
            for slot, final in self.final_next_observations.items()
        }
        self.observations_on_device = True

    def add(  # type: ignore[override]
        self,
        obs: dict[str, np.ndarray],
        next_obs: dict[str, np.ndarray],
        action: np.ndarray,
        reward: np.ndarray,
        done: np.ndarray,
        infos: list[dict[str, Any]],
    ) -> None:
        following = (self.pos + 1) % self.buffer_size
        store = self._on_device if self.observations_on_device else np.asarray
        for key, array in self.observations.items():
            array[self.pos] = store(np.asarray(obs[key]).reshape(array.shape[1:]))
            # provisional: the next add() writes the same values, unless an episode ended here
            array[following] = store(np.asarray(next_obs[key]).reshape(array.shape[1:]))
        for env_index in range(self.n_envs):
            self.final_next_observations.pop((self.pos, env_index), None)
            if done[env_index]:
                self.final_next_observations[(self.pos, env_index)] = {
                    key: store(np.array(next_obs[key][env_index])) for key in self.observations
                }
        self.actions[self.pos] = np.asarray(action).reshape((self.n_envs, self.action_dim))
        self.rewards[self.pos] = np.asarray(reward)
        self.dones[self.pos] = np.asarray(done)
        if self.handle_timeout_termination:
            self.timeouts[self.pos] = np.array([info.get("TimeLimit.truncated", False) for info in infos])
        self.scores[self.pos] = scores_of(infos)
        self.pos += 1
        if self.pos == self.buffer_size:
            self.full = True
            self.pos = 0

    def _on_device(self, array: np.ndarray) -> th.Tensor:
        return th.from_numpy(np.ascontiguousarray(array)).to(self.device)

    def sample(self, batch_size: int, env: VecNormalize | None = None) -> SkillDictReplayBufferSamples:  # type: ignore[override]
        # Slot self.pos holds only a provisional next observation, never a transition of its own.
        if self.full:
            batch_inds = (np.random.randint(1, self.buffer_size, size=batch_size) + self.pos) % self.buffer_size
        else:
            batch_inds = np.random.randint(0, self.pos, size=batch_size)
        return self._get_samples(batch_inds, env=env)

    def _get_samples(self, batch_inds: np.ndarray, env: VecNormalize | None = None) -> SkillDictReplayBufferSamples:  # type: ignore[override]
        env_indices = np.random.randint(0, high=self.n_envs, size=(len(batch_inds),))
        following = (batch_inds + 1) % self.buffer_size
        if self.observations_on_device:
            if env is not None:
                raise ValueError("observations kept on the device are not normalised by a VecNormalize; use observations_on_device=False")
            rows, columns = self._on_device(batch_inds), self._on_device(env_indices)
            observations = {key: array[rows, columns] for key, array in self.observations.items()}
            next_observations = {key: array[self._on_device(following), columns] for key, array in self.observations.items()}
        else:
            observations = {key: array[batch_inds, env_indices] for key, array in self.observations.items()}
            next_observations = {key: array[following, env_indices] for key, array in self.observations.items()}
        for row, slot in enumerate(zip(batch_inds.tolist(), env_indices.tolist())):
            final = self.final_next_observations.get(slot)
            if final is not None:
                for key in next_observations:
                    next_observations[key][row] = final[key]
        if not self.observations_on_device:
            observations = {key: self.to_torch(value) for key, value in self._normalize_obs(observations, env).items()}  # type: ignore[union-attr]
            next_observations = {key: self.to_torch(value) for key, value in self._normalize_obs(next_observations, env).items()}  # type: ignore[union-attr]
        timeouts = self.timeouts[batch_inds, env_indices]
        return SkillDictReplayBufferSamples(
            observations=observations,  # type: ignore[arg-type]
            actions=self.to_torch(self.actions[batch_inds, env_indices]),
            next_observations=next_observations,  # type: ignore[arg-type]
            dones=self.to_torch((self.dones[batch_inds, env_indices] * (1 - timeouts)).reshape(-1, 1)),
            rewards=self.to_torch(self._normalize_reward(self.rewards[batch_inds, env_indices].reshape(-1, 1), env)),
            scores=self.to_torch(self.scores[batch_inds, env_indices].reshape(-1, 1)),
        )
