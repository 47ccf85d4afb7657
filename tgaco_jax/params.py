"""Static config and colony parameters, their presets and their TOML tables.

Three kinds of value, never mixed (STYLE):

* :class:`Config` is static: a frozen, hashable dataclass of everything that changes shapes
  or program structure (ants, iterations, step budget, the plug-ins). Changing it recompiles.
* :class:`ColonyParams` is dynamic: a pytree of float32 scalars (or of equal-length float32
  vectors for a sweep): the colony's hyperparameters α, β, ρ, Q, τ0, ... Changing it never
  recompiles. Build it with :func:`make_colony_params`, the one constructor that converts
  and validates every value.
* the problem (λ1, λ2 and the limits of Eqs. 1–4) is :class:`~tgaco_jax.problem.Problem`,
  shared by every planner; the corner rule belongs to the map
  (:class:`~tgaco_jax.world.World`).

A user's flat ``params`` dict (``--set``, a TOML ``[params]`` table, ``plan(params=...)``)
may hold keys of both the colony and the problem: :func:`split_params` sorts them.
"""

from __future__ import annotations

import dataclasses
import math
import re
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from .errors import InputError, InputTypeError, clip, exact, show
from .problem import ANGLE_UNITS, PROBLEM_DEFAULTS, PROBLEM_RANGES, Problem, make_problem
from .schema import INT_PATTERN, NUMBER_PATTERN

__all__ = [
    "Config",
    "ColonyParams",
    "COLONY_RANGES",
    "COLONY_DEFAULTS",
    "PARAM_RANGES",
    "PAPER_DEFAULTS",
    "make_colony_params",
    "split_params",
    "check_params",
    "check_seed",
    "show",
    "params_to_dict",
    "load_toml",
    "config_from_dict",
    "parse_overrides",
    "ALGORITHM_PRESETS",
    "preset",
    "resolve",
]


class ColonyParams(NamedTuple):
    """The colony's dynamic hyperparameters (float32 scalars). Each field names the paper's symbol."""

    alpha: Any  # α, pheromone exponent (Eq. 6)
    beta: Any  # β, heuristic exponent (Eq. 6)
    rho: Any  # ρ, evaporation rate (Eqs. 7, 10)
    q: Any  # Q, deposit constant (Eqs. 7, 11)
    tau0: Any  # τ0, initial pheromone
    tau_min: Any  # lower pheromone bound (0 = none)
    tau_max: Any  # upper pheromone bound (inf = none)
    mu1: Any  # μ1, weight of the distance heuristic 1/d_ij (Eq. 8)
    mu2: Any  # μ2, weight of the target guidance T_G (Eq. 8)
    straightness: Any  # TGACO-plus: heuristic bonus for keeping the previous move (0 = off)
    geodesic: Any  # TGACO-plus: weight of the geodesic distance-to-goal term (0 = off)
    turn_penalty: Any  # TGACO-plus: log-weight lost per 90° of turn into a move (0 = off)


#: Valid range of every colony parameter: (low, high, low_inclusive, high_inclusive).
COLONY_RANGES: dict[str, tuple[float, float, bool, bool]] = {
    "alpha": (0.0, 50.0, True, True),
    "beta": (0.0, 50.0, True, True),
    "rho": (0.0, 1.0, True, True),
    "q": (0.0, math.inf, False, False),
    "tau0": (0.0, math.inf, False, False),
    "tau_min": (0.0, math.inf, True, False),
    "tau_max": (0.0, math.inf, False, True),
    "mu1": (0.0, math.inf, True, False),
    "mu2": (0.0, math.inf, True, False),
    "straightness": (0.0, math.inf, True, False),
    "geodesic": (0.0, math.inf, True, False),
    "turn_penalty": (0.0, math.inf, True, False),
}

