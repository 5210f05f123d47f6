"""Online phi training for stock SB3: a memory of recent transitions and minibatch phi/lambda steps on it.

:class:`sb3_fog.FoG` trains phi from its own replay buffer. Stock SAC keeps no scores and knows
nothing of phi, so on the stock path phi is trained here instead, by one :class:`OnlinePhiTrainer`:
the single env's :class:`~sb3_fog.wrappers.IntrinsicReward` feeds it its own transitions, or
:class:`sb3_fog.PhiTrainingCallback` feeds it the transitions of every env of a VecEnv, in the main
process. The same memory, the same steps, the same objective either way.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th

from sb3_fog.phi import MetraPhi


class TransitionMemory:
    """A ring buffer of (s, s', z_reward, f(s')) that phi is trained on in the online path.

    Example::

        >>> memory = TransitionMemory(capacity=2, state_shape=1, skill_dim=1)
        >>> for i in range(3):
        ...     memory.add(np.array([i]), np.array([i + 1]), np.array([1.0]), score=0.5)
        >>> memory.size, sorted(memory.states[:, 0].tolist())
        (2, [1.0, 2.0])

    :param capacity: the number of transitions kept.
    :param state_shape: the shape of what phi reads (``(state_dim,)`` or frames ``(C, H, W)``).
    :param skill_dim: the skill size.
    :param dtype: the storage type; by default uint8 for frames, float32 for states.
    """

    def __init__(
        self, capacity: int, state_shape: int | tuple[int, ...], skill_dim: int, dtype: type | None = None
    ) -> None:
        if capacity < 1:
            raise ValueError(f"capacity must be >= 1, got {capacity}")
        shape = (state_shape,) if isinstance(state_shape, int) else tuple(state_shape)
        dtype = dtype if dtype is not None else (np.uint8 if len(shape) == 3 else np.float32)
        self.states = np.zeros((capacity, *shape), dtype=dtype)
        self.next_states = np.zeros((capacity, *shape), dtype=dtype)
        self.reward_skills = np.zeros((capacity, skill_dim), dtype=np.float32)
        self.scores = np.ones(capacity, dtype=np.float32)
        self.capacity = capacity
        self.size = 0
        self._pos = 0

    def add(self, state: np.ndarray, next_state: np.ndarray, reward_skill: np.ndarray, score: float = 1.0) -> None:
        self.states[self._pos] = state
        self.next_states[self._pos] = next_state
        self.reward_skills[self._pos] = reward_skill
        self.scores[self._pos] = score
        self._pos = (self._pos + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def sample(self, batch_size: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """A uniform minibatch: states, next states, reward skills and scores."""
        index = rng.integers(self.size, size=batch_size)
        return self.states[index], self.next_states[index], self.reward_skills[index], self.scores[index]


def phi_step(phi: MetraPhi, memory: TransitionMemory, batch_size: int, rng: np.random.Generator, weighted: bool) -> dict[str, float]:
    """One phi/lambda step on a minibatch of ``memory``: FoG's re-weighted objective, or METRA's (``weighted=False``)."""
    device = phi.log_lambda.device
    states, next_states, reward_skills, scores = (th.as_tensor(part, device=device) for part in memory.sample(batch_size, rng))
    return phi.update(states, next_states, reward_skills, weights=scores if weighted else None)


def default_phi_buffer_size(state_shape: tuple[int, ...]) -> int:
    """Transitions an online phi keeps: 100,000 states or 10,000 frames (~0.7 GB of 64x64x9 frames)."""
    return 10_000 if len(state_shape) == 3 else 100_000


def seeded_phi_weights(phi: MetraPhi, seed: int) -> None:
    """Draw ``phi``'s initial weights again from ``seed``, in place (the object, and so every holder of it, stays).

    For a phi built before anyone seeded torch (an env made before ``SAC(seed=...)``): its weights
    then depend on whatever ran before. The global torch generator is left as it was.
    """
    with th.random.fork_rng(devices=[]):
        th.manual_seed(seed)
        fresh = type(phi)(**phi._init_kwargs)
    phi.load_state_dict(fresh.state_dict())


def derived_seed(*parts: int) -> int:
    """A seed for one consumer of a user's seed, so that it does not replay another consumer's stream."""
    return int(np.random.SeedSequence([int(part) for part in parts]).generate_state(1)[0])


class OnlinePhiTrainer:
    """Trains one phi (and lambda) online from the transitions it is given: the stock path's only phi trainer.

    Every :meth:`add` stores a transition ``(s, s', z, f(s'))`` in a :class:`TransitionMemory`; every
    :meth:`train` takes ``gradient_steps`` phi/lambda steps on uniform minibatches once
    ``learning_starts`` transitions are in (FoG's objective ``f(s') r_skill + lambda * penalty``, or
    METRA's unweighted one). A single env's :class:`~sb3_fog.wrappers.IntrinsicReward` calls both
    after each of its steps; :class:`sb3_fog.PhiTrainingCallback` adds every env's transition of a
    vectorised step, then trains once.

    Example::

        >>> phi = MetraPhi(state_shape=2, skill_dim=2, net_arch=(16,))
        >>> trainer = OnlinePhiTrainer(phi, batch_size=4, learning_starts=4, seed=0)
        >>> for _ in range(4):
        ...     trainer.add(np.zeros(2), np.ones(2), np.array([0.6, 0.8]), score=1.0)
        >>> sorted(trainer.train()[0])
        ['lambda', 'lambda_loss', 'penalty', 'phi_loss', 'skill_reward']

    :param phi: the phi to train (it may be shared with the envs that read it).
    :param batch_size: minibatch size of phi steps.
    :param buffer_size: recent transitions kept; ``None``: 100,000 states or 10,000 frames.
    :param learning_starts: transitions before the first phi step (at least ``batch_size``).
    :param gradient_steps: phi steps per :meth:`train`.
    :param weighted_objective: FoG's objective, the skill reward re-weighted by the scores (the
        paper's); ``False``: METRA's.
    :param seed: seed of the minibatch sampling (or a ready generator, which is used as it is);
        ``None``: unseeded until :meth:`reseed`.
    """

    def __init__(
        self,
        phi: MetraPhi,
        batch_size: int = 256,
        buffer_size: int | None = None,
        learning_starts: int = 1_000,
        gradient_steps: int = 1,
        weighted_objective: bool = True,
        seed: int | np.random.Generator | None = None,
    ) -> None:
        if batch_size < 1 or (buffer_size is not None and buffer_size < 1):
            raise ValueError(f"batch_size and buffer_size must be >= 1, got {batch_size} and {buffer_size}")
        if learning_starts < 0 or gradient_steps < 0:
            raise ValueError(f"learning_starts and gradient_steps must be >= 0, got {learning_starts} and {gradient_steps}")
        self.phi = phi
        self.batch_size = batch_size
        self.buffer_size = buffer_size if buffer_size is not None else default_phi_buffer_size(phi.state_shape)
        # A minibatch is drawn from the memory: fewer transitions than a batch would repeat them.
        self.learning_starts = max(learning_starts, batch_size)
        self.gradient_steps = gradient_steps
        self.weighted_objective = weighted_objective
        #: whether the minibatch stream was seeded (by ``seed`` or :meth:`reseed`)
        self.seeded = seed is not None
        self.rng = np.random.default_rng(seed)
        self.memory = TransitionMemory(self.buffer_size, phi.state_shape, phi.skill_dim)
        #: the statistics of the last phi step (empty before the first)
        self.last_stats: dict[str, float] = {}

    def reseed(self, seed: int) -> None:
        """Seed the minibatch sampling from now on (in place: whoever shares the generator follows)."""
        self.rng.bit_generator.state = np.random.default_rng(seed).bit_generator.state
        self.seeded = True

    def fits(self, phi: MetraPhi, buffer_size: int) -> bool:
        """Whether this trainer's memory holds transitions of ``phi``'s states, ``buffer_size`` of them."""
        return self.memory.capacity == buffer_size and self.memory.states.shape[1:] == phi.state_shape

    def add(self, state: np.ndarray, next_state: np.ndarray, reward_skill: np.ndarray, score: float = 1.0) -> None:
        """Store one transition (what phi reads of s and s', the reward's skill vector, f(s'))."""
        self.memory.add(state, next_state, reward_skill, score)

    @property
    def ready(self) -> bool:
        """Whether enough transitions are in for phi steps."""
        return self.memory.size >= self.learning_starts

    def train(self) -> list[dict[str, Any]]:
        """Take ``gradient_steps`` phi/lambda steps if :attr:`ready`; the statistics of each (none if not ready)."""
        if not self.ready:
            return []
        stats = [phi_step(self.phi, self.memory, self.batch_size, self.rng, self.weighted_objective) for _ in range(self.gradient_steps)]
        if stats:
            self.last_stats = stats[-1]
        return stats
