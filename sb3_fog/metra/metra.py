"""METRA (Park et al., 2024): skill discovery with a temporal-distance phi, as a SB3 ``SAC`` subclass.

The whole algorithm lives here; :class:`sb3_fog.FoG` (METRA + a score), :class:`sb3_fog.LSD`,
:class:`sb3_fog.DIAYN` and :class:`sb3_fog.DoDont` subclass it and change what their papers change.
"""

from __future__ import annotations

import io
import math
import warnings
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any, ClassVar, TypeVar

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3 import SAC
from stable_baselines3.common.noise import ActionNoise
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.save_util import load_from_pkl
from stable_baselines3.common.type_aliases import GymEnv, Schedule, TrainFreq, TrainFrequencyUnit
from stable_baselines3.common.utils import update_learning_rate
from stable_baselines3.common.vec_env import VecEnv, VecNormalize, unwrap_vec_wrapper
from torch.nn import functional as F

from sb3_fog.buffers import SkillDictReplayBuffer, SkillDictReplayBufferSamples, SkillReplayBuffer, SkillReplayBufferSamples
from sb3_fog.envs.statistics import StateStatistics, state_normalization_of
from sb3_fog.metra.policies import MetraMultiInputPolicy, MetraPolicy, require_bf16
from sb3_fog.networks import METRA_CNN_CHANNELS
from sb3_fog.phi import MetraPhi
from sb3_fog.skills import SkillSpace
from sb3_fog.wrappers.access import pass_task_reward, skill_space_of
from sb3_fog.wrappers.skill_observation import split_skill

Samples = SkillReplayBufferSamples | SkillDictReplayBufferSamples

SelfMETRA = TypeVar("SelfMETRA", bound="METRA")


def polyak_update_all(params: list[th.Tensor], target_params: list[th.Tensor], tau: float) -> None:
    """SB3's ``polyak_update`` (``target = (1 - tau) target + tau param``, the same two operations, so the
    same bits) as two multi-tensor calls instead of a Python loop over the tensors."""
    if len(params) != len(target_params):
        raise ValueError(f"{len(params)} parameters but {len(target_params)} targets")
    if not params:
        return
    with th.no_grad():
        targets = [target.data for target in target_params]
        th._foreach_mul_(targets, 1 - tau)
        th._foreach_add_(targets, [param.data for param in params], alpha=tau)


@contextmanager
def frozen(parameters: list[th.nn.Parameter]) -> Iterator[None]:
    """Build the graph inside without gradients for ``parameters`` (their ``requires_grad`` is restored after)."""
    flags = [parameter.requires_grad for parameter in parameters]
    for parameter in parameters:
        parameter.requires_grad_(False)
    try:
        yield
    finally:
        for parameter, flag in zip(parameters, flags):
            parameter.requires_grad_(flag)