#: The paper's colony parameters (§4.1–4.2) and the project's choices where the paper gives
#: none (DESIGN §3). Q and τ0 are not in the paper: τ0 = 1 and Q = 10. With α = 1 only their
#: ratio matters (τ scaled by a constant leaves Eq. 6 unchanged: Q = 100 with τ0 = 1 is the
#: colony of Q = 10 with τ0 = 0.1 up to float rounding; mechanisms.md finds the same f). Q/τ0 = 10 was chosen so that the deposit
#: Q/f over ρ = 0.2 is about τ0 for f ≈ 50 (a straight 20³ path); the project's 20³ maps give
#: f ≈ 85–135 in degrees, so the deposit is 0.4–0.6 τ0 there; f's sensitivity to Q/τ0 (1, 10,
#: 100) is in experiments/results/mechanisms.md (at most 0.4 x the optimum, on paper-open-20).
COLONY_DEFAULTS: dict[str, float] = {
    "alpha": 1.0,
    "beta": 9.0,
    "rho": 0.2,
    "q": 10.0,
    "tau0": 1.0,
    "tau_min": 0.0,
    "tau_max": math.inf,
    "mu1": 0.02,
    "mu2": 0.98,
    "straightness": 0.0,
    "geodesic": 0.0,
    "turn_penalty": 0.0,
}

#: Every key a user's flat ``params`` dict may hold: the colony's and the problem's.
PARAM_RANGES: dict[str, tuple[float, float, bool, bool]] = {**COLONY_RANGES, **PROBLEM_RANGES}
#: The defaults of every key of :data:`PARAM_RANGES`.
PAPER_DEFAULTS: dict[str, float] = {**COLONY_DEFAULTS, **PROBLEM_DEFAULTS}

#: What each key of :data:`PARAM_RANGES` means (``tgaco params`` prints these).
PARAM_HELP: dict[str, str] = {
    "alpha": "pheromone exponent α (Eq. 6)",
    "beta": "heuristic exponent β (Eq. 6)",
    "rho": "evaporation rate ρ (Eqs. 7, 10)",
    "q": "deposit constant Q (Eqs. 7, 11)",
    "tau0": "initial pheromone τ0",
    "tau_min": "lower pheromone bound (0 = none)",
    "tau_max": "upper pheromone bound (inf = none)",
    "mu1": "weight μ1 of the distance heuristic 1/d_ij (Eq. 8)",
    "mu2": "weight μ2 of the target guidance T_G (Eq. 8)",
    "straightness": "TGACO-plus: heuristic bonus for keeping the previous move (0 = off)",
    "geodesic": "TGACO-plus: weight of the geodesic distance-to-goal pull (0 = off)",
    "turn_penalty": "TGACO-plus: log-weight lost per 90° of turn into a move (0 = off)",
    "lambda1": "weight λ1 of the path length in f (Eq. 1)",
    "lambda2": "weight λ2 of the summed turn angle in f (Eq. 1), per angle_unit",
    "max_turn_deg": "largest turn between two moves, degrees (Eq. 2)",
    "max_pitch_deg": "largest climb or dive angle of a move, degrees (Eq. 3)",
    "l_max": "longest allowed path (Eq. 4; inf = none)",
    "angle_unit": "unit of θ in f (Eq. 1): deg or rad (the paper does not say)",
}

#: What each static :class:`Config` key means (``tgaco params`` prints these); changing one
#: compiles a new program.
CONFIG_HELP: dict[str, str] = {
    "n_ants": "ants per iteration (m in Eqs. 7 and 11)",
    "n_iters": "iterations of the colony",
    "max_steps": "step budget of one walk (0 = 4·(X+Y+Z) of the map)",
    "early_fraction": "share of the iterations in which only the best-so-far path deposits (Eq. 11)",
    "pheromone": "node (one τ per cell, Eq. 10) or edge (one τ per cell and move, Eq. 7)",
    "heuristic": "target (Eqs. 8-9), goal (1/d(j, goal)) or step (1/d_ij, Eq. 5)",
    "deadlock": "backtrack (anti-deadlock, §3.3) or fail (a stuck ant fails)",
    "dead_marks": "walk (a dead cell stays blocked for the walk) or release (the paper's §3.3: "
    "released at the next forward move; a cell dead twice stays dead)",
    "deposit": "tgaco (Eq. 11) or ant_system (Eq. 7: Q/L_k by every successful ant)",
    "chunk": "steps per inner lax.scan (speed only; never changes a result)",
    "postopt": "TGACO-plus: shortcut loops and detours of every returned path",
    "geo_field": "TGACO-plus: compute the geodesic distance-to-goal field (needed by geodesic)",
    "geo_scale": "fixed or detour: how the geodesic weight is scaled",
    "geo_cells": "budget of the geodesic field in cells: on a bigger map it covers the paths "
    "up to a radius (2 at most, 1.05 at least) whose region fits it (0 = no budget)",
    "refine": "none or tube: refine the returned path by the exact search of f in its tube "
    "(host, after the colony; never makes f worse)",
    "refine_radius": "the tube's Chebyshev radius in cells (refine = tube)",
    "refine_rounds": "tube searches at most, each around the last one's path, while f improves",
    "refine_budget": "states a tube search may expand; past it, the radius is halved",
    "refine_window": "a longer path is refined in stretches of this many moves (0 = whole)",
}

