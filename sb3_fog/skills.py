"""Skill spaces: how a skill z is drawn, shown to the policy and used in the reward.

METRA (and so FoG) draws one skill per trajectory. Two kinds exist:

* continuous skills: ``z ~ N(0, I)`` normalised to the unit sphere; the policy and the reward see
  the same vector;
* Gaussian skills (:class:`GaussianSkills`): ``z ~ N(0, I)`` as drawn, not normalised, as the
  official METRA code runs DIAYN and DADS (``--unit_length 0``);
* discrete skills: the policy and the critics see a one-hot vector, but the intrinsic reward uses
  the *centred* one-hot (+1 for the active skill, ``-1/(D-1)`` for the others), as the official
  METRA code does. The centring makes the D reward directions sum to zero, so no skill is rewarded
  for moving along a direction shared by all skills.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TypeVar

import numpy as np
import torch as th
from gymnasium import spaces

ArrayT = TypeVar("ArrayT", np.ndarray, th.Tensor)


class SkillSpace(ABC):
    """A space of skills of dimension ``dim``.

    :param dim: number of skill dimensions D (the output size of phi).
    """

    def __init__(self, dim: int) -> None:
        if not isinstance(dim, (int, np.integer)) or isinstance(dim, bool) or dim < 1:
            raise ValueError(f"skill dim must be a positive integer, got {dim!r}")
        self.dim = int(dim)

    @property
    @abstractmethod
    def observation_space(self) -> spaces.Box:
        """The bounds of the skill vector appended to the policy's observation."""

    @abstractmethod
    def sample(self, rng: np.random.Generator) -> np.ndarray:
        """Draw one skill as the float32 vector the policy sees."""

    @abstractmethod
    def evaluation_skills(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """The ``n`` skills METRA evaluates: shape ``(n, dim)``."""

    @abstractmethod
    def reward_vector(self, skills: ArrayT) -> ArrayT:
        """Map policy skill vectors (``(..., dim)``, numpy or torch) to the vectors of the reward."""

    @abstractmethod
    def validate(self, skill: np.ndarray) -> np.ndarray:
        """Check a user-given skill and return it as a float32 vector; raise ``ValueError`` if bad."""

    def _as_vector(self, skill: np.ndarray) -> np.ndarray:
        vector = np.asarray(skill, dtype=np.float32)
        if vector.shape != (self.dim,):
            raise ValueError(f"a skill of {type(self).__name__}(dim={self.dim}) has shape ({self.dim},), got {vector.shape}")
        if not np.all(np.isfinite(vector)):
            raise ValueError(f"skill has non-finite entries: {vector}")
        return vector

    def __repr__(self) -> str:
        return f"{type(self).__name__}(dim={self.dim})"

    def __eq__(self, other: object) -> bool:
        return type(self) is type(other) and self.dim == other.dim  # type: ignore[attr-defined]

    def __hash__(self) -> int:
        return hash((type(self).__name__, self.dim))


class ContinuousSkills(SkillSpace):
    """Unit-norm skills: ``z = u / ||u||`` with ``u ~ N(0, I_D)``.

    Example::

        >>> skills = ContinuousSkills(2)
        >>> z = skills.sample(np.random.default_rng(0))
        >>> bool(np.isclose(np.linalg.norm(z), 1.0))
        True
    """

    @property
    def observation_space(self) -> spaces.Box:
        return spaces.Box(-1.0, 1.0, shape=(self.dim,), dtype=np.float32)

    def _normalised(self, gaussian: np.ndarray) -> np.ndarray:
        norms = np.linalg.norm(gaussian, axis=-1, keepdims=True)
        return (gaussian / np.maximum(norms, 1e-12)).astype(np.float32)

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        return self._normalised(rng.standard_normal(self.dim))

    def evaluation_skills(self, n: int, rng: np.random.Generator) -> np.ndarray:
        # METRA evaluates 48 fresh unit skills, not a fixed grid.
        return self._normalised(rng.standard_normal((n, self.dim)))

    def reward_vector(self, skills: ArrayT) -> ArrayT:
        return skills

    def validate(self, skill: np.ndarray) -> np.ndarray:
        vector = self._as_vector(skill)
        norm = float(np.linalg.norm(vector))
        if not np.isclose(norm, 1.0, atol=1e-4):
            raise ValueError(f"continuous skills lie on the unit sphere; got a vector of norm {norm:.4f}: {vector}")
        return vector


class DiscreteSkills(SkillSpace):
    """D one-hot skills; the reward uses the centred one-hot.

    Example::

        >>> skills = DiscreteSkills(4)
        >>> skills.reward_vector(np.eye(4, dtype=np.float32)[1])
        array([-0.33333334,  1.        , -0.33333334, -0.33333334], dtype=float32)
    """

    def __init__(self, dim: int) -> None:
        super().__init__(dim)
        if self.dim < 2:
            # The centred one-hot of a single skill is the zero vector: the reward would be 0.
            raise ValueError("discrete skills need dim >= 2 (the centred one-hot of one skill is zero)")

    @property
    def observation_space(self) -> spaces.Box:
        return spaces.Box(0.0, 1.0, shape=(self.dim,), dtype=np.float32)

    def one_hot(self, index: int) -> np.ndarray:
        vector = np.zeros(self.dim, dtype=np.float32)
        vector[index] = 1.0
        return vector

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        return self.one_hot(int(rng.integers(self.dim)))

    def evaluation_skills(self, n: int, rng: np.random.Generator) -> np.ndarray:
        # Round-robin one-hots, as METRA evaluates discrete skills.
        return np.stack([self.one_hot(i % self.dim) for i in range(n)])

    def reward_vector(self, skills: ArrayT) -> ArrayT:
        # (onehot - 1/D) * D/(D-1): +1 for the active skill, -1/(D-1) for the others.
        scale = self.dim / (self.dim - 1)
        return skills * scale - 1.0 / (self.dim - 1)

    def validate(self, skill: np.ndarray) -> np.ndarray:
        vector = self._as_vector(skill)
        if not (np.isin(vector, (0.0, 1.0)).all() and vector.sum() == 1.0):
            raise ValueError(f"discrete skills are one-hot vectors; got {vector}")
        return vector


class GaussianSkills(ContinuousSkills):
    """Skills ``z ~ N(0, I_D)``, not normalised: the skills of the official METRA code with
    ``--unit_length 0`` (its DIAYN and DADS runs, ``METRA._get_train_trajectories_kwargs``); evaluated
    on fresh draws as its ``_evaluate_policy`` does.

    Example::

        >>> skills = GaussianSkills(2)
        >>> skills.sample(np.random.default_rng(0)).shape
        (2,)
    """

    @property
    def observation_space(self) -> spaces.Box:
        return spaces.Box(-np.inf, np.inf, shape=(self.dim,), dtype=np.float32)

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        return rng.standard_normal(self.dim).astype(np.float32)

    def evaluation_skills(self, n: int, rng: np.random.Generator) -> np.ndarray:
        return rng.standard_normal((n, self.dim)).astype(np.float32)

    def validate(self, skill: np.ndarray) -> np.ndarray:
        return self._as_vector(skill)


def make_skill_space(dim: int, discrete: bool = False, unit_length: bool = True) -> SkillSpace:
    """Build the skill space METRA uses for ``dim`` and ``discrete``; ``unit_length=False`` gives
    continuous skills as drawn from ``N(0, I)`` (:class:`GaussianSkills`, the code's DIAYN / DADS)."""
    if discrete:
        return DiscreteSkills(dim)
    return ContinuousSkills(dim) if unit_length else GaussianSkills(dim)
