"""Score the states of all envs of a VecEnv in one batch (for expensive scores such as CLIP)."""

from __future__ import annotations

import numpy as np
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper
from stable_baselines3.common.vec_env.base_vec_env import VecEnvStepReturn

from sb3_fog.info_keys import RAW_OBSERVATION, SCORE
from sb3_fog.scores.base import Score, checked_scores
from sb3_fog.wrappers.state_scoring import adapted_score, checked_stride


class VecStateScoring(VecEnvWrapper):
    """The vectorised :class:`~sb3_fog.wrappers.StateScoring`: one score call per step for all envs.

    Every env's reached state ``info["state"]`` (put there by
    :class:`~sb3_fog.wrappers.SkillObservation`, inside :class:`sb3_fog.FoGWrapper`) is scored every
    ``score_every``-th step of its own episode and the score held for the N-1 steps after; the states
    due at a step are scored together in one batch, so a CLIP model sees ``n_envs`` frames per call
    instead of one. The score goes into ``info["score"]``, where :class:`sb3_fog.FoG`'s buffer
    reads it. Use it with ``FoG``/``METRA`` (which relabel rewards); stock SAC would not see it in its
    rewards, because the gym-level wrapper computes those before this wrapper runs.

    Example::

        >>> import gymnasium as gym
        >>> from stable_baselines3.common.vec_env import DummyVecEnv
        >>> from sb3_fog import FoGWrapper
        >>> from sb3_fog.scores import point_north
        >>> venv = DummyVecEnv([lambda: FoGWrapper(gym.make("sb3_fog/PointNav-v0"))] * 4)
        >>> venv = VecStateScoring(venv, point_north(), score_every=10)
        >>> _ = venv.reset()
        >>> _, _, _, infos = venv.step(np.zeros((4, 2), dtype=np.float32))
        >>> sorted(set(info["score"] for info in infos)) in ([0.0], [1.0], [0.0, 1.0])
        True

    :param venv: a VecEnv of FoGWrapper-wrapped envs (built without a score of their own).
    :param score: the score (a ready score adapts to the envs' layout, or refuses it, as in
        :class:`~sb3_fog.wrappers.StateScoring`).
    :param score_every: N, the stride between scored states of one env.
    :param score_key: score ``info[score_key]`` instead of the raw observation (e.g. ``"frames"``
        for camera frames beside a state observation); ``None``: the raw observation, as in
        :class:`~sb3_fog.wrappers.StateScoring`.
    """

    def __init__(self, venv: VecEnv, score: Score, score_every: int = 1, score_key: str | None = None) -> None:
        super().__init__(venv)
        self.score_key = score_key
        # SkillObservation puts the raw observation in info["state"]: the batch is read from info.
        self._info_key = RAW_OBSERVATION if score_key is None else score_key
        self.score_every = checked_stride(score, score_every)
        self.score = self._adapted(score)
        self._steps = np.zeros(self.num_envs, dtype=np.int64)
        self._held = np.ones(self.num_envs, dtype=np.float32)

    def _adapted(self, score: Score) -> Score:
        # A ready score reads the first env's layout (FoGWrapper tells it: a small object crosses the pipe).
        if not self.venv.has_attr("state_coordinates"):
            return score  # not FoGWrapper envs: step() says what is missing
        return adapted_score(score, self.venv.env_method("state_coordinates", self.score_key, indices=[0])[0])

    def reset(self) -> np.ndarray:
        self._steps[:] = 0
        return self.venv.reset()

    def step_wait(self) -> VecEnvStepReturn:
        obs, rewards, dones, infos = self.venv.step_wait()
        due = np.flatnonzero(self._steps % self.score_every == 0)
        if len(due):
            try:
                states = np.stack([infos[i][self._info_key] for i in due])
            except KeyError as error:
                raise KeyError(
                    f"VecStateScoring reads info[{self._info_key!r}]: wrap each env in sb3_fog.FoGWrapper"
                    + ("" if self.score_key is None else f" around an env that puts {self.score_key!r} in info")
                ) from error
            self._held[due] = checked_scores(self.score, states)
        for i, info in enumerate(infos):
            info[SCORE] = float(self._held[i])
        # a finished episode restarts its stride (the VecEnv has already reset it)
        self._steps = np.where(dones, 0, self._steps + 1)
        return obs, rewards, dones, infos