PHEROMONES = ("node", "edge")
HEURISTICS = ("target", "goal", "step")
DEADLOCKS = ("backtrack", "fail")
DEAD_MARKS = ("walk", "release")
DEPOSITS = ("tgaco", "ant_system")
GEO_SCALES = ("fixed", "detour")
REFINES = ("none", "tube")
#: Config fields that act on the host after the compiled colony: not part of its program.
HOST_FIELDS = (
    "geo_cells",
    "refine",
    "refine_radius",
    "refine_rounds",
    "refine_budget",
    "refine_window",
)


#: The planners that come with the package (``tgaco_jax.api.ALGORITHMS`` is the registry,
#: which starts with these); here so that the command line can list them without JAX.
BUILTIN_ALGORITHMS: tuple[str, ...] = ("tgaco", "aco", "tgaco-plus", "astar", "optimal")


def key_table() -> list[tuple[str, str, str, str, str]]:
    """Every ``--set`` key: (key, kind, default, allowed, meaning), as ``tgaco params`` prints.

    kind: ``colony`` (dynamic, never recompiles), ``problem`` (what a good path is, Eqs.
    1-4; dynamic) or ``config`` (static: a new value compiles once more)."""
    rows = []
    for k in PARAM_RANGES:
        kind = "colony" if k in COLONY_RANGES else "problem"
        rows.append((k, kind, _num_text(PAPER_DEFAULTS[k]), _range_text(k), PARAM_HELP[k]))
    rows.append(("angle_unit", "problem", "deg", " | ".join(ANGLE_UNITS), PARAM_HELP["angle_unit"]))
    choices = {
        "pheromone": PHEROMONES,
        "heuristic": HEURISTICS,
        "deadlock": DEADLOCKS,
        "dead_marks": DEAD_MARKS,
        "deposit": DEPOSITS,
        "geo_scale": GEO_SCALES,
        "refine": REFINES,
    }
    for f in dataclasses.fields(Config):
        default = f.default
        if f.name in choices:
            allowed = " | ".join(choices[f.name])
        elif isinstance(default, bool):
            allowed = "true | false"
        elif f.name == "early_fraction":
            allowed = "[0, 1]"
        elif f.name in ("max_steps", "refine_radius", "geo_cells"):
            allowed = "integer >= 0"
        elif f.name == "refine_window":
            allowed = "0 | integer >= 3"
        else:
            allowed = "integer >= 1"
        shown = str(default).lower() if isinstance(default, bool) else _num_text(default)
        rows.append((f.name, "config", shown, allowed, CONFIG_HELP[f.name]))
    return rows


def _num_text(v: Any) -> str:
    if isinstance(v, float):
        return "inf" if math.isinf(v) else f"{v:g}"
    return str(v)


