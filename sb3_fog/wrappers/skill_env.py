"""SkillEnv: the env side of every skill method: skills, scores and state normalisation, no phi."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from copy import deepcopy
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium.envs.registration import EnvSpec, WrapperSpec

from sb3_fog.envs.coordinates import StateCoordinates, state_coordinates_of
from sb3_fog.envs.statistics import StateStatistics, preset_statistics
from sb3_fog.info_keys import TASK_REWARD
from sb3_fog.scores.base import Score
from sb3_fog.skills import DiscreteSkills, GaussianSkills, SkillSpace, make_skill_space
from sb3_fog.wrappers.skill_observation import SkillObservation
from sb3_fog.wrappers.state_normalization import StateNormalization
from sb3_fog.wrappers.state_scoring import StateScoring

StateNormalizationArg = str | StateStatistics | Mapping[str, Sequence[float]] | None


class SkillEnv(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Turns a Gymnasium env with a flat Box observation (or uint8 frames) into a skill-discovery env.

    The env side that every skill method trains and is evaluated on (FoG, METRA, LSD, DIAYN, DoDont,
    and the stock path under its reward wrapper). It stacks three one-job wrappers:
    :class:`StateScoring` (f(s') every N-th step, if a score is given) -> :class:`SkillObservation`
    (a skill per episode, observation ``[s, z]``) -> optionally :class:`StateNormalization`
    (METRA's fixed-statistics normaliser). The reward is the env's own; it holds no phi, and
    :class:`sb3_fog.FoG` and the other methods relabel rewards with theirs.

    ``info`` carries the keys of :mod:`sb3_fog.info_keys`: the raw observation, the skill, the score
    (with a score) and the task reward. :meth:`set_skill` fixes the skill for evaluation.

    Example::

        >>> import gymnasium as gym
        >>> from sb3_fog import METRA
        >>> from sb3_fog.scores import point_north
        >>> env = SkillEnv(gym.make("sb3_fog/PointNav-v0"), skill_dim=2, score=point_north(alpha=0.0))
        >>> obs, info = env.reset(seed=0)
        >>> obs.shape, info["skill"].shape
        ((4,), (2,))
        >>> model = METRA("MlpPolicy", env, learning_starts=100, policy_kwargs={"net_arch": [32]}, phi_net_arch=(32,))

    :param env: the environment; its observation must be a 1-D Box, or uint8 frames ``(H, W, 3k)``
        (then the observation is a Dict ``{"pixels", "skill"}`` for ``"MultiInputPolicy"``).
    :param skill_dim: D, the number of skill dimensions.
    :param discrete: one-hot skills instead of unit-sphere ones.
    :param unit_length: continuous skills on the unit sphere (METRA); ``False`` draws them from
        ``N(0, I)`` and leaves them so (:class:`sb3_fog.skills.GaussianSkills`, the METRA code's DIAYN).
    :param score: the score f(s') of reached states; ``None`` for plain METRA.
    :param score_every: N: score every N-th state and hold it for the N-1 after.
    :param score_key: score ``info[score_key]`` instead of the observation (e.g. ``"frames"`` of
        :class:`sb3_fog.envs.pixel.StateWithFrames`: a frame classifier guiding a state policy).
    :param state_normalization: normalise the state part of the observation with fixed statistics,
        as METRA does: ``"preset"`` (the env id's entry of :data:`sb3_fog.envs.statistics.STATE_STATISTICS`),
        a :class:`~sb3_fog.envs.statistics.StateStatistics` (or ``{"mean": [...], "std": [...]}``),
        or ``None`` (raw states). Scores and metrics always read the raw state.
    :param skills: a ready skill space (overrides ``skill_dim``, ``discrete`` and ``unit_length``).
    """

    def __init__(
        self,
        env: gym.Env,
        skill_dim: int = 2,
        discrete: bool = False,
        unit_length: bool = True,
        score: Score | None = None,
        score_every: int = 1,
        score_key: str | None = None,
        state_normalization: StateNormalizationArg = None,
        skills: SkillSpace | None = None,
    ) -> None:
        # Recorded so that gymnasium can rebuild the whole stack (env checker, env.spec); taken first.
        arguments = {name: value for name, value in locals().items() if name not in ("self", "env", "__class__")}
        gym.utils.RecordConstructorArgs.__init__(self, **arguments, _disable_deepcopy=True)
        skills = skills if skills is not None else make_skill_space(skill_dim, discrete, unit_length)
        self.given_env = env  # what env.spec builds on: the inner wrappers are this wrapper's own
        inner: gym.Env = env
        if score is not None:
            inner = StateScoring(inner, score, score_every, score_key=score_key)
        inner = SkillObservation(inner, skills)
        if state_normalization is not None:
            inner = StateNormalization(inner, checked_statistics(env, state_normalization))
        gym.Wrapper.__init__(self, inner)
        #: the score as given (``None`` without one)
        self.score = score

    @property
    def spec(self) -> EnvSpec | None:
        """The given env's spec plus this wrapper alone: ``gym.make(env.spec)`` rebuilds the same stack.

        The wrappers it stacks inside itself are left out (it builds them again). The kwargs are JSON
        values where they can be (skills as ``skill_dim`` / ``discrete``, statistics as ``{"mean",
        "std"}``), so ``env.spec.to_json()`` works unless a Python object such as a :class:`Score`
        is among them.
        """
        return stack_spec(self, self.given_env)

    def spec_kwargs(self) -> dict[str, Any]:
        """This wrapper's constructor arguments as ``env.spec`` records them (JSON values where they can be)."""
        kwargs = dict(self._saved_kwargs)
        skills = kwargs["skills"]
        if skills is not None:
            discrete = isinstance(skills, DiscreteSkills)
            unit_length = not isinstance(skills, GaussianSkills)
            if make_skill_space(skills.dim, discrete, unit_length) == skills:
                kwargs.update(skill_dim=skills.dim, discrete=discrete, unit_length=unit_length, skills=None)
        statistics = kwargs["state_normalization"]
        if isinstance(statistics, StateStatistics):
            kwargs["state_normalization"] = {"mean": list(statistics.mean), "std": list(statistics.std)}
        return kwargs

    @property
    def max_episode_steps(self) -> int | None:
        """The time limit of the given env (its spec's), or ``None`` if it has none.

        What :class:`sb3_fog.METRA` asks subprocess envs for to convert ``train_freq``: an int crosses
        the pipe where the whole spec would carry the score with it (a CLIP model, for one).
        """
        spec = self.given_env.spec
        return None if spec is None else spec.max_episode_steps

    def state_coordinates(self, score_key: str | None = None) -> StateCoordinates:
        """Where the given env's raw state (or ``info[score_key]``) keeps its named coordinates, which
        ready scores read (:func:`~sb3_fog.envs.coordinates.state_coordinates_of`)."""
        return state_coordinates_of(self.given_env, score_key)

    @property
    def state_normalization(self) -> StateStatistics | None:
        """The fixed statistics the state part of the observation is normalised with, if any."""
        try:
            return self.env.get_wrapper_attr("state_normalization")
        except AttributeError:
            return None

    @property
    def skill_space(self) -> SkillSpace:
        """The skills drawn per episode."""
        return self.env.get_wrapper_attr("skill_space")

    @property
    def state_dim(self) -> int:
        """The size of a flat state (frames: their number of values)."""
        return self.env.get_wrapper_attr("state_dim")

    @property
    def state_shape(self) -> tuple[int, ...]:
        """The shape of what phi reads: ``(state_dim,)`` or frames ``(C, H, W)``."""
        return self.env.get_wrapper_attr("state_shape")

    def set_skill(self, skill: np.ndarray | None) -> None:
        """Fix the skill of every following episode (``None``: draw one per episode again)."""
        self.env.get_wrapper_attr("set_skill")(skill)

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        info[TASK_REWARD] = float(reward)
        return obs, reward, terminated, truncated, info


