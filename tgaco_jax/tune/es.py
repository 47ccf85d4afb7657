"""The evolution strategy of a tune: antithetic sampling, rank shaping, an optax update.

An ask/tell interface over a state pytree (as in evosax): :meth:`EvolutionStrategy.init`
makes the :class:`ESState` (the centre ``z`` and the optimizer's state),
:meth:`~EvolutionStrategy.ask` draws the candidates of one step from a key that the
caller passes (the strategy never makes, derives or keeps a key), and
:meth:`~EvolutionStrategy.tell` turns their fitness into the next state.

Each step draws ``pairs`` directions ``ε_i ~ N(0, I)`` and asks for the antithetic
candidates ``z ± σ·ε_i`` and the centre ``z``; the fitness (lower is better) is shaped by
centred ranks (Salimans et al., 2017) or z-scores, and
``g = Σ_i (u⁺_i − u⁻_i)·ε_i / (2·pairs·σ)`` (an estimate of the gradient of the smoothed
fitness) goes to an optax optimizer, which steps *against* it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .space import Z_MAX

__all__ = ["ESState", "Population", "EvolutionStrategy", "centred_ranks", "shape_fitness"]


class ESState(NamedTuple):
    """The state of the strategy: the centre and the optimizer's state (a pytree)."""

    z: np.ndarray  # float32[d], the centre
    opt_state: Any  # the optax state


class Population(NamedTuple):
    """The candidates of one step: ``z = [z + σε, z − σε, z]`` (the centre last) and ``ε``."""

    z: np.ndarray  # float64[2P + 1, d], clipped to [−Z_MAX, Z_MAX]
    eps: np.ndarray  # float64[P, d]


def centred_ranks(x) -> np.ndarray:
    """Fitness shaping: ranks mapped to ``[−0.5, 0.5]``, ties sharing their mean rank.

    Salimans et al. (2017), "Evolution Strategies as a Scalable Alternative to RL": the
    update depends only on the order of the candidates, not on outliers (a failed run's
    penalty, a lucky seed).
    """
    x = np.asarray(x, np.float64)
    n = x.size
    if n < 2:
        return np.zeros(n)
    order = np.argsort(x, kind="stable")
    ranks = np.empty(n)
    ranks[order] = np.arange(n, dtype=np.float64)
    for v in np.unique(x):  # ties: the mean of their ranks
        m = x == v
        if m.sum() > 1:
            ranks[m] = ranks[m].mean()
    return ranks / (n - 1) - 0.5


def shape_fitness(fit: np.ndarray, how: str) -> np.ndarray:
    """The shaped fitness: ``centred_ranks``, or else z-scores (zero when all are equal)."""
    if how == "centred_ranks":
        return centred_ranks(fit)
    sd = fit.std()
    return (fit - fit.mean()) / sd if sd > 0 else np.zeros_like(fit)


@dataclass(frozen=True)
class EvolutionStrategy:
    """Antithetic ES with an optax optimizer (``getattr(optax, optimizer)(learning_rate)``)."""

    pairs: int  # antithetic pairs per step
    sigma: float  # σ, the noise scale in z
    shaping: str  # "centred_ranks" | "zscore"
    optimizer: str  # an optax optimizer: adam, adamw, sgd, rmsprop
    learning_rate: float

    @property
    def tx(self):
        """The optax optimizer."""
        import optax

        return getattr(optax, self.optimizer)(self.learning_rate)

    def init(self, z0) -> ESState:
        """The state at the centre ``z0 float32[d]``."""
        return ESState(np.asarray(z0, np.float32), self.tx.init(jnp.asarray(z0)))

    def ask(self, key, state: ESState) -> Population:
        """The candidates of one step, drawn with ``key``."""
        P, d = self.pairs, state.z.shape[0]
        eps = np.asarray(jax.random.normal(key, (P, d), jnp.float32), np.float64)
        zc = np.asarray(state.z, np.float64)
        cands = np.concatenate([zc + self.sigma * eps, zc - self.sigma * eps, zc[None]])
        return Population(np.clip(cands, -Z_MAX, Z_MAX), eps)

    def tell(self, state: ESState, population: Population, fitness) -> tuple[ESState, np.ndarray]:
        """The next state from the fitness of ``population`` (lower = better; the centre's,
        last, is not used): ``(state, g)`` with ``g float64[d]`` the gradient estimate."""
        import optax

        P, eps = self.pairs, population.eps
        u = shape_fitness(np.asarray(fitness)[: 2 * P], self.shaping)
        g = ((u[:P] - u[P:]) @ eps) / (2 * P * self.sigma)
        g32 = jnp.asarray(g, jnp.float32)
        z32 = jnp.asarray(state.z, jnp.float32)
        updates, opt_state = self.tx.update(g32, state.opt_state, z32)
        z_new = np.clip(np.asarray(optax.apply_updates(z32, updates), np.float32), -Z_MAX, Z_MAX)
        return ESState(z_new.astype(np.float32), opt_state), g