@dataclasses.dataclass(frozen=True)
class Config:
    """Static configuration: whatever changes shapes or program structure (recompiles).

    Attributes:
      n_ants: ants per iteration (m in Eqs. 7 and 11).
      n_iters: iterations of the colony.
      max_steps: step budget of one walk (a forward move or a backtrack is one step);
        0 = automatic, ``4·(X+Y+Z)`` of the map.
      early_fraction: the share of the iterations in which only the best-so-far path
        deposits (Eq. 11, "the early of iteration").
      pheromone: ``node`` (one τ per cell, Eq. 10) or ``edge`` (one τ per cell × move, Eq. 7).
      heuristic: ``target`` (Eqs. 8–9), ``goal`` (1/d(j, goal)) or ``step`` (1/d_ij, Eq. 5).
      deadlock: ``backtrack`` (anti-deadlock, §3.3) or ``fail`` (a stuck ant fails).
      dead_marks: how long a backtracking ant's dead mark lasts: ``walk`` (the rest of the
        walk: each cell entered at most once, the project's default) or ``release`` (the
        paper's §3.3: the marks of a dead end are released when the ant next moves forward;
        a cell that dies a second time in one walk stays dead, so every walk ends within
        5·N steps whatever the budget — see :mod:`tgaco_jax.engine.walk`).
      deposit: ``tgaco`` (Eq. 11: best-so-far early, every ant later) or ``ant_system``
        (Eq. 7: every successful ant, Q/L_k).
      chunk: steps per inner ``lax.scan``; the walk stops early between chunks once every
        ant has finished.
      postopt: TGACO-plus: shortcut loops and detours of every returned path before it is
        scored and deposits (never makes f worse; see ``engine/postopt.py``).
      geo_field: TGACO-plus: compute the geodesic distance-to-goal field of the map once, so
        that the dynamic weight ``geodesic`` can pull the ants along it. Off, ``geodesic``
        must be 0.
      geo_scale: ``fixed`` (the pull's weight is ``geodesic``) or ``detour`` (it is
        ``geodesic × (D(start)/octile(start, goal) − 1)``: no pull where the obstacles do not
        bend the way, a strong one through a maze).
      geo_cells: the geodesic field's budget of cells (a host step: never recompiles). The
        field covers the cells on the paths from the start at most a radius times the
        shortest (cells outside count as unable to reach the goal: a wall to the ants); the
        radius is 2 where the map has at most ``geo_cells`` cells or the radius-2 region
        fits them, and shrinks (to 1.05 at least) until it does on a bigger one — so a long
        query of a big map costs about ``geo_cells`` cells of search, not the map's. 0: no
        budget. ``extras["geodesic"]`` says what a run's field covered; see
        :func:`tgaco_jax.engine.geodesic.geodesic_field`.
      refine: ``none`` or ``tube``: after the colony, replace its best path by the least-f
        path among the cells within ``refine_radius`` of it (the exact search of
        ``planners/optimal.py`` restricted to that tube; never makes f worse; see
        ``planners/refine.py``). A host step: changing it (or the two below) never
        recompiles the colony.
      refine_radius: the tube's Chebyshev radius in cells.
      refine_rounds: how many tube searches at most, each around the previous one's path,
        stopping once a search changes nothing.
      refine_budget: the most states one tube search may expand (about 15 µs each); a
        search that spends it is tried again at half the radius (a maze's wide tube is
        costly: turning makes nearly all 27 states of each cell worth a look).
      refine_window: a path of more moves is refined stretch by stretch, ``refine_window``
        moves each (every second round shifted by half), so that the work grows with the
        path's length; 0 = the whole path in one search.
    """

    n_ants: int = 50
    n_iters: int = 50
    max_steps: int = 0
    early_fraction: float = 1.0 / 3.0
    pheromone: str = "node"
    heuristic: str = "target"
    deadlock: str = "backtrack"
    dead_marks: str = "walk"
    deposit: str = "tgaco"
    chunk: int = 8
    postopt: bool = False
    geo_field: bool = False
    geo_scale: str = "fixed"
    geo_cells: int = 4194304  # 2**22, engine.geodesic.GEO_CELLS
    refine: str = "none"
    refine_radius: int = 4
    refine_rounds: int = 3
    refine_budget: int = 15000
    refine_window: int = 64

    def __post_init__(self):
        for name in (
            "n_ants",
            "n_iters",
            "chunk",
            "max_steps",
            "geo_cells",
            "refine_radius",
            "refine_rounds",
            "refine_budget",
            "refine_window",
        ):
            # NumPy integers are integers
            v = getattr(self, name)
            if isinstance(v, np.integer):
                object.__setattr__(self, name, int(v))
        for name in ("n_ants", "n_iters", "chunk", "refine_rounds", "refine_budget"):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or v < 1:
                raise InputError(f"config.{name} must be a positive integer, got {v!r}")
        if (
            not isinstance(self.max_steps, int)
            or isinstance(self.max_steps, bool)
            or self.max_steps < 0
        ):
            raise InputError(
                f"config.max_steps must be an integer >= 0 (0 = automatic), got {self.max_steps!r}"
            )
        gc = self.geo_cells
        if not isinstance(gc, int) or isinstance(gc, bool) or gc < 0:
            raise InputError(
                f"config.geo_cells must be an integer >= 0 (cells; 0 = no budget), got {gc!r}"
            )
        r = self.refine_radius
        if not isinstance(r, int) or isinstance(r, bool) or r < 0:
            raise InputError(f"config.refine_radius must be an integer >= 0, got {r!r}")
        w = self.refine_window
        if not isinstance(w, int) or isinstance(w, bool) or w < 0 or w in (1, 2):
            raise InputError(
                f"config.refine_window must be 0 (the whole path) or an integer >= 3 (a stretch "
                f"of fewer moves, its two end moves held, cannot change), got {w!r}"
            )
        ef = self.early_fraction
        if isinstance(ef, bool) or not isinstance(ef, int | float | np.integer | np.floating):
            raise InputTypeError(f"config.early_fraction must be a number in [0, 1], got {ef!r}")
        if not (0.0 <= float(ef) <= 1.0):
            raise InputError(f"config.early_fraction must be in [0, 1], got {ef!r}")
        object.__setattr__(self, "early_fraction", float(ef))
        for name, allowed in (
            ("pheromone", PHEROMONES),
            ("heuristic", HEURISTICS),
            ("deadlock", DEADLOCKS),
            ("dead_marks", DEAD_MARKS),
            ("deposit", DEPOSITS),
            ("geo_scale", GEO_SCALES),
            ("refine", REFINES),
        ):
            v = getattr(self, name)
            if v not in allowed:
                raise InputError(
                    f"config.{name} = {v!r} is not allowed; allowed: {', '.join(allowed)}"
                )
        for name in ("postopt", "geo_field"):
            if not isinstance(getattr(self, name), bool):
                raise InputError(
                    f"config.{name} must be true or false, got {getattr(self, name)!r}"
                )

    def replace(self, **changes) -> Config:
        return dataclasses.replace(self, **changes)

    def engine(self) -> Config:
        """This config without its host-only fields (:data:`HOST_FIELDS` at their defaults):
        what the compiled colony depends on, so the key of its program."""
        defaults = _HOST_DEFAULTS
        return (
            self
            if all(getattr(self, k) == v for k, v in defaults.items())
            else self.replace(**defaults)
        )

    def steps_for(self, shape) -> int:
        """The step budget for a map of ``shape``."""
        return int(self.max_steps) if self.max_steps > 0 else 4 * int(sum(shape))