def stack_spec(wrapper: SkillEnv | gym.Wrapper, given_env: gym.Env) -> EnvSpec | None:
    """``given_env``'s spec plus ``wrapper`` alone (with its ``spec_kwargs``), cached on the wrapper."""
    if wrapper._cached_spec is not None:
        return wrapper._cached_spec
    base = given_env.spec
    if base is None:
        return None
    own = WrapperSpec(
        name=wrapper.class_name(), entry_point=f"{type(wrapper).__module__}:{type(wrapper).__name__}", kwargs=wrapper.spec_kwargs()
    )
    spec = deepcopy(base)
    spec.additional_wrappers += (own,)
    wrapper._cached_spec = spec
    return spec


def checked_statistics(env: gym.Env, state_normalization: str | StateStatistics | Mapping[str, Sequence[float]]) -> StateStatistics:
    """``state_normalization`` as :class:`StateStatistics`: given ones, a ``{"mean", "std"}`` mapping, or the
    ``"preset"`` of ``env``'s id; anything else is refused with the accepted forms."""
    if isinstance(state_normalization, StateStatistics):
        return state_normalization
    if isinstance(state_normalization, Mapping):
        if set(state_normalization) != {"mean", "std"}:
            raise ValueError(f"state_normalization as a mapping needs exactly 'mean' and 'std', got {sorted(state_normalization)}")
        return StateStatistics(tuple(map(float, state_normalization["mean"])), tuple(map(float, state_normalization["std"])))
    if state_normalization != "preset":
        raise ValueError(
            f"state_normalization must be 'preset', a StateStatistics or None, got {state_normalization!r}"
        )
    spec = env.unwrapped.spec
    return preset_statistics(spec.id if spec is not None else None)
