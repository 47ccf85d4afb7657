"""Colony parameters, the presets of every algorithm, and how a user's settings resolve.

Three kinds of value, never mixed (STYLE):

* :class:`~tgaco_jax.static.Config` is static: a frozen, hashable dataclass of everything
  that changes shapes or program structure (ants, iterations, step budget, the plug-ins).
  Changing it recompiles. It lives in :mod:`tgaco_jax.static` and is re-exported here.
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

import math
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from .errors import InputError, InputTypeError, clip, exact, show
from .problem import ANGLE_UNITS, PROBLEM_DEFAULTS, PROBLEM_RANGES, Problem, make_problem
from .provenance import read_text_input
from .static import (
    Config,
    config_from_dict,
)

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
    elite: Any  # e, the elitist Ant System's weight of the best-so-far path
    ranks: Any  # w, the rank-based Ant System's ranks (the w − 1 best ants and the best so far)
    p_best: Any  # MMAS: the chance of building the best path once the trails converged (τ_min)
    restart: Any  # MMAS: iterations without a better path before the trails restart at τ_max
    q0: Any  # ACS: the chance of the greedy move (the pseudo-random proportional rule)
    xi: Any  # ξ, ACS: the local update's pull of a used entry towards τ0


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
    "elite": (0.0, math.inf, True, False),
    "ranks": (1.0, 1e6, True, True),
    "p_best": (0.0, 1.0, False, False),
    "restart": (1.0, math.inf, True, True),
    "q0": (0.0, 1.0, True, True),
    "xi": (0.0, 1.0, True, True),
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
    "elite": 50.0,
    "ranks": 6.0,
    "p_best": 0.05,
    "restart": 25.0,
    "q0": 0.9,
    "xi": 0.1,
}

#: Every key a user's flat ``params`` dict may hold: the colony's and the problem's.
PARAM_RANGES: dict[str, tuple[float, float, bool, bool]] = {**COLONY_RANGES, **PROBLEM_RANGES}
#: The defaults of every key of :data:`PARAM_RANGES`.
PAPER_DEFAULTS: dict[str, float] = {**COLONY_DEFAULTS, **PROBLEM_DEFAULTS}

ALGORITHM_PRESETS: dict[str, tuple[dict[str, Any], dict[str, float]]] = {
    "tgaco": ({}, {}),
    # classic ACO scores its ants by length (Eq. 7's L_k: the ant_system deposit rule)
    "aco": (
        {
            "pheromone": "edge",
            "heuristic": "goal",
            "deadlock": "fail",
            "deposit": "ant_system",
            "deposit_measure": "length",
        },
        {},
    ),
    # the Ant System family (Dorigo & Stützle 2004, ch. 3; engine/deposits.py): classic ACO's
    # walk (edge pheromone, the goal heuristic, a stuck ant fails, ranked and paid by length)
    # with the elitist or the rank-based deposit; any heuristic, layout or measure by --set
    "eas": (
        {
            "pheromone": "edge",
            "heuristic": "goal",
            "deadlock": "fail",
            "deposit": "elitist",
            "deposit_measure": "length",
        },
        {},
    ),
    "ras": (
        {
            "pheromone": "edge",
            "heuristic": "goal",
            "deadlock": "fail",
            "deposit": "rank",
            "deposit_measure": "length",
        },
        {},
    ),
    # MMAS: the iteration-best ant alone, bounds that follow the best path, restarts; ρ = 0.02
    # (Dorigo & Stützle 2004, §3.3.4 and Table 3.7)
    "mmas": (
        {
            "pheromone": "edge",
            "heuristic": "goal",
            "deadlock": "fail",
            "deposit": "max_min",
            "deposit_measure": "length",
            "bounds": "max_min",
        },
        {"rho": 0.02},
    ),
    # ACS: the pseudo-random proportional rule, the local update in lockstep, the global
    # update by the best-so-far path alone; ρ = 0.1, ξ = 0.1, q0 = 0.9 (Dorigo & Stützle
    # 2004, §3.4.1 and Table 3.7); τ0 = 0.01, the book's 1/(n·L_nn) with Q = 10 for a path of
    # about 30 cells and length 30-40 (a 20³-30³ map)
    "acs": (
        {
            "pheromone": "edge",
            "heuristic": "goal",
            "deadlock": "fail",
            "deposit": "acs",
            "deposit_measure": "length",
            "choice_rule": "pseudo_random",
            "local_update": "acs",
            "evaporation": "deposited",
        },
        {"rho": 0.1, "tau0": 0.01},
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


def range_text(name: str) -> str:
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
            raise InputError(f"{where}: parameter {k!r} is NaN; allowed: {range_text(k)}")
        lo, hi, lo_inc, hi_inc = PARAM_RANGES[k]
        ok = _in_range(a, lo, hi, lo_inc, hi_inc)
        if not np.all(ok):
            bad = float(a[~ok].ravel()[0])
            raise InputError(
                f"{where}: parameter {k!r} = {exact(bad)} is out of range; allowed: {range_text(k)}"
            )
        with np.errstate(over="ignore", under="ignore"):
            f32 = a.astype(np.float32).astype(np.float64)  # what the engine runs on
        ok32 = _in_range(f32, lo, hi, lo_inc, hi_inc)
        if not np.all(ok32):
            bad, got = float(a[~ok32].ravel()[0]), float(f32[~ok32].ravel()[0])
            raise InputError(
                f"{where}: parameter {k!r} = {bad:g} becomes {got:g} in the engine's float32 "
                f"(magnitudes {_F32_TINY:.1e} to {_F32_MAX:.1e}); allowed: {range_text(k)}"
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

    text = read_text_input(path, "TOML file")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise InputError(f"{path}: invalid TOML: {clip(str(e), 200)}") from None
    except RecursionError:
        raise InputError(f"{path}: invalid TOML: values nested too deeply") from None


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