#: The defaults of the host-only fields (what :meth:`Config.engine` resets).
_HOST_DEFAULTS: dict[str, Any] = {
    f.name: f.default for f in dataclasses.fields(Config) if f.name in HOST_FIELDS
}

#: Algorithm presets: the static config and parameter changes that make each colony.
ALGORITHM_PRESETS: dict[str, tuple[dict[str, Any], dict[str, float]]] = {
    "tgaco": ({}, {}),
    # classic ACO scores its ants by length (Eq. 7's L_k: the ant_system deposit rule)
    "aco": (
        {"pheromone": "edge", "heuristic": "goal", "deadlock": "fail", "deposit": "ant_system"},
        {},
    ),
    # TGACO-plus (issue 8, the project's own): the faithful engine plus a straightness
    # reward and a geodesic pull scaled by how much the obstacles bend the way
    # (experiments/ablation.py measures every switch; the edge pheromone and path
    # post-optimisation switches exist but did not pay for their time there, so the preset
    # leaves them off). Straightness 6 with a graded turn penalty of 1 (was straightness 8
    # alone): on the MovingAI Simple level f / optimum 1.074 instead of 1.125 over 100
    # scenarios, and the same or better on the paper and walls maps (experiments/results/
    # real_maps.md, docs/real-maps.md). The tube refinement (issue
    # 17): the exact search of f among the cells within 4 of the colony's path, up to three
    # times — 1.074 -> 1.007 on Simple (worst 1.364 -> 1.081), in milliseconds.
    "tgaco-plus": (
        {"geo_field": True, "geo_scale": "detour", "refine": "tube"},
        {"straightness": 6.0, "geodesic": 12.0, "turn_penalty": 1.0},
    ),
}


