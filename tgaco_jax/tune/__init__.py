"""Beyond the paper: automatic tuning of TGACO's dynamic parameters with evolution strategies.

The paper's conclusion (§5) names the follow-up work: "the adaptability of weights and
influence factors, reduce the participation of human testing and experience values, and
enable dynamic adjustment of each parameter". Its parameters were chosen by hand: Table 1
varies α, β and ρ one at a time on one 20³ map, and the heuristic weights μ1, μ2 (Eq. 8)
"need to be set according to the specific flight environment and experience" (§4.1).
This package tunes them for a *family* of maps instead.

What it does (one tune = one :class:`TuneSpec`, read from a TOML file such as
``configs/tune.toml``; the modules of this package in brackets):

* **Maps** (:mod:`~tgaco_jax.tune.family`). A generator (``city``, ``random_boxes``,
  ``walls``, ``terrain``) with one shape and fill builds the training maps and the
  kept-apart test maps from two *disjoint* lists of seeds. Every map is scored against a
  per-map reference ``f_ref`` (default: the exact optimum of Eq. (1),
  :func:`~tgaco_jax.planners.optimal.optimal`), so that a run's score ``f / f_ref ≥ 1``
  means the same on every map; a run that finds no path scores the finite ``fail_penalty``.
* **Search space** (:mod:`~tgaco_jax.tune.space`). Each tuned parameter lives in an
  unconstrained coordinate ``z``, mapped into its valid range (``PARAM_RANGES``, tightened
  by the config's ``bounds``); the *μ balance* is ``μ2 = sigmoid(z)``, ``μ1 = 1 − μ2``.
* **Gradient** (:mod:`~tgaco_jax.tune.es`, :mod:`~tgaco_jax.tune.evaluator`). Each step
  draws ``pairs`` directions ``ε_i ~ N(0, I)`` and evaluates the antithetic candidates
  ``z ± σ·ε_i`` and the centre ``z`` on every training map with ``seeds_per_map`` colony
  seeds — every run of the step in *one* batched, compiled call
  (:func:`tgaco_jax.batch.run_batch` over the stacked maps). The candidates of a step
  share the colony seeds (common random numbers), the fitness of a candidate is its mean
  score, and the fitness is shaped by centred ranks (Salimans et al., 2017):
  ``g = Σ_i (u⁺_i − u⁻_i)·ε_i / (2·pairs·σ)``. An optax optimizer (``adam`` by default)
  applies ``g`` to ``z``.
* **Objective.** ``f`` is Eq. (1) with the paper's weights λ1 = 0.8, λ2 = 0.2 (Table 2);
  the λ's define what "better" means and are never tuned.
* **State** (:mod:`~tgaco_jax.tune.run`). After every step ``state.npz`` (step, z,
  optimizer state, history, the spec's fingerprint) is written atomically to ``out_dir``;
  ``resume=True`` continues from it. The ES noise of step ``t`` is
  ``fold_in(key(seed), t)``, so a resumed tune is identical to an uninterrupted one.
* **Report** (:mod:`~tgaco_jax.tune.report`). On the kept-apart test maps, at the same
  budget (ants × iterations) and with the same colony seeds: the tuned parameters,
  :data:`~tgaco_jax.params.PAPER_DEFAULTS`, and the best set of the Table 1 grid
  (α ∈ {1..5}, β ∈ {1, 3, 5, 7, 9}, ρ ∈ {0.2, 0.4, 0.5, 0.6, 0.8} one at a time around
  α = 1, β = 5, ρ = 0.5), which is chosen on the *training* maps. A convergence plot
  (:func:`tgaco_jax.viz.plot_tune`) shows the fitness and the parameters per step.

Seeds never overlap: training and test maps come from disjoint map seeds; the colony
seeds of the test evaluation are below ``train_seed_offset`` and every training colony
seed (ES steps, grid selection) is at or above it.

Command line: ``tgaco tune --config configs/tune.toml --out out/tune`` (or
``python -m tgaco_jax.tune --config ... --out ...``).
"""

from ..viz import plot_tune
from .es import ESState, EvolutionStrategy, Population, centred_ranks
from .evaluator import Evaluator, evaluate
from .family import Family, prepare_family
from .report import TuneResult, report_markdown
from .run import strategy, tune
from .space import Z_MAX, Dim, ParamSpace
from .spec import (
    OBJECTIVE_WEIGHTS,
    SEED_BLOCK,
    TUNABLE,
    TuneSpec,
    load_tune_config,
    paper_defaults,
    train_seeds,
    tune_spec_from_dict,
)

__all__ = [
    "TUNABLE",
    "OBJECTIVE_WEIGHTS",
    "Z_MAX",
    "SEED_BLOCK",
    "Dim",
    "ParamSpace",
    "TuneSpec",
    "TuneResult",
    "load_tune_config",
    "tune_spec_from_dict",
    "Family",
    "prepare_family",
    "Evaluator",
    "evaluate",
    "centred_ranks",
    "ESState",
    "Population",
    "EvolutionStrategy",
    "strategy",
    "paper_defaults",
    "train_seeds",
    "report_markdown",
    "tune",
    "plot_tune",
]

# the names of the single-module tune (tests use them)
_Evaluator = Evaluator
_train_seeds = train_seeds
