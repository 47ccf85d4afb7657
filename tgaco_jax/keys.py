"""The keys a user types: what each means, the table ``tgaco params`` prints, and the
``--set KEY=VALUE`` overrides of the command line, read as the file readers read numbers
(ASCII digits only) and checked like every other value (:mod:`tgaco_jax.params`)."""

from __future__ import annotations

import dataclasses
import math
import re
from typing import Any

from .errors import InputError, clip
from .params import COLONY_RANGES, PAPER_DEFAULTS, PARAM_RANGES, check_params, range_text
from .problem import ANGLE_UNITS
from .schema import INT_PATTERN, NUMBER_PATTERN
from .static import (
    BOUNDS,
    CHOICE_RULES,
    DEAD_MARKS,
    DEADLOCKS,
    DEPOSIT_MEASURES,
    DEPOSITS,
    EVAPORATIONS,
    GEO_SCALES,
    HEURISTICS,
    LOCAL_UPDATES,
    PHEROMONES,
    REFINES,
    Config,
)

__all__ = ["PARAM_HELP", "CONFIG_HELP", "key_table", "parse_overrides"]

#: What each key of :data:`~tgaco_jax.params.PARAM_RANGES` means (``tgaco params`` prints these).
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
    "elite": "e: the elitist Ant System's weight of the best-so-far path (deposit = elitist)",
    "ranks": "w: the rank-based Ant System's w - 1 paying ants and best-path weight (deposit = rank)",
    "p_best": "MMAS: the chance of building the best path once converged, sets tau_min (bounds = max_min)",
    "restart": "MMAS: iterations without a better path before every trail restarts at tau_max",
    "q0": "ACS: the chance of the greedy move (choice_rule = pseudo_random)",
    "xi": "xi, ACS: the local update's pull of a used entry towards tau0 (local_update = acs)",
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
    "deposit": "tgaco (Eq. 11), ant_system (Eq. 7: every successful ant deposits), elitist "
    "(and elite x the best-so-far path), rank (the ranks - 1 best ants by rank) or max_min "
    "(the iteration-best ant alone)",
    "bounds": "fixed (tau_min, tau_max) or max_min (MMAS: they follow the best-so-far path; "
    "the trails restart at tau_max)",
    "choice_rule": "proportional (Eq. 6's roulette) or pseudo_random (ACS: the greedy move "
    "with probability q0)",
    "local_update": "none or acs (ACS: the walk in lockstep, each move pulls its tau towards tau0)",
    "evaporation": "all (every entry, each iteration) or deposited (ACS: only where a deposit lands)",
    "deposit_measure": "objective (ants ranked and paid Q/f, Eq. 1) or length (Q/L, Eqs. 7 and 11 "
    "as the paper writes them)",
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


def key_table() -> list[tuple[str, str, str, str, str]]:
    """Every ``--set`` key: (key, kind, default, allowed, meaning), as ``tgaco params`` prints.

    kind: ``colony`` (dynamic, never recompiles), ``problem`` (what a good path is, Eqs.
    1-4; dynamic) or ``config`` (static: a new value compiles once more)."""
    rows = []
    for k in PARAM_RANGES:
        kind = "colony" if k in COLONY_RANGES else "problem"
        rows.append((k, kind, _num_text(PAPER_DEFAULTS[k]), range_text(k), PARAM_HELP[k]))
    rows.append(("angle_unit", "problem", "deg", " | ".join(ANGLE_UNITS), PARAM_HELP["angle_unit"]))
    choices = {
        "pheromone": PHEROMONES,
        "heuristic": HEURISTICS,
        "deadlock": DEADLOCKS,
        "dead_marks": DEAD_MARKS,
        "deposit": DEPOSITS,
        "deposit_measure": DEPOSIT_MEASURES,
        "bounds": BOUNDS,
        "choice_rule": CHOICE_RULES,
        "local_update": LOCAL_UPDATES,
        "evaporation": EVAPORATIONS,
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

    ``params`` holds colony parameters and problem fields alike (see
    :func:`~tgaco_jax.params.split_params`).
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