def preset(algorithm: str) -> tuple[Config, dict[str, float]]:
    """The default config and the parameter overrides of a colony algorithm."""
    if algorithm not in ALGORITHM_PRESETS:
        raise InputError(
            f"unknown colony algorithm {algorithm!r}; allowed: {', '.join(ALGORITHM_PRESETS)}"
        )
    cfg, par = ALGORITHM_PRESETS[algorithm]
    return Config(**cfg), dict(par)


def check_seed(seed, *, where: str = "seed") -> int:
    """A seed as an int in ``[0, 2**32)`` (``jax.random.key`` keeps 32 bits: larger seeds
    would silently alias smaller ones), else ``ValueError``."""
    if not isinstance(seed, bool) and hasattr(seed, "shape") and hasattr(seed, "dtype"):
        a = np.asarray(seed)  # a NumPy or JAX integer scalar
        if a.shape == () and a.dtype.kind in "iu":
            seed = int(a)
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer):
        raise InputTypeError(f"{where}: a seed must be an integer, got {show(seed)}")
    if not 0 <= int(seed) < 2**32:
        raise InputError(f"{where}: a seed must be in [0, 2**32), got {seed}")
    return int(seed)


def _range_text(name: str) -> str:
    lo, hi, lo_inc, hi_inc = PARAM_RANGES[name]
    return f"{'[' if lo_inc else '('}{lo:g}, {hi:g}{']' if hi_inc else ')'}"


_F32_MAX = float(np.finfo(np.float32).max)
_F32_TINY = float(np.finfo(np.float32).smallest_subnormal)  # smaller magnitudes become 0


def _numbers(v: Any, where: str, k: str) -> np.ndarray:
    """``v`` (a number, or a list/array of numbers for a sweep) as float64; a bool, a
    string or anything else is an ``InputTypeError`` that shows the value as given."""
    try:
        a = np.asarray(v)
    except (TypeError, ValueError):
        a = np.asarray(None)
    if isinstance(v, bool) or a.dtype == object or a.dtype.kind not in "iuf":
        raise InputTypeError(f"{where}: parameter {k!r} must be a number, got {show(v)}")
    return a.astype(np.float64)


def _in_range(a: np.ndarray, lo: float, hi: float, lo_inc: bool, hi_inc: bool) -> np.ndarray:
    return (a >= lo if lo_inc else a > lo) & (a <= hi if hi_inc else a < hi)


def check_params(values: Mapping[str, Any], *, where: str = "params") -> None:
    """Raise ``ValueError`` naming the first unknown key, non-number, NaN or out-of-range
    value, or a value whose float32 (what the engine runs on) is out of range (``q = 1e39``
    would be inf, ``tau0 = 1e-50`` would be 0).

    Keys may be colony parameters or problem fields (:data:`PARAM_RANGES`).
    """
    if not isinstance(values, Mapping):
        raise InputTypeError(
            f"{where}: parameters must be a table of name = value, got {show(values)}"
        )
    for k, v in values.items():
        if k == "angle_unit":  # the one word among the numbers: the unit of θ in Eq. (1)
            if v not in ANGLE_UNITS:
                raise InputError(
                    f"{where}: angle_unit = {show(v)} is not allowed; allowed: "
                    f"{', '.join(ANGLE_UNITS)}"
                )
            continue
        if k not in PARAM_RANGES:
            raise InputError(
                f"{where}: unknown parameter {k!r}; allowed: "
                f"{', '.join([*PARAM_RANGES, 'angle_unit'])}"
            )
        a = _numbers(v, where, k)
        if np.isnan(a).any():
            raise InputError(f"{where}: parameter {k!r} is NaN; allowed: {_range_text(k)}")
        lo, hi, lo_inc, hi_inc = PARAM_RANGES[k]
        ok = _in_range(a, lo, hi, lo_inc, hi_inc)
        if not np.all(ok):
            bad = float(a[~ok].ravel()[0])
            raise InputError(
                f"{where}: parameter {k!r} = {exact(bad)} is out of range; allowed: {_range_text(k)}"
            )
        with np.errstate(over="ignore", under="ignore"):
            f32 = a.astype(np.float32).astype(np.float64)  # what the engine runs on
        ok32 = _in_range(f32, lo, hi, lo_inc, hi_inc)
        if not np.all(ok32):
            bad, got = float(a[~ok32].ravel()[0]), float(f32[~ok32].ravel()[0])
            raise InputError(
                f"{where}: parameter {k!r} = {bad:g} becomes {got:g} in the engine's float32 "
                f"(magnitudes {_F32_TINY:.1e} to {_F32_MAX:.1e}); allowed: {_range_text(k)}"
            )


