"""PhiTrainingCallback: one phi for every env of a stock SB3 model, trained in the main process.

The stock-SAC path (``SAC("MlpPolicy", FoGWrapper(env)).learn``) computes FoG's reward inside each
env's :class:`~sb3_fog.wrappers.IntrinsicReward`. Left alone, each env would also train a phi of its own: n
envs, n rewards for one policy, and none of them saved with the model. This callback owns the one
phi of the run instead: it is ``model.phi`` (so SB3's ``save``, and with it ``CheckpointCallback``,
stores it with lambda and both optimisers), it is trained here from the transitions every env
reports, and the envs only read it: in-process envs (``DummyVecEnv``) share the object itself,
subprocess envs (``SubprocVecEnv``) get its weights every ``sync_freq`` steps. Evaluation envs of
the ``EvalCallback`` / :class:`~sb3_fog.SkillEvaluationCallback` of the same ``learn`` call read
the same phi, frozen.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv

from sb3_fog.info_keys import TERMINAL_OBSERVATION, score_of, skill_of
from sb3_fog.metra import METRA
from sb3_fog.online_phi import OnlinePhiTrainer, TransitionMemory, default_phi_buffer_size, derived_seed, seeded_phi_weights
from sb3_fog.phi import MetraPhi
from sb3_fog.skills import SkillSpace
from sb3_fog.wrappers.access import computes_intrinsic_reward, intrinsic_reward_of, skill_space_of
from sb3_fog.wrappers.intrinsic_reward import IntrinsicReward
from sb3_fog.wrappers.skill_observation import split_skill

#: Mixed into the model's seed for this callback's minibatch stream and for the initial weights of phi.
_MINIBATCH_STREAM = 0x5B2
_PHI_WEIGHTS_STREAM = 0xF2

#: The trainer's settings where neither the callback nor the first env gives one (an env of a bare IntrinsicReward).
_TRAINER_DEFAULTS: dict[str, Any] = {
    "phi_batch_size": 256, "phi_learning_starts": 1_000, "phi_gradient_steps": 1, "phi_buffer_size": None,
    "weighted_phi_objective": True,
}

#: Attributes of SB3 callbacks that hold further callbacks (CallbackList, EventCallback, EvalCallback).
_CHILD_CALLBACKS = ("callbacks", "callback", "callback_on_new_best", "callback_after_eval")


def attach_phi(env: gym.Env | VecEnv, phi: MetraPhi) -> bool:
    """Make every :class:`~sb3_fog.wrappers.IntrinsicReward` of ``env`` read ``phi``, frozen (no online training).

    Use it for an evaluation env built after training, e.g. before SB3's ``evaluate_policy``::

        model = SAC.load("sac_fog")
        eval_env = FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2)
        attach_phi(eval_env, model.phi)

    :param env: a FoGWrapper-wrapped env, or a VecEnv of them.
    :param phi: the phi to read (a model's ``phi``).
    :return: whether the envs share the object itself (in-process); otherwise they hold copies, which
        :meth:`IntrinsicReward.load_phi_state` keeps in step.
    """
    if not is_skill_reward_env(env):
        raise TypeError("every env must be wrapped in sb3_fog.FoGWrapper (or IntrinsicReward) to read phi")
    if isinstance(env, VecEnv):
        env.env_method("set_phi_training", False)
        env.env_method("set_phi", phi)  # in-process: the object itself; subprocess: a pickled copy
        return isinstance(env.unwrapped, DummyVecEnv)
    layer = intrinsic_reward_of(env)
    assert layer is not None
    layer.set_phi_training(False)
    layer.set_phi(phi)
    return True


def is_skill_reward_env(env: Any) -> bool:
    """Whether ``env`` (a gym env, or every env of a VecEnv) computes its reward in an IntrinsicReward."""
    if isinstance(env, VecEnv):
        return all(env.env_is_wrapped(IntrinsicReward))
    if isinstance(env, gym.Env):
        return intrinsic_reward_of(env) is not None
    return False


def _env_setting(env: VecEnv, name: str) -> Any:
    """The first env's ``name`` (a :class:`~sb3_fog.wrappers.SkillReward` setting); ``None`` where it has none."""
    return env.get_attr(name, indices=[0])[0] if env.has_attr(name) else None


def _walk_callbacks(callback: Any, seen: set[int] | None = None) -> Iterator[Any]:
    """Every callback in an SB3 callback tree, the root included."""
    seen = set() if seen is None else seen
    if callback is None or id(callback) in seen:
        return
    seen.add(id(callback))
    yield callback
    for name in _CHILD_CALLBACKS:
        child = getattr(callback, name, None)
        for item in child if isinstance(child, (list, tuple)) else [child]:
            if isinstance(item, BaseCallback):
                yield from _walk_callbacks(item, seen)


class PhiTrainingCallback(BaseCallback):
    """Trains one phi (and lambda) for all envs of a stock SB3 off-policy model: the stock-SAC path done right.

    At the start of ``learn`` it takes the model's ``phi`` (one saved with the model) or, the first
    time, the first env's, and sets it as ``model.phi``; every env stops training its own and reads
    this one. After every vectorised step it stores each env's transition ``(s, s', z, f(s'))`` (the
    true final state at episode ends) in one :class:`~sb3_fog.online_phi.OnlinePhiTrainer` (the
    trainer a single env uses for its own phi) and takes ``phi_gradient_steps`` phi/lambda steps on
    minibatches from it (FoG's re-weighted objective by default), as SAC takes ``gradient_steps`` per step. Losses go to the logger as ``train/phi_loss``,
    ``train/lambda``, ``train/penalty`` and ``train/skill_reward``.

    Example::

        >>> import gymnasium as gym
        >>> from stable_baselines3 import SAC
        >>> from stable_baselines3.common.env_util import make_vec_env
        >>> from sb3_fog import FoGWrapper, PhiTrainingCallback
        >>> env = make_vec_env(lambda: FoGWrapper(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, phi_learning_starts=100), n_envs=2)
        >>> model = SAC("MlpPolicy", env, learning_starts=100).learn(300, callback=PhiTrainingCallback())
        >>> all(phi is model.phi for phi in env.get_attr("phi"))
        True

    ``model.save`` then stores phi; after ``SAC.load(path, env=env)`` pass a new
    ``PhiTrainingCallback()`` to ``learn`` and training continues with the saved phi. Its memory of
    transitions is not saved: after a reload phi steps resume once ``phi_learning_starts``
    transitions are in again (SAC's replay buffer holds no scores to refill it from).

    :param phi_batch_size: minibatch size of phi steps; ``None``: the first env's ``FoGWrapper`` setting.
    :param phi_learning_starts: transitions before the first phi step; ``None``: the env's.
    :param phi_gradient_steps: phi steps per vectorised step; ``None``: the env's.
    :param phi_buffer_size: transitions kept for phi steps; ``None``: the env's.
    :param weighted_phi_objective: FoG's re-weighted phi objective (``False``: METRA's); ``None``: the env's.
    :param sync_freq: vectorised steps between copies of phi's weights to subprocess envs (in-process
        envs share phi itself and need none). Their rewards lag phi by at most this many steps; SAC
        keeps rewards of collection time anyway.
    :param seed: seed of the minibatch sampling. ``None``: the model's seed (``SAC(..., seed=...)``)
        seeds it, and the initial weights of an env's default phi that nobody seeded, so that a run
        with a seeded model repeats; an unseeded model leaves both unseeded.
    :param verbose: 1 says where phi came from.
    """

    def __init__(
        self,
        phi_batch_size: int | None = None,
        phi_learning_starts: int | None = None,
        phi_gradient_steps: int | None = None,
        phi_buffer_size: int | None = None,
        weighted_phi_objective: bool | None = None,
        sync_freq: int = 100,
        seed: int | None = None,
        verbose: int = 0,
    ) -> None:
        super().__init__(verbose=verbose)
        for name, value in (("phi_batch_size", phi_batch_size), ("phi_buffer_size", phi_buffer_size), ("sync_freq", sync_freq)):
            if value is not None and value < 1:
                raise ValueError(f"{name} must be >= 1, got {value}")
        for name, value in (("phi_learning_starts", phi_learning_starts), ("phi_gradient_steps", phi_gradient_steps)):
            if value is not None and value < 0:
                raise ValueError(f"{name} must be >= 0, got {value}")
        self._requested = {
            "phi_batch_size": phi_batch_size,
            "phi_learning_starts": phi_learning_starts,
            "phi_gradient_steps": phi_gradient_steps,
            "phi_buffer_size": phi_buffer_size,
            "weighted_phi_objective": weighted_phi_objective,
        }
        self.sync_freq = sync_freq
        self.seed = seed
        self.phi: MetraPhi | None = None
        #: the run's one online phi trainer (built at the first ``learn``, kept across ``learn`` calls)
        self.trainer: OnlinePhiTrainer | None = None
        self.settings: dict[str, Any] = {}
        self._skills: SkillSpace | None = None
        self._shared = True
        self._eval_envs: list[tuple[gym.Env | VecEnv, bool]] = []
        # One minibatch stream for every trainer this callback builds; an unseeded callback takes it from
        # the model's seed at its first learn (see _seed_from_model).
        self._rng = np.random.default_rng(seed)
        self._seeded = seed is not None

    @property
    def memory(self) -> TransitionMemory | None:
        """The transitions phi is trained on (``None`` before the first ``learn``)."""
        return self.trainer.memory if self.trainer is not None else None

    # ------------------------------------------------------------------------------------ set-up
    def _init_callback(self) -> None:
        if isinstance(self.model, METRA):  # FoG, METRA, LSD, DoDont
            raise TypeError(
                f"{type(self.model).__name__} trains its own phi from its replay buffer: PhiTrainingCallback is for "
                "stock SB3 algorithms (SAC, TD3, ...) on FoGWrapper envs"
            )
        env = self.training_env
        if not is_skill_reward_env(env):
            raise TypeError("PhiTrainingCallback needs every training env wrapped in sb3_fog.FoGWrapper (or IntrinsicReward)")
        vec_normalize = self.model.get_vec_normalize_env()
        if vec_normalize is not None and vec_normalize.norm_obs:
            raise ValueError(
                "VecNormalize(norm_obs=True) changes the observations phi reads here but not in the envs; "
                "normalise states with FoGWrapper(state_normalization=...) instead"
            )
        if not computes_intrinsic_reward(env):
            raise ValueError("the envs were built with intrinsic_reward=False: they return the task reward, not FoG's")
        self._skills = skill_space_of(env)
        defaults = {name: _env_setting(env, name) for name in self._requested}
        self.settings = {
            name: value if value is not None else defaults[name] if defaults[name] is not None else _TRAINER_DEFAULTS[name]
            for name, value in self._requested.items()
        }
        self.settings["phi_learning_starts"] = max(self.settings["phi_learning_starts"], self.settings["phi_batch_size"])

        phi = getattr(self.model, "phi", None)
        source = "the model's"
        if phi is None:
            phi, source = env.get_attr("phi", indices=[0])[0], "the first env's"
        if not isinstance(phi, MetraPhi):
            raise TypeError(f"model.phi must be a sb3_fog.MetraPhi, got {type(phi).__name__}")
        phi = phi.to(self.model.device)
        self._seed_from_model(phi, unseeded_env_phi=source == "the first env's" and _env_setting(env, "default_phi_unseeded"))
        self.phi = self.model.phi = phi
        self._shared = attach_phi(env, phi)
        buffer_size = self.settings["phi_buffer_size"] or default_phi_buffer_size(phi.state_shape)
        if self.trainer is None or not self.trainer.fits(phi, buffer_size):
            self.trainer = OnlinePhiTrainer(
                phi, batch_size=self.settings["phi_batch_size"], buffer_size=buffer_size, seed=self._rng,
            )
        # The settings of this learn call (the memory, when it fits, goes on from the last one).
        self.trainer.phi = phi
        self.trainer.batch_size = self.settings["phi_batch_size"]
        self.trainer.learning_starts = self.settings["phi_learning_starts"]
        self.trainer.gradient_steps = self.settings["phi_gradient_steps"]
        self.trainer.weighted_objective = self.settings["weighted_phi_objective"]
        if self.verbose:
            where = "shared by" if self._shared else "copied to"
            print(f"PhiTrainingCallback: {source} phi, {where} {env.num_envs} env(s), on {self.model.device}")

    def _seed_from_model(self, phi: MetraPhi, unseeded_env_phi: bool) -> None:
        """Without a ``seed``, the model's seed (SB3's ``seed=``) seeds the minibatch stream and, where phi
        is an env's default one that nobody seeded (made before ``SAC(seed=...)`` seeded torch), its
        initial weights: ``SAC(..., seed=0)`` then repeats a run."""
        model_seed = getattr(self.model, "seed", None)
        if self._seeded or model_seed is None:
            return
        self._rng.bit_generator.state = np.random.default_rng(derived_seed(model_seed, self.model.num_timesteps, _MINIBATCH_STREAM)).bit_generator.state
        self._seeded = True
        if unseeded_env_phi:
            seeded_phi_weights(phi, derived_seed(model_seed, _PHI_WEIGHTS_STREAM))

    def _on_training_start(self) -> None:
        # Evaluation envs of this learn call's other callbacks read the model's phi, frozen.
        assert self.phi is not None
        self._eval_envs = []
        for callback in _walk_callbacks(self.locals.get("callback")):
            eval_env = getattr(callback, "eval_env", None)
            if callback is self or eval_env is None or not is_skill_reward_env(eval_env):
                continue
            self._eval_envs.append((eval_env, attach_phi(eval_env, self.phi)))

    # ------------------------------------------------------------------------------ every step
    def _on_step(self) -> bool:
        assert self.phi is not None and self.trainer is not None and self._skills is not None
        states = split_skill(self.model._last_obs, self._skills.dim)[0]  # s: set before this step
        next_obs = self.locals["new_obs"]
        infos, dones = self.locals["infos"], self.locals["dones"]
        next_states = split_skill(next_obs, self._skills.dim)[0]
        for index, info in enumerate(infos):
            next_state = next_states[index]
            if dones[index] and info.get(TERMINAL_OBSERVATION) is not None:
                next_state = split_skill(info[TERMINAL_OBSERVATION], self._skills.dim)[0]
            reward_skill = self._skills.reward_vector(skill_of(info))
            self.trainer.add(states[index], next_state, reward_skill, score_of(info))
        for stats in self.trainer.train():
            for key in ("phi_loss", "lambda", "penalty", "skill_reward"):
                self.logger.record_mean(f"train/{key}", stats[key])
        if not self._shared and self.n_calls % self.sync_freq == 0:
            self.sync()
        return True

    def _on_training_end(self) -> None:
        self.sync()

    def sync(self) -> None:
        """Copy phi's weights to every env (training and evaluation) that holds a copy rather than phi itself."""
        assert self.phi is not None
        holders = ([self.training_env] if not self._shared else []) + [env for env, shared in self._eval_envs if not shared]
        if not holders:
            return
        state = {key: value.detach().cpu() for key, value in self.phi.state_dict().items()}
        for env in holders:
            env.env_method("load_phi_state", state)  # type: ignore[union-attr]
