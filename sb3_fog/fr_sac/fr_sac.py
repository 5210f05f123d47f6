"""FR-SAC: plain SAC rewarded with the foundation-model score (the paper's baseline)."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from stable_baselines3 import SAC
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import GymEnv

from sb3_fog.metra.policies import MetraCnnPolicy, MetraPolicy
from sb3_fog.wrappers.score_reward import ScoreReward


class FRSAC(SAC):
    """SAC on the score as reward, with METRA's networks and schedule (the paper reuses the FoG code
    with one skill, appendix "Baseline Details").

    The env must be wrapped in :class:`sb3_fog.wrappers.ScoreReward` (the paper: the softmax CLIP
    score, e.g. ``CLIPScore(..., mode="softmax")``); otherwise this is not FR-SAC and a ``TypeError``
    says so. Defaults are :class:`sb3_fog.METRA`'s, phi and its dual left out: METRA's networks (2 x
    1024, tanh actor; on pixels METRA's CNN in every network, ``"CnnPolicy"``), Adam 1e-4, batch
    256, alpha from 0.01 with target entropy -dim(A)/2, epochs of 8 trajectories then 50 gradient
    steps (pixels: pass METRA's 200), training from 10,000 transitions collected with the initial
    policy, and the last step of each trajectory stored as terminal (earlier defaults: CHANGELOG.md).

    Example::

        env = ScoreReward(gym.make("sb3_fog/PixelCheetah-v0"), CLIPScore(intention, mode="softmax"))
        FRSAC("CnnPolicy", env, gradient_steps=200).learn(400_000)

    :param policy: ``"MlpPolicy"`` for states, ``"CnnPolicy"`` for frames (both METRA's networks).
    :param train_freq: collect this much between trainings (METRA: 8 trajectories).
    :param gradient_steps: gradient steps per training (METRA: 50 for states, 200 for pixels).
    :param sample_policy_at_warmup: collect the transitions before ``learning_starts`` with the
        (initial) policy, as METRA does; ``False`` takes SB3's uniform random actions.
    :param terminal_on_timeout: store the last transition of a trajectory as terminal, no bootstrap
        (METRA's code); ``False`` treats time limits as SB3 does (bootstrap through them).
    Other parameters are SB3 ``SAC``'s, with METRA's defaults.
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {
        **SAC.policy_aliases,
        "MlpPolicy": MetraPolicy,
        "CnnPolicy": MetraCnnPolicy,
    }

    def __init__(
        self,
        policy: str | type[BasePolicy],
        env: GymEnv | str | None,
        learning_rate: float = 1e-4,
        learning_starts: int = 10_000,
        batch_size: int = 256,
        train_freq: int | tuple[int, str] = (8, "episode"),
        gradient_steps: int = 50,
        ent_coef: str | float = "auto_0.01",
        target_entropy: str | float = "metra",
        sample_policy_at_warmup: bool = True,
        terminal_on_timeout: bool = True,
        replay_buffer_kwargs: dict[str, Any] | None = None,
        _init_setup_model: bool = True,
        **kwargs: Any,
    ) -> None:
        # METRA's timeouts: SB3 bootstraps through a time limit unless the buffer ignores it
        buffer_kwargs = {"handle_timeout_termination": not terminal_on_timeout, **(replay_buffer_kwargs or {})}
        super().__init__(
            policy,
            env,
            learning_rate=learning_rate,
            learning_starts=learning_starts,  # type: ignore[arg-type]
            batch_size=batch_size,
            train_freq=train_freq,
            gradient_steps=gradient_steps,
            ent_coef=ent_coef,
            target_entropy=target_entropy,
            replay_buffer_kwargs=buffer_kwargs,
            _init_setup_model=False,
            **kwargs,
        )
        self.sample_policy_at_warmup = sample_policy_at_warmup
        self.terminal_on_timeout = terminal_on_timeout
        #: saved with the model, so that its file loads as FR-SAC (sb3_fog.applications.saved_models.load_model), not as SAC
        self.algorithm_name = type(self).__name__
        if self.env is not None and not all(self.env.env_is_wrapped(ScoreReward)):
            raise TypeError("FR-SAC trains on the score as reward: wrap the env in sb3_fog.wrappers.ScoreReward(env, score)")
        if _init_setup_model:
            self._setup_model()

    def _setup_model(self) -> None:
        if self.target_entropy == "metra":
            self.target_entropy = -float(np.prod(self.action_space.shape)) / 2  # type: ignore[arg-type]
        super()._setup_model()

    def _sample_action(self, learning_starts: int, action_noise: Any = None, n_envs: int = 1) -> tuple[np.ndarray, np.ndarray]:
        # SB3 takes uniform random actions until learning_starts; METRA samples its initial policy.
        return super()._sample_action(0 if self.sample_policy_at_warmup else learning_starts, action_noise, n_envs)
