"""FR-SAC: plain SAC rewarded with the foundation-model score (the paper's baseline)."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from stable_baselines3 import SAC
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.type_aliases import GymEnv

from sb3_fog.metra.policies import MetraPolicy
from sb3_fog.wrappers.score_reward import ScoreReward


class FRSAC(SAC):
    """SAC on the score as reward, with METRA's hyperparameters (the paper reuses the FoG code).

    The env must be wrapped in :class:`sb3_fog.wrappers.ScoreReward` (the paper: the softmax CLIP
    score, e.g. ``CLIPScore(..., mode="softmax")``); otherwise this is not FR-SAC and a ``TypeError``
    says so. Defaults: METRA's networks (2 x 1024, tanh actor), Adam 1e-4, batch 256, alpha from 0.01
    with target entropy -dim(A)/2, training from 10,000 transitions; SB3's usual one gradient step
    per env step (FR-SAC has no phi to train).

    Example::

        env = ScoreReward(gym.make("sb3_fog/PixelCheetah-v0"), CLIPScore(intention, mode="softmax"))
        FRSAC("CnnPolicy", env).learn(400_000)

    :param policy: ``"MlpPolicy"`` for states; pixel envs use SB3's ``"CnnPolicy"``.
    Other parameters are SB3 ``SAC``'s, with METRA's defaults.
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {**SAC.policy_aliases, "MlpPolicy": MetraPolicy}

    def __init__(
        self,
        policy: str | type[BasePolicy],
        env: GymEnv | str | None,
        learning_rate: float = 1e-4,
        learning_starts: int = 10_000,
        batch_size: int = 256,
        ent_coef: str | float = "auto_0.01",
        target_entropy: str | float = "metra",
        _init_setup_model: bool = True,
        **kwargs: Any,
    ) -> None:
        super().__init__(policy, env, learning_rate=learning_rate, learning_starts=learning_starts,  # type: ignore[arg-type]
                         batch_size=batch_size, ent_coef=ent_coef, target_entropy=target_entropy,
                         _init_setup_model=False, **kwargs)
        if self.env is not None and not all(self.env.env_is_wrapped(ScoreReward)):
            raise TypeError("FR-SAC trains on the score as reward: wrap the env in sb3_fog.wrappers.ScoreReward(env, score)")
        if _init_setup_model:
            self._setup_model()

    def _setup_model(self) -> None:
        if self.target_entropy == "metra":
            self.target_entropy = -float(np.prod(self.action_space.shape)) / 2  # type: ignore[arg-type]
        super()._setup_model()