class METRA(SAC):
    """METRA (Park et al., 2024), as faithful to the official code; the base of FoG, LSD and DoDont.

    The policy is SAC on ``[s, z]``. Every gradient step (CleanRL-style, all in :meth:`train`):

    1. sample a minibatch (observations hold the skill; the buffer holds each transition's score);
    2. phi step on METRA's objective ``(phi(s') - phi(s))^T z + lambda * penalty`` (eq. 3; FoG
       re-weights the first term by f(s'), :meth:`phi_objective_weights`), then lambda step (eq. 4,
       :mod:`sb3_fog.phi`);
    3. relabel rewards with the UPDATED phi: ``r = f(s') (phi(s') - phi(s))^T z`` (eqs. 5-6; f = 1
       here, the score in FoG: :meth:`transition_scores`);
    4. twin-Q step, 5. actor step, 6. entropy-coefficient step, 7. Polyak update of the target Q.

    Any score the env's wrapper computes is ignored, so METRA and FoG can train on the same env.

    Pixel observations (SkillEnv's ``{"pixels", "skill"}``, ``"MultiInputPolicy"``) get METRA's CNN
    in every network (actor, each Q, phi) and a buffer that stores each frame once
    (:class:`sb3_fog.buffers.SkillDictReplayBuffer`); use ``gradient_steps=200`` and
    ``buffer_size=300_000`` there, as METRA does.

    Defaults are METRA's: Adam 1e-4 everywhere, batch 256, gamma 0.99, tau 5e-3, 2 x 1024 networks
    (tanh actor, ReLU critics and phi), SAC's entropy coefficient starting at 0.01 with target entropy ``-dim(A)/2``,
    epochs of 8 trajectories then 50 gradient steps, training from 10,000 transitions, lambda
    starting at 30 with slack 1e-3, the last step of each trajectory stored as terminal, and the
    warm-up transitions (before ``learning_starts``) collected with the initial policy, not with
    SB3's uniform random actions.

    Example::

        >>> import gymnasium as gym
        >>> from sb3_fog import METRA, SkillEnv
        >>> env = SkillEnv(gym.make("sb3_fog/PointNav-v0"), skill_dim=2)
        >>> model = METRA("MlpPolicy", env, learning_starts=200, policy_kwargs={"net_arch": [64, 64]},
        ...               phi_net_arch=(64, 64)).learn(800)

    :param policy: ``"MlpPolicy"`` (METRA's networks, flat states), ``"MultiInputPolicy"`` (pixels)
        or a ``SACPolicy`` class.
    :param env: a :class:`sb3_fog.SkillEnv`-wrapped env (or a VecEnv of them; a :class:`sb3_fog.FoGWrapper`
        works too, its reward switched off: the rewards are relabelled here).
    :param learning_rate: Adam learning rate of policy, Q, entropy coefficient, phi and lambda (METRA: 1e-4).
    :param buffer_size: replay buffer size (METRA: 1e6 for states).
    :param learning_starts: transitions collected before the first gradient step (METRA: 10,000).
    :param batch_size: minibatch size (METRA: 256).
    :param tau: Polyak coefficient (METRA: 5e-3).
    :param gamma: discount (METRA: 0.99).
    :param train_freq: collect this much between trainings (METRA: 8 trajectories). With a VecEnv of
        n envs, ``(k, "episode")`` becomes ``(ceil(k T / n), "step")`` for episodes of T steps (the
        envs' time limit; an error names the fix when they have none): 8 envs of 200 steps collect
        METRA's epoch as ``(200, "step")``.
    :param gradient_steps: gradient steps per training (METRA: 50 for states, 200 for pixels).
    :param ent_coef: entropy coefficient; ``"auto_0.01"`` learns it from 0.01 (METRA).
    :param target_entropy: ``"metra"`` for ``-dim(A)/2``, ``"auto"`` for SB3's ``-dim(A)``, or a float.
    :param target_update_interval: gradient steps between target updates.
    :param phi_net_arch: hidden widths of phi (METRA: 1024, 1024).
    :param phi_cnn_channels: the conv widths of phi's CNN on frames (METRA: 48, 96, 192, 384); the
        policy's are ``policy_kwargs={"features_extractor_kwargs": {"channels": ...}}``.
    :param bf16_cnns: run every CNN (the actor's, each Q's and phi's) under bf16 autocast, the MLPs on
        top and every loss in float32; for pixel observations, on a GPU or a CPU with bf16 instructions
        (refused elsewhere, and with flat states). ``policy_kwargs={"bf16_matmuls": True}`` does the
        same for the policy's MLPs.
    :param phi_learning_rate: learning rate of phi; ``None`` uses ``learning_rate``.
    :param dual_learning_rate: learning rate of log lambda; ``None`` uses ``learning_rate``.
    :param initial_lambda: lambda at the start (METRA: 30).
    :param dual_slack: slack epsilon of the temporal-distance constraint (METRA: 1e-3).
    :param sample_policy_at_warmup: collect the transitions before ``learning_starts`` with the
        (initial) policy, as METRA does; ``False`` takes SB3's uniform random actions.
    :param terminal_on_timeout: store the last transition of a trajectory as terminal, no bootstrap
        (METRA's code); ``False`` treats time limits as SB3 does (bootstrap through them).
    :param replay_buffer_kwargs: extra arguments of :class:`sb3_fog.buffers.SkillReplayBuffer`.
    :param action_noise: SB3's action noise, added to the policy's actions while collecting.
    :param n_steps: must be 1: rewards are relabelled per transition, which n-step returns do not allow.
    Other parameters are SB3 ``SAC``'s.
    """

    policy_aliases: ClassVar[dict[str, type[BasePolicy]]] = {
        "MlpPolicy": MetraPolicy,
        "MultiInputPolicy": MetraMultiInputPolicy,
    }
    #: the representation's class, built in :meth:`_setup_model` (with :meth:`_phi_kwargs` on top); DIAYN's differs
    phi_class: ClassVar[type[MetraPhi]] = MetraPhi

    def __init__(
        self,
        policy: str | type[MetraPolicy],
        env: GymEnv | str | None,
        learning_rate: float | Schedule = 1e-4,
        buffer_size: int = 1_000_000,
        learning_starts: int = 10_000,
        batch_size: int = 256,
        tau: float = 5e-3,
        gamma: float = 0.99,
        train_freq: int | tuple[int, str] = (8, "episode"),
        gradient_steps: int = 50,
        ent_coef: str | float = "auto_0.01",
        target_entropy: str | float = "metra",
        target_update_interval: int = 1,
        phi_net_arch: Sequence[int] = (1024, 1024),
        phi_cnn_channels: Sequence[int] = METRA_CNN_CHANNELS,
        bf16_cnns: bool = False,
        phi_learning_rate: float | None = None,
        dual_learning_rate: float | None = None,
        initial_lambda: float = 30.0,
        dual_slack: float = 1e-3,
        sample_policy_at_warmup: bool = True,
        terminal_on_timeout: bool = True,
        replay_buffer_kwargs: dict[str, Any] | None = None,
        optimize_memory_usage: bool = False,
        action_noise: ActionNoise | None = None,
        n_steps: int = 1,
        use_sde: bool = False,
        sde_sample_freq: int = -1,
        use_sde_at_warmup: bool = False,
        stats_window_size: int = 100,
        tensorboard_log: str | None = None,
        policy_kwargs: dict[str, Any] | None = None,
        verbose: int = 0,
        seed: int | None = None,
        device: th.device | str = "auto",
        _init_setup_model: bool = True,
    ) -> None:
        if n_steps != 1:
            raise ValueError(
                f"n_steps={n_steps}: {type(self).__name__} relabels every sampled transition's reward with the current "
                "phi, and an n-step return would need the relabelled rewards of the n-1 transitions after it; use n_steps=1"
            )
        if bf16_cnns:
            require_bf16("bf16_cnns")
        buffer_kwargs = {"handle_timeout_termination": not terminal_on_timeout, **(replay_buffer_kwargs or {})}
        super().__init__(
            policy,
            env,  # type: ignore[arg-type]
            learning_rate=learning_rate,
            buffer_size=buffer_size,
            learning_starts=learning_starts,
            batch_size=batch_size,
            tau=tau,
            gamma=gamma,
            train_freq=train_freq,
            gradient_steps=gradient_steps,
            replay_buffer_class=None,  # chosen in _setup_model: flat or pixel observations
            replay_buffer_kwargs=buffer_kwargs,
            optimize_memory_usage=optimize_memory_usage,
            action_noise=action_noise,
            n_steps=1,
            ent_coef=ent_coef,
            target_update_interval=target_update_interval,
            target_entropy=target_entropy,
            use_sde=use_sde,
            sde_sample_freq=sde_sample_freq,
            use_sde_at_warmup=use_sde_at_warmup,
            stats_window_size=stats_window_size,
            tensorboard_log=tensorboard_log,
            policy_kwargs=policy_kwargs,
            verbose=verbose,
            seed=seed,
            device=device,
            _init_setup_model=False,
        )
        self.phi_net_arch = tuple(phi_net_arch)
        self.phi_cnn_channels = tuple(phi_cnn_channels)
        self.bf16_cnns = bf16_cnns
        self.phi_learning_rate = phi_learning_rate
        self.dual_learning_rate = dual_learning_rate
        self.initial_lambda = initial_lambda
        self.dual_slack = dual_slack
        self.sample_policy_at_warmup = sample_policy_at_warmup
        self.terminal_on_timeout = terminal_on_timeout
        #: saved with the model, so that loading a file with another method's class is refused
        self.algorithm_name = type(self).__name__
        self.phi: MetraPhi
        #: the fixed statistics the training env normalised states with (saved: evaluation reuses them)
        self.state_normalization: StateStatistics | None = None
        if self.env is not None:
            self.skill_space = self._attach_env(self.env)
            self.state_normalization = state_normalization_of(self.env)
        if _init_setup_model:
            self._setup_model()

    # ----------------------------------------------------------------------------------- set-up
    def _attach_env(self, env: VecEnv) -> SkillSpace:
        vec_normalize = unwrap_vec_wrapper(env, VecNormalize)
        if vec_normalize is not None and (vec_normalize.norm_obs or vec_normalize.norm_reward):  # type: ignore[attr-defined]
            raise ValueError(
                f"{type(self).__name__} does not train under VecNormalize: phi and the policy need fixed state "
                "statistics (a running normaliser moves the states phi has embedded), and rewards are relabelled "
                "with phi, not read from the env; use SkillEnv(state_normalization='preset' or StateStatistics)"
            )
        skills = skill_space_of(env)
        space = self.observation_space
        flat = isinstance(space, spaces.Box) and len(space.shape) == 1
        pixels = isinstance(space, spaces.Dict) and set(space.spaces) == {"pixels", "skill"}
        if not (flat or pixels):
            raise TypeError(
                f"{type(self).__name__} needs SkillEnv's observations ([state, skill] or pixels + skill), got {space}"
            )
        # The buffer relabels every reward with the current phi: a FoGWrapper's own reward is not needed.
        pass_task_reward(env)
        return skills

    def set_env(self, env: GymEnv, force_reset: bool = True) -> None:
        super().set_env(env, force_reset=force_reset)
        self._convert_train_freq()
        skills = self._attach_env(self.env)  # type: ignore[arg-type]
        if skills != self.skill_space:
            raise ValueError(f"the new env's skills {skills} differ from the model's {self.skill_space}")
        self._check_state_normalization()

    def _check_state_normalization(self) -> None:
        """The env must normalise states as in training: a preset-trained model on raw states learns nonsense."""
        statistics = state_normalization_of(self.env)  # type: ignore[arg-type]
        if statistics != self.state_normalization:
            raise ValueError(
                f"the new env normalises states with {statistics}, the model was trained with {self.state_normalization}: "
                "build it with the same SkillEnv / FoGWrapper(state_normalization=...)"
            )

    def load_replay_buffer(self, path: str | Path | io.BufferedIOBase, truncate_last_traj: bool = True) -> None:
        """SB3's ``load_replay_buffer``, which also takes the pixel buffer (SB3 asserts a ``ReplayBuffer``
        subclass, and :class:`SkillDictReplayBuffer` is not one: it stores each frame once)."""
        if self.replay_buffer_class is not SkillDictReplayBuffer:
            super().load_replay_buffer(path, truncate_last_traj)
            return
        buffer = load_from_pkl(path, self.verbose)
        if not isinstance(buffer, SkillDictReplayBuffer):
            raise TypeError(f"{path} holds a {type(buffer).__name__}; this pixel model replays from a SkillDictReplayBuffer")
        self.replay_buffer = buffer
        buffer.set_device(self.device)  # the saved device may not exist here (SB3 sets it too)

    @classmethod
    def load(  # type: ignore[override]
        cls: type[SelfMETRA],
        path: str | Path | io.BufferedIOBase,
        env: GymEnv | None = None,
        device: th.device | str = "auto",
        custom_objects: dict[str, Any] | None = None,
        print_system_info: bool = False,
        force_reset: bool = True,
        **kwargs: Any,
    ) -> SelfMETRA:
        """SB3's ``load``; with an ``env``, it must normalise states as the saved model's did (as :meth:`set_env`)."""
        model = super().load(
            path, env=env, device=device, custom_objects=custom_objects, print_system_info=print_system_info,
            force_reset=force_reset, **kwargs,
        )
        saved = model.__dict__.get("algorithm_name", cls.__name__)  # files saved before it was recorded: unknown
        if saved != cls.__name__:
            raise ValueError(f"{path} holds a {saved} model; load it with sb3_fog.{saved}.load, not {cls.__name__}.load")
        if env is not None:
            model._check_state_normalization()
        return model

    def _convert_train_freq(self) -> None:
        """SB3's conversion, and with several envs ``(k, "episode")`` as ``(ceil(k T / n), "step")``.

        SB3 trains on episode counts with one env only; with n envs and episodes of T steps (the env's
        time limit) this collects the same k trajectories per training, n at a time.
        """
        if not hasattr(self, "requested_train_freq"):  # a new model (a loaded one has it, or an older file's train_freq)
            super()._convert_train_freq()
            #: the train_freq as asked for (SB3's TrainFreq); with several envs, episodes become steps per env
            self.requested_train_freq: TrainFreq = self.train_freq  # type: ignore[assignment]
        train_freq = self.requested_train_freq
        self.train_freq = train_freq
        if train_freq.unit != TrainFrequencyUnit.EPISODE or self.n_envs == 1:
            return
        if self.env is None:  # loaded without an env: set_env converts for the env it gets
            return
        lengths = set(self._episode_limits())
        if len(lengths) != 1 or None in lengths:
            raise ValueError(
                f"train_freq=({train_freq.frequency}, 'episode') counts episodes, which SB3 allows with one env only; with "
                f"{self.n_envs} envs give steps per env, e.g. train_freq=(episode_length, 'step') for one trajectory "
                "per env between trainings (the envs' time limits are unknown or differ, so it cannot be converted)"
            )
        steps = math.ceil(train_freq.frequency * lengths.pop() / self.n_envs)
        if self.verbose:
            print(f"{type(self).__name__}: train_freq ({train_freq.frequency}, 'episode') with {self.n_envs} envs -> ({steps}, 'step')")
        self.train_freq = TrainFreq(steps, TrainFrequencyUnit.STEP)

    def _episode_limits(self) -> list[int | None]:
        """Each env's time limit: SkillEnv's ``max_episode_steps`` (an int from each worker; the spec
        of a subprocess env would travel with everything in it, its score included), else the spec's."""
        assert self.env is not None
        if self.env.has_attr("max_episode_steps"):
            return self.env.get_attr("max_episode_steps")
        return [getattr(spec, "max_episode_steps", None) for spec in self.env.get_attr("spec")]

    def _setup_model(self) -> None:
        if self.target_entropy == "metra":
            # METRA's target entropy is half of SB3's default.
            self.target_entropy = -float(np.prod(self.action_space.shape)) / 2  # type: ignore[arg-type]
        pixels = isinstance(self.observation_space, spaces.Dict)
        self.replay_buffer_class = SkillDictReplayBuffer if pixels else SkillReplayBuffer
        if self.bf16_cnns:
            if not pixels:
                raise ValueError("bf16_cnns=True: flat states have no CNN; use policy_kwargs={'bf16_matmuls': True} for the MLPs")
            extractor_kwargs = {**self.policy_kwargs.get("features_extractor_kwargs", {}), "bf16": True}
            self.policy_kwargs = {**self.policy_kwargs, "features_extractor_kwargs": extractor_kwargs}
        super()._setup_model()
        phi_learning_rate, dual_learning_rate = self._phi_learning_rates(1.0)
        self.phi = self.phi_class(
            state_shape=self.state_shape,
            skill_dim=self.skill_space.dim,
            net_arch=tuple(self.phi_net_arch),
            cnn_channels=self.phi_cnn_channels,
            cnn_bf16=self.bf16_cnns,
            learning_rate=phi_learning_rate,
            dual_learning_rate=dual_learning_rate,
            initial_lambda=self.initial_lambda,
            slack=self.dual_slack,
            **self._phi_kwargs(),
        ).to(self.device)

    def _phi_learning_rates(self, progress_remaining: float) -> tuple[float, float]:
        """phi's and lambda's learning rates: their own constants if given, else the main schedule."""
        schedule = float(self.lr_schedule(progress_remaining))
        phi_rate = schedule if self.phi_learning_rate is None else float(self.phi_learning_rate)
        dual_rate = phi_rate if self.dual_learning_rate is None else float(self.dual_learning_rate)
        return phi_rate, dual_rate

    def _sample_action(
        self, learning_starts: int, action_noise: Any = None, n_envs: int = 1
    ) -> tuple[np.ndarray, np.ndarray]:
        # SB3 takes uniform random actions until learning_starts; METRA samples its initial policy.
        return super()._sample_action(0 if self.sample_policy_at_warmup else learning_starts, action_noise, n_envs)

    def _phi_kwargs(self) -> dict[str, Any]:
        """Extra arguments of :attr:`phi_class`; LSD and DIAYN override this."""
        return {}

    @property
    def state_shape(self) -> tuple[int, ...]:
        """The shape of what phi reads: ``(state_dim,)`` or frames ``(C, H, W)``."""
        if isinstance(self.observation_space, spaces.Dict):
            return tuple(self.observation_space["pixels"].shape)
        return (int(self.observation_space.shape[0]) - self.skill_space.dim,)  # type: ignore[index]

    def split_observations(self, observations: th.Tensor | dict[str, th.Tensor]) -> tuple[th.Tensor, th.Tensor]:
        """``[s, z]`` or ``{"pixels", "skill"}`` -> (what phi reads, z)."""
        return split_skill(observations, self.skill_space.dim)

    def transition_scores(self, batch: Samples) -> th.Tensor:
        """f(s') of each sampled transition, shape ``(B,)``: 1 in METRA (the stored scores are ignored);
        FoG returns the scores, DoDont its instruction network's output."""
        return th.ones_like(batch.scores.squeeze(-1))

    def phi_objective_weights(self, batch: Samples) -> th.Tensor | None:
        """Per-transition weights of the skill reward in phi's objective, shape ``(B,)``, or ``None``
        for METRA's unweighted objective (eq. 3); FoG weights it by f(s') (appendix A, eq. ``dsd_fog_1``)."""
        return None

    def relabel_rewards(self, batch: Samples) -> tuple[th.Tensor, th.Tensor]:
        """The reward ``f(s') (phi(s') - phi(s))^T z`` of a minibatch with the CURRENT phi (eqs. 5-6; METRA: f = 1).

        :return: rewards of shape ``(B, 1)`` and the scores used, shape ``(B,)``.
        """
        states, skills = self.split_observations(batch.observations)
        next_states, _ = self.split_observations(batch.next_observations)
        with th.no_grad():
            scores = self.transition_scores(batch)
            skill_rewards = self.phi.skill_reward(states, next_states, self.skill_space.reward_vector(skills))
        return (scores * skill_rewards).unsqueeze(-1), scores

    # ---------------------------------------------------------------------------------- training
    @property
    def _critic_parameters(self) -> list[th.nn.Parameter]:
        """The critics' own parameters (not a shared feature extractor's, which the actor trains)."""
        actor_parameters = {id(parameter) for parameter in self.actor.parameters()}
        return [parameter for parameter in self.critic.parameters() if id(parameter) not in actor_parameters]

    def _update_phi_learning_rates(self) -> None:
        """phi's and lambda's learning rates for this train() (not through ``_update_learning_rate``: it
        would set them to the policy's)."""
        phi_rate, dual_rate = self._phi_learning_rates(self._current_progress_remaining)
        update_learning_rate(self.phi.optimizer, phi_rate)
        update_learning_rate(self.phi.lambda_optimizer, dual_rate)
        self.logger.record("train/phi_learning_rate", phi_rate)

    def critic_loss(self, batch: Samples, ent_coef: th.Tensor) -> tuple[th.Tensor, th.Tensor, th.Tensor]:
        """Steps 3-4 of :meth:`train`: the relabelled rewards and the twin-Q loss on SAC's soft Bellman target.

        :return: the loss, the rewards ``(B, 1)`` and the scores used ``(B,)``.
        """
        rewards, scores = self.relabel_rewards(batch)
        if self.use_sde:
            self.actor.reset_noise()
        with th.no_grad():
            next_actions, next_log_prob = self.actor.action_log_prob(batch.next_observations)
            next_q = th.min(th.cat(self.critic_target(batch.next_observations, next_actions), dim=1), dim=1, keepdim=True)[0]
            target_q = rewards + (1 - batch.dones) * self.gamma * (next_q - ent_coef * next_log_prob.reshape(-1, 1))
        current_q = self.critic(batch.observations, batch.actions)
        loss = 0.5 * sum(F.mse_loss(q, target_q) for q in current_q)
        return loss, rewards, scores  # type: ignore[return-value]

    def actor_q_value(self, observations: th.Tensor, actions: th.Tensor, skills: th.Tensor) -> th.Tensor:
        """The value the actor maximises in step 5: the smaller of the twin Qs, shape ``(B, 1)``."""
        return th.min(th.cat(self.critic(observations, actions), dim=1), dim=1, keepdim=True)[0]

    def train(self, gradient_steps: int, batch_size: int = 256) -> None:
        self.policy.set_training_mode(True)
        optimizers = [self.actor.optimizer, self.critic.optimizer]
        if self.ent_coef_optimizer is not None:
            optimizers.append(self.ent_coef_optimizer)
        self._update_learning_rate(optimizers)
        self._update_phi_learning_rates()
        logs: dict[str, list[th.Tensor]] = {}

        for gradient_step in range(gradient_steps):
            # 1. minibatch
            batch: Samples = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)  # type: ignore
            states, skills = self.split_observations(batch.observations)
            next_states, _ = self.split_observations(batch.next_observations)
            reward_skills = self.skill_space.reward_vector(skills)

            # 2. phi step on r_skill + lambda * penalty (eq. 3; FoG: f(s') r_skill, appendix A, eq. dsd_fog_1),
            # then lambda step (eq. 4)
            phi_weights = self.phi_objective_weights(batch)
            phi_stats = self.phi.update(states, next_states, reward_skills, weights=phi_weights, as_tensors=True)

            # 3-4. relabel with the updated phi: r = f(s') (phi(s') - phi(s))^T z (eqs. 5-6; METRA: f = 1),
            # then the twin-Q loss on the soft Bellman target
            ent_coef = th.exp(self.log_ent_coef.detach()) if self.log_ent_coef is not None else self.ent_coef_tensor
            critic_loss, rewards, scores = self.critic_loss(batch, ent_coef)
            self.critic.optimizer.zero_grad()
            critic_loss.backward()  # type: ignore[union-attr]
            self.critic.optimizer.step()

            # 5. actor step against the updated critics (their weights need no gradient here: the graph
            # is built without them, which saves a third of the critics' backward pass)
            actions_pi, log_prob = self.actor.action_log_prob(batch.observations)
            log_prob = log_prob.reshape(-1, 1)
            with frozen(self._critic_parameters):
                q_pi = self.actor_q_value(batch.observations, actions_pi, skills)
            actor_loss = (ent_coef * log_prob - q_pi).mean()
            self.actor.optimizer.zero_grad()
            actor_loss.backward()
            self.actor.optimizer.step()

            # 6. entropy coefficient step (on its log, towards the target entropy)
            if self.ent_coef_optimizer is not None and self.log_ent_coef is not None:
                ent_coef_loss = -(self.log_ent_coef * (log_prob.detach() + self.target_entropy)).mean()
                self.ent_coef_optimizer.zero_grad()
                ent_coef_loss.backward()
                self.ent_coef_optimizer.step()
                logs.setdefault("ent_coef_loss", []).append(ent_coef_loss.detach())

            # 7. target critics
            if gradient_step % self.target_update_interval == 0:
                polyak_update_all(list(self.critic.parameters()), list(self.critic_target.parameters()), self.tau)
                polyak_update_all(self.batch_norm_stats, self.batch_norm_stats_target, 1.0)

            # Kept as tensors: one conversion per train() instead of a device wait in every step.
            step_logs = {
                "actor_loss": actor_loss.detach(),
                "critic_loss": critic_loss.detach(),  # type: ignore[union-attr]
                "ent_coef": ent_coef.detach(),
                "reward": rewards.detach().mean(),
                "score": scores.detach().mean(),
                **phi_stats,
            }
            for key, value in step_logs.items():
                logs.setdefault(key, []).append(value)

        self._n_updates += gradient_steps
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        for key, values in logs.items():
            self.logger.record(f"train/{key}", float(th.stack(values).double().mean()))

    # ------------------------------------------------------------------------------- save / load
    def _get_torch_save_params(self) -> tuple[list[str], list[str]]:
        state_dicts, variables = super()._get_torch_save_params()
        return [*state_dicts, "phi", "phi.optimizer", "phi.lambda_optimizer"], variables

    def learn(  # type: ignore[override]
        self: SelfMETRA,
        total_timesteps: int,
        callback: Any = None,
        log_interval: int = 4,
        tb_log_name: str | None = None,
        reset_num_timesteps: bool = True,
        progress_bar: bool = False,
    ) -> SelfMETRA:
        """SAC's ``learn``; TensorBoard runs are named after the class (FoG, METRA, ...) by default.

        It warns when the call ends before ``learning_starts`` transitions are in (METRA's default is
        10,000): SB3 would only collect and take no gradient step.
        """
        return super().learn(
            total_timesteps=total_timesteps,
            callback=callback,
            log_interval=log_interval,
            tb_log_name=tb_log_name or type(self).__name__,
            reset_num_timesteps=reset_num_timesteps,
            progress_bar=progress_bar,
        )

    def _setup_learn(
        self,
        total_timesteps: int,
        callback: Any = None,
        reset_num_timesteps: bool = True,
        tb_log_name: str = "run",
        progress_bar: bool = False,
    ) -> tuple[int, Any]:
        total_timesteps, callback = super()._setup_learn(total_timesteps, callback, reset_num_timesteps, tb_log_name, progress_bar)
        self._warn_if_nothing_trains(total_timesteps)  # after SB3's checks: the step this call stops at, resumed or not
        return total_timesteps, callback

    def _warn_if_nothing_trains(self, end: int) -> None:
        # SB3 trains once num_timesteps > learning_starts; learn stops once num_timesteps >= end.
        if end > self.learning_starts:
            return
        name = type(self).__name__
        warnings.warn(
            f"{name}.learn stops once it reaches step {end}, before learning_starts={self.learning_starts} transitions "
            "are collected: it collects and trains nothing (METRA's 10,000 is for runs of millions of steps); build the "
            f"model with a smaller learning_starts, e.g. {name}(..., learning_starts={max(end // 4, 1)}), or learn for longer",
            UserWarning,
            stacklevel=4,
        )