def param_value(key: str, value: Any, where: str = "params") -> Any:
    """A checked flat-params value as stored: ``angle_unit`` a word, every other key a float
    (one number: a list or an array is an error naming ``where`` and the key)."""
    if key == "angle_unit":
        return str(value)
    if isinstance(value, list | tuple | dict) or np.ndim(value) != 0:
        raise InputTypeError(
            f"{where}: {key} must be one number, got {show(value)} (one parameter set holds one "
            "value a key; several values are an axis of a sweep)"
        )
    try:
        return float(value)
    except (TypeError, ValueError, OverflowError):
        raise InputTypeError(f"{where}: {key} must be a number, got {show(value)}") from None


def split_params(values: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """A user's flat params dict as ``(colony, problem)`` dicts (keys are not validated)."""
    problem_keys = {*PROBLEM_RANGES, "angle_unit"}
    colony = {k: v for k, v in values.items() if k not in problem_keys}
    problem = {k: v for k, v in values.items() if k in problem_keys}
    return colony, problem


def make_colony_params(
    base: Mapping[str, Any] | ColonyParams | None = None,
    /,
    *,
    where: str = "params",
    **overrides,
) -> ColonyParams:
    """The one constructor of :class:`ColonyParams`: defaults, then ``base``, then ``overrides``.

    Every value is validated and converted to a float32 array (scalars for a single
    plan; equal-length vectors for a sweep), so Python floats never cause retraces.
    """
    import jax.numpy as jnp

    values: dict[str, Any] = dict(COLONY_DEFAULTS)
    if isinstance(base, ColonyParams):
        base = base._asdict()
    for source in (base or {}, overrides):
        check_params(source, where=where)
        bad = sorted(set(source) - set(COLONY_RANGES))
        if bad:
            raise InputError(
                f"{where}: {bad[0]!r} is a problem field, not a colony parameter; pass it in "
                "the Problem"
            )
        values.update(source)
    tmin = np.asarray(values["tau_min"], np.float64)
    tmax = np.asarray(values["tau_max"], np.float64)
    if np.any(tmin > tmax):
        raise InputError(f"{where}: tau_min must not exceed tau_max")
    return ColonyParams(
        **{k: jnp.asarray(np.asarray(values[k], dtype=np.float32)) for k in ColonyParams._fields}
    )


def params_to_dict(p: NamedTuple) -> dict[str, float]:
    """Plain Python floats (for JSON); batched fields become lists."""
    out = {}
    for k, v in p._asdict().items():
        a = np.asarray(v, dtype=np.float64)
        out[k] = float(a) if a.ndim == 0 else a.tolist()
    return out


def load_toml(path: str | Path) -> dict[str, Any]:
    """Read a TOML file; a syntax error names the file."""
    from .provenance import read_text_input

    text = read_text_input(path, "TOML file")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise InputError(f"{path}: invalid TOML: {clip(str(e), 200)}") from None
    except RecursionError:
        raise InputError(f"{path}: invalid TOML: values nested too deeply") from None


def config_from_dict(
    d: Mapping[str, Any], *, where: str = "config", base: Config | None = None
) -> Config:
    """A :class:`Config` from a ``[config]`` table; unknown keys name the key and ``where``."""
    if not isinstance(d, Mapping):
        raise InputTypeError(f"{where}: the config must be a table of key = value, got {show(d)}")
    fields = {f.name for f in dataclasses.fields(Config)}
    for k in d:
        if k == "rule":
            raise InputError(
                f"{where}: 'rule' is not a config key: the corner rule belongs to the map "
                "(pass rule= to plan, --rule on the command line, or a top-level rule key)"
            )
        if k not in fields:
            raise InputError(
                f"{where}: unknown config key {k!r}; allowed: {', '.join(sorted(fields))}"
            )
    try:
        return (base or Config()).replace(**dict(d))
    except ValueError as e:
        raise InputError(f"{where}: {e}") from None


#: Numbers on the command line, read as the file readers read them (ASCII digits only).
_FLOAT_TEXT = re.compile(NUMBER_PATTERN)
_INT_TEXT = re.compile(INT_PATTERN)


def _parse_config_value(item: str, k: str, v: str, where: str):
    typ = type(getattr(Config(), k))
    try:
        if typ is bool:
            if v.lower() not in ("true", "false", "1", "0"):
                raise ValueError
            return v.lower() in ("true", "1")
        if typ is int and not _INT_TEXT.fullmatch(v):
            raise ValueError
        if typ is float and not _FLOAT_TEXT.fullmatch(v):
            raise ValueError
        return typ(v)
    except ValueError:
        raise InputError(
            f"{where} {clip(item, 60)!r}: {k} must be of type {typ.__name__}"
        ) from None


def parse_overrides(
    items: list[str] | None, *, where: str = "--set"
) -> tuple[dict[str, float], dict[str, Any]]:
    """Parse ``key=value`` overrides into (params, config) dicts.

    ``params`` holds colony parameters and problem fields alike (see :func:`split_params`).
    """
    params: dict[str, float] = {}
    config: dict[str, Any] = {}
    cfg_fields = {f.name for f in dataclasses.fields(Config)}
    for item in items or []:
        shown = clip(item, 60)
        if "=" not in item:
            raise InputError(f"{where} {shown!r}: expected key=value")
        k, v = (s.strip() for s in item.split("=", 1))
        if k == "angle_unit":
            params[k] = v  # type: ignore[assignment]
            check_params({k: v}, where=f"{where} {shown!r}")
        elif k in PARAM_RANGES:
            try:
                if not _FLOAT_TEXT.fullmatch(v):
                    raise ValueError(v)
                params[k] = float(v)
            except ValueError:
                raise InputError(f"{where} {shown!r}: {k} must be a number") from None
            check_params({k: params[k]}, where=f"{where} {shown!r}")
        elif k in cfg_fields:
            config[k] = _parse_config_value(item, k, v, where)
        else:
            allowed = sorted(PARAM_RANGES) + ["angle_unit"] + sorted(cfg_fields)
            raise InputError(f"{where}: unknown key {clip(k, 40)!r}; allowed: {', '.join(allowed)}")
    check_params(params, where=where)
    return params, config


def resolve(
    algorithm: str,
    params: Mapping[str, Any] | ColonyParams | None = None,
    config: Config | Mapping[str, Any] | None = None,
    problem: Problem | Mapping[str, Any] | None = None,
) -> tuple[Config, ColonyParams, Problem]:
    """The static config, colony parameters and problem of ``algorithm`` with the user's changes.

    ``config``: a :class:`Config` is used as it is; a dict is merged into the algorithm's
    preset. ``params``: :class:`ColonyParams` as they are, or a flat dict of colony
    parameters and problem fields merged into the preset. ``problem``: the problem, or a
    dict of its fields; a problem field may be given here or in ``params``, not in both.
    """
    cfg, par = preset(algorithm)
    if config is not None and not isinstance(config, Config | Mapping):
        raise InputTypeError(
            f"config must be a Config or a dict of config keys, got {show(config)}"
        )
    if params is not None and not isinstance(params, ColonyParams | Mapping):
        raise InputTypeError(
            f"params must be a dict of parameter names and values, or ColonyParams; got {show(params)}"
        )
    if problem is not None and not isinstance(problem, Problem | Mapping):
        raise InputTypeError(
            f"problem must be a Problem or a dict of its fields, got {show(problem)}"
        )
    if isinstance(config, Config):
        cfg = config
    elif config:
        cfg = config_from_dict(config, base=cfg)
    prob_keys: dict[str, Any]
    if isinstance(params, ColonyParams):
        colony, prob_keys = make_colony_params(params), {}
    else:
        check_params(params or {})
        col_keys, prob_keys = split_params(params or {})
        colony = make_colony_params({**par, **col_keys})
    both = (
        sorted(prob_keys)
        if isinstance(problem, Problem)
        else sorted(set(problem or {}) & set(prob_keys))
    )
    if both:
        raise InputError(
            f"problem field {both[0]!r} given both in params and in problem; give it once"
        )
    base = problem.to_dict() if isinstance(problem, Problem) else dict(problem or {})
    return cfg, colony, make_problem({**base, **prob_keys}, where="params")
