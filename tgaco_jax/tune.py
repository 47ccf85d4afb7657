"""Beyond the paper: automatic tuning of TGACO's dynamic parameters with evolution strategies.

The paper's conclusion (§5) names the follow-up work: "the adaptability of weights and
influence factors, reduce the participation of human testing and experience values, and
enable dynamic adjustment of each parameter". Its parameters were chosen by hand: Table 1
varies α, β and ρ one at a time on one 20³ map, and the heuristic weights μ1, μ2 (Eq. 8)
"need to be set according to the specific flight environment and experience" (§4.1).
This module tunes them for a *family* of maps instead.

What it does (one tune = one :class:`TuneSpec`, read from a TOML file such as
``configs/tune.toml``):

* **Maps.** A generator (``city``, ``random_boxes``, ``walls``, ``terrain``) with one shape
  and fill builds the training maps and the kept-apart test maps from two *disjoint* lists
  of seeds. Every map is scored against a per-map reference ``f_ref`` (default: the exact
  optimum of Eq. (1), :func:`~tgaco_jax.planners.optimal.optimal`), so that a run's score
  ``f / f_ref ≥ 1`` means the same on every map; a run that finds no path scores the finite
  ``fail_penalty``.
* **Search space.** Each tuned parameter lives in an unconstrained coordinate ``z``;
  :class:`ParamSpace` maps ``z`` into the parameter's valid range (``PARAM_RANGES``,
  tightened by the config's ``bounds``): ``lo + (hi − lo)·sigmoid(z)`` for a bounded one
  (or the same in ``log`` space), ``lo + exp(z)`` / ``lo + softplus(z)`` for a half-open
  one, and the *μ balance* ``μ2 = sigmoid(z)``, ``μ1 = 1 − μ2`` (only the ratio μ2/μ1 of
  Eq. (8) matters, since ``η^β`` is normalised in Eq. (6); ``z = log(μ2/μ1)``). No ``z``
  can leave the range: ``z`` is clipped to ``[−Z_MAX, Z_MAX]`` and every value is snapped
  into its range in float32.
* **Gradient.** Each step draws ``pairs`` directions ``ε_i ~ N(0, I)`` and evaluates the
  antithetic candidates ``z ± σ·ε_i`` and the centre ``z`` on every training map with
  ``seeds_per_map`` colony seeds — every run of the step in *one* batched, compiled call
  (:func:`tgaco_jax.batch.run_batch` over the stacked maps). The candidates of a step share the colony seeds (common random
  numbers), the fitness of a candidate is its mean score, and the fitness is shaped by
  centred ranks (Salimans et al., 2017): ``g = Σ_i (u⁺_i − u⁻_i)·ε_i / (2·pairs·σ)``.
  An optax optimizer (``adam`` by default) applies ``g`` to ``z``.
* **Objective.** ``f`` is Eq. (1) with the paper's weights λ1 = 0.8, λ2 = 0.2 (Table 2);
  the λ's define what "better" means and are never tuned.
* **State.** After every step ``state.npz`` (step, z, optimizer state, history, the
  spec's fingerprint) is written atomically to ``out_dir``; ``resume=True`` continues from
  it. The ES noise of step ``t`` is ``fold_in(key(seed), t)``, so a resumed tune is
  identical to an uninterrupted one.
* **Report.** On the kept-apart test maps, at the same budget (ants × iterations) and with
  the same colony seeds: the tuned parameters, :data:`~tgaco_jax.params.PAPER_DEFAULTS`,
  and the best set of the Table 1 grid (α ∈ {1..5}, β ∈ {1, 3, 5, 7, 9}, ρ ∈ {0.2, 0.4,
  0.5, 0.6, 0.8} one at a time around α = 1, β = 5, ρ = 0.5), which is chosen on the
  *training* maps. A convergence plot shows the fitness and the parameters per step.

Seeds never overlap: training and test maps come from disjoint map seeds; the colony
seeds of the test evaluation are below ``train_seed_offset`` and every training colony
seed (ES steps, grid selection) is at or above it.

Command line: ``tgaco tune --config configs/tune.toml --out out/tune`` (or
``python -m tgaco_jax.tune --config ... --out ...``).
"""

from __future__ import annotations

import argparse
import hashlib
import io
import json
import math
import os
import sys
import tempfile
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from .batch import DEFAULT_BUDGET_MB, build_param_sets, default_width, run_batch, run_memory_bytes
from .engine.colony import ColonyOutput, ColonyWorld, device_world
from .params import (
    PAPER_DEFAULTS,
    PARAM_RANGES,
    Config,
    Params,
    check_params,
    config_from_dict,
    load_toml,
    make_params,
)
from .provenance import environment, write_json_atomic, write_text_atomic
from .result import jsonable

__all__ = [
    "TUNABLE",
    "OBJECTIVE_WEIGHTS",
    "Z_MAX",
    "ParamSpace",
    "TuneSpec",
    "TuneResult",
    "load_tune_config",
    "tune_spec_from_dict",
    "prepare_family",
    "evaluate",
    "centred_ranks",
    "paper_defaults",
    "report_markdown",
    "tune",
    "plot_tune",
    "add_cli",
    "cli_tune",
    "main",
]

#: The parameters a tune may change. ``mu_balance`` is the pseudo-parameter μ2 with
#: μ1 = 1 − μ2 (Eq. 8). λ1, λ2 (they define f, Eq. 1) and the limits of Eqs. (2)–(4)
#: (they define the problem) are not tunable. ``straightness`` and ``geodesic`` are the
#: TGACO-plus weights; ``geodesic`` needs ``[config] geo_field = true``.
TUNABLE: tuple[str, ...] = (
    "alpha",
    "beta",
    "rho",
    "q",
    "tau0",
    "mu1",
    "mu2",
    "mu_balance",
    "straightness",
    "geodesic",
)

#: λ1, λ2 of Eq. (1), fixed (Table 2 of the paper): the objective every tune minimises.
OBJECTIVE_WEIGHTS: dict[str, float] = {"lambda1": 0.8, "lambda2": 0.2}

#: Every coordinate of the unconstrained vector is clipped to ``[−Z_MAX, Z_MAX]``.
Z_MAX = 20.0

#: Incremented each time the batched family program is traced (tests: "compile once").

#: Training colony seeds of block ``b`` are ``train_seed_offset + b·SEED_BLOCK + i``.
SEED_BLOCK = 100_000

_SCALES = ("linear", "log")
_SHAPINGS = ("centred_ranks", "zscore")
_REFERENCES = ("optimal", "astar")
_OPTIMIZERS = ("adam", "adamw", "sgd", "rmsprop")


# ============================================================== the transformed space


def _sigmoid(z: np.ndarray) -> np.ndarray:
    return 0.5 * (1.0 + np.tanh(0.5 * z))  # no overflow for any finite z


def _logit(u: float) -> float:
    return math.log(u) - math.log1p(-u)


def _softplus(z: np.ndarray) -> np.ndarray:
    return np.logaddexp(0.0, z)


def _inv_softplus(x: float) -> float:
    return x + math.log(-math.expm1(-x)) if x < 30 else x


@dataclass(frozen=True)
class Dim:
    """One coordinate of the search space: how ``z`` becomes a parameter value."""

    name: str  # a parameter of PARAM_RANGES, or "mu_balance" (μ2; μ1 = 1 − μ2)
    lo: float  # the smallest value (finite), inclusive unless ``lo_open``
    hi: float  # the largest value, inclusive (inf = none)
    lo_open: bool  # whether ``lo`` itself is invalid (q, τ0 > 0)
    scale: str  # "linear" | "log"

    @property
    def kind(self) -> str:
        """``sigmoid`` (both ends finite), ``exp`` (open low end) or ``softplus``."""
        if math.isfinite(self.hi):
            return "sigmoid"
        return "exp" if self.lo_open else "softplus"

    def value(self, z: np.ndarray) -> np.ndarray:
        """The parameter value(s) of ``z`` (float64), inside ``[lo, hi]``."""
        z = np.clip(np.asarray(z, np.float64), -Z_MAX, Z_MAX)
        if self.kind == "sigmoid":
            s = _sigmoid(z)
            if self.scale == "log":
                a, b = math.log(self.lo), math.log(self.hi)
                x = np.exp(a + (b - a) * s)
            else:
                x = self.lo + (self.hi - self.lo) * s
        elif self.kind == "exp":
            x = self.lo + np.exp(z)
        else:
            x = self.lo + _softplus(z)
        return np.clip(x, self.lo, self.hi)

    def coord(self, x: float) -> float:
        """The ``z`` of a value strictly inside the range (the inverse of :meth:`value`)."""
        x = float(x)
        inside = (x > self.lo) and (x < self.hi)
        if not inside:
            raise ValueError(
                f"initial value {x:g} of {self.name!r} must lie strictly inside its bounds "
                f"({self.lo:g}, {self.hi:g})"
            )
        if self.kind == "sigmoid":
            if self.scale == "log":
                a, b = math.log(self.lo), math.log(self.hi)
                u = (math.log(x) - a) / (b - a)
            else:
                u = (x - self.lo) / (self.hi - self.lo)
            z = _logit(min(max(u, 1e-300), 1 - 1e-16))
        elif self.kind == "exp":
            z = math.log(x - self.lo)
        else:
            z = _inv_softplus(x - self.lo)
        return float(np.clip(z, -Z_MAX, Z_MAX))


def _snap_f32(x: np.ndarray, lo: float, hi: float, lo_open: bool) -> np.ndarray:
    """``x`` rounded to float32 and nudged back inside ``[lo, hi]`` (``(lo, hi]`` if open).

    float32 rounding of a value next to a bound that float32 cannot represent (0.9) may
    step over it; the engine sees float32, so the guarantee must hold in float32.
    """
    f = np.asarray(x, np.float32).copy()
    lo32 = np.float32(lo)
    hi32 = np.float32(hi) if math.isfinite(hi) else np.float32(np.inf)
    f = np.where(f.astype(np.float64) > hi, np.nextafter(hi32, np.float32(-np.inf)), f)
    f = np.where(f.astype(np.float64) < lo, np.nextafter(lo32, np.float32(np.inf)), f)
    if lo_open:
        f = np.where(f.astype(np.float64) <= lo, np.nextafter(lo32, np.float32(np.inf)), f)
    if not math.isfinite(hi):
        f = np.where(np.isfinite(f), f, np.finfo(np.float32).max)
    return f.astype(np.float32)


@dataclass(frozen=True)
class ParamSpace:
    """The unconstrained search space of a tune: ``z float[d] ↦`` full parameter dicts.

    ``base`` holds every other parameter (PAPER_DEFAULTS, the config's ``[base]`` and the
    fixed λ's of Eq. 1).
    """

    dims: tuple[Dim, ...]
    base: Mapping[str, float]

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(d.name for d in self.dims)

    def values(self, z) -> dict[str, np.ndarray]:
        """The tuned values (``mu_balance`` as itself) of ``z float[..., d]``, float32-exact."""
        z = np.asarray(z, np.float64)
        if z.shape[-1:] != (len(self.dims),):
            raise ValueError(f"z must have {len(self.dims)} coordinates, got shape {z.shape}")
        if np.isnan(z).any():
            raise ValueError("z contains NaN")
        out = {}
        for i, d in enumerate(self.dims):
            v = _snap_f32(d.value(z[..., i]), d.lo, d.hi, d.lo_open)
            out[d.name] = v.astype(np.float64)
        return out

    def params(self, z) -> dict[str, float]:
        """The full parameter dict of one ``z float[d]`` (valid for :func:`make_params`)."""
        vals = {k: float(v) for k, v in self.values(z).items()}
        p = dict(self.base)
        if "mu_balance" in vals:
            mu2 = vals.pop("mu_balance")
            p["mu2"] = mu2
            p["mu1"] = float(np.float32(1.0) - np.float32(mu2))
        p.update(vals)
        return p

    def coords(self, values: Mapping[str, float]) -> np.ndarray:
        """``z float32[d]`` of tuned values (``mu_balance`` = μ2)."""
        return np.array([d.coord(values[d.name]) for d in self.dims], np.float32)

    def show(self, z) -> dict[str, float]:
        """The tuned values of one ``z`` for people (``mu_balance`` shown as μ1 and μ2)."""
        p = self.params(z)
        out = {}
        for n in self.names:
            if n == "mu_balance":
                out["mu1"], out["mu2"] = p["mu1"], p["mu2"]
            else:
                out[n] = p[n]
        return out


# ============================================================== the spec and its file


@dataclass(frozen=True)
class TuneSpec:
    """A tune, validated (see ``configs/tune.toml`` for every key)."""

    name: str
    description: str
    seed: int  # seed of the ES noise: step t draws from fold_in(key(seed), t)
    generator: str  # a key of tgaco_jax.maps.GENERATORS
    shape: tuple[int, int, int]
    fill: float
    map_options: Mapping[str, Any]
    train_maps: tuple[int, ...]  # map seeds of the training maps
    test_maps: tuple[int, ...]  # map seeds of the kept-apart maps (disjoint)
    config: Config  # the static planning budget (ants × iterations), same for every method
    space: ParamSpace
    init: Mapping[str, float]  # initial tuned values (mu_balance = μ2)
    steps: int
    pairs: int  # antithetic pairs per step
    sigma: float  # σ, the ES noise scale in z
    seeds_per_map: int  # colony seeds per training map and step
    train_seed_offset: int
    fail_penalty: float  # the score of a run that finds no path (scores are f / f_ref)
    shaping: str  # "centred_ranks" | "zscore"
    reference: str  # "optimal" | "astar"
    optimizer: str
    learning_rate: float
    test_seeds: tuple[int, ...]  # colony seeds on the test maps
    grid_seeds_per_map: int  # colony seeds per training map for the Table 1 selection
    grid_base: Mapping[str, float]
    grid_axes: Mapping[str, tuple[float, ...]]
    where: str = "tune"

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready description (also what the fingerprint hashes)."""
        return {
            "name": self.name,
            "seed": self.seed,
            "maps": {
                "generator": self.generator,
                "shape": list(self.shape),
                "fill": self.fill,
                "options": dict(self.map_options),
                "train": list(self.train_maps),
                "test": list(self.test_maps),
            },
            "config": self.config.__dict__,
            "params": {
                d.name: {"bounds": [d.lo, d.hi], "scale": d.scale, "init": self.init[d.name]}
                for d in self.space.dims
            },
            "base": dict(self.space.base),
            "es": {
                "steps": self.steps,
                "pairs": self.pairs,
                "sigma": self.sigma,
                "seeds_per_map": self.seeds_per_map,
                "train_seed_offset": self.train_seed_offset,
                "fail_penalty": self.fail_penalty,
                "shaping": self.shaping,
                "reference": self.reference,
            },
            "optimizer": {"name": self.optimizer, "learning_rate": self.learning_rate},
            "eval": {"seeds": list(self.test_seeds), "grid_seeds_per_map": self.grid_seeds_per_map},
            "grid": {
                "base": dict(self.grid_base),
                **{k: list(v) for k, v in self.grid_axes.items()},
            },
        }

    def fingerprint(self) -> str:
        s = json.dumps(self.to_dict(), sort_keys=True, default=str)
        return hashlib.sha256(s.encode()).hexdigest()[:16]


def _table(d: Mapping[str, Any], key: str, where: str) -> dict[str, Any]:
    v = d.get(key, {})
    if not isinstance(v, Mapping):
        raise ValueError(f"{where}: [{key}] must be a table")
    return dict(v)


def _check_keys(d: Mapping[str, Any], allowed: Sequence[str], where: str) -> None:
    for k in d:
        if k not in allowed:
            raise ValueError(f"{where}: unknown key {k!r}; allowed: {', '.join(sorted(allowed))}")


def _int(v, where: str, key: str, lo: int = 1) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v < lo:
        raise ValueError(f"{where}: {key} must be an integer >= {lo}, got {v!r}")
    return int(v)


def _num(v, where: str, key: str, *, positive: bool = True) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(float(v)):
        raise ValueError(f"{where}: {key} must be a finite number, got {v!r}")
    if positive and float(v) <= 0:
        raise ValueError(f"{where}: {key} must be positive, got {v!r}")
    return float(v)


def _seed_list(v, where: str, key: str) -> tuple[int, ...]:
    if isinstance(v, int) and not isinstance(v, bool):
        v = list(range(v)) if v >= 1 else []
    if (
        not isinstance(v, list)
        or not v
        or not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in v)
    ):
        raise ValueError(
            f"{where}: {key} must be a non-empty list of non-negative integer seeds, got {v!r}"
        )
    if len(set(v)) != len(v):
        raise ValueError(f"{where}: {key} repeats a seed: {v!r}")
    return tuple(int(s) for s in v)


def _dim(name: str, t: Mapping[str, Any], where: str) -> Dim:
    """One ``[params.NAME]`` table → its :class:`Dim` (bounds inside PARAM_RANGES)."""
    w = f"{where} [params.{name}]"
    _check_keys(t, ("bounds", "scale", "init"), w)
    if name == "mu_balance":
        r_lo, r_hi, lo_inc, _ = 0.0, 1.0, True, True
    else:
        r_lo, r_hi, lo_inc, _ = PARAM_RANGES[name]
    lo, hi = r_lo, r_hi
    if "bounds" in t:
        b = t["bounds"]
        if (
            not isinstance(b, list)
            or len(b) != 2
            or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in b)
        ):
            raise ValueError(f"{w}: bounds must be [lo, hi], got {b!r}")
        lo, hi = float(b[0]), float(b[1])
        if not math.isfinite(lo) or math.isnan(hi) or not lo < hi:
            raise ValueError(f"{w}: bounds must be [lo, hi] with finite lo < hi, got {b!r}")
        if name == "mu_balance":
            if lo < 0.0 or hi > 1.0:
                raise ValueError(
                    f"{w}: bounds {b!r} must lie in [0, 1] (μ2 = balance, μ1 = 1 − μ2)"
                )
        else:
            check_params({name: [lo] + ([hi] if math.isfinite(hi) else [])}, where=f"{w} bounds")
        lo_open = False  # a user bound is a valid value (checked), so inclusive
    else:
        lo_open = not lo_inc
    scale = t.get("scale", "linear")
    if scale not in _SCALES:
        raise ValueError(f"{w}: scale {scale!r} is not allowed; allowed: {', '.join(_SCALES)}")
    if scale == "log" and (lo <= 0.0 or not math.isfinite(hi)):
        raise ValueError(f"{w}: scale 'log' needs finite bounds with lo > 0, got [{lo:g}, {hi:g}]")
    return Dim(name=name, lo=lo, hi=hi, lo_open=lo_open, scale=scale)


def tune_spec_from_dict(d: Mapping[str, Any], *, where: str = "tune") -> TuneSpec:
    """Validate a tune config (the TOML file's tables); every error names ``where`` and the key."""
    from .maps import GENERATORS

    _check_keys(
        d,
        (
            "name",
            "description",
            "seed",
            "maps",
            "config",
            "base",
            "params",
            "es",
            "optimizer",
            "eval",
            "grid",
        ),
        where,
    )
    seed = _int(d.get("seed", 0), where, "seed", lo=0)

    # ---- maps
    m = _table(d, "maps", where)
    wm = f"{where} [maps]"
    _check_keys(m, ("generator", "shape", "fill", "train", "test", "options"), wm)
    gen = m.get("generator", "city")
    if gen not in GENERATORS:
        raise ValueError(f"{wm}: generator {gen!r} is unknown; allowed: {', '.join(GENERATORS)}")
    shape = m.get("shape", [20, 20, 20])
    if (
        not isinstance(shape, list)
        or len(shape) != 3
        or not all(isinstance(v, int) and not isinstance(v, bool) and v >= 2 for v in shape)
    ):
        raise ValueError(f"{wm}: shape must be three integers >= 2, got {shape!r}")
    fill = m.get("fill", 0.25)
    if isinstance(fill, bool) or not isinstance(fill, int | float) or not 0.0 <= fill <= 0.9:
        raise ValueError(f"{wm}: fill must be a number in [0, 0.9], got {fill!r}")
    opts = m.get("options", {})
    if not isinstance(opts, Mapping):
        raise ValueError(f"{wm}: options must be a table of generator keyword arguments")
    for k in ("shape", "fill", "seed", "start", "goal"):
        if k in opts:
            raise ValueError(f"{wm}: options.{k} is not allowed (set by the tune)")
    if "train" not in m or m["train"] in ([], 0):
        raise ValueError(
            f"{wm}: train is empty; give the map seeds of the training maps, e.g. train = [0, 1, 2, 3]"
        )
    if "test" not in m or m["test"] in ([], 0):
        raise ValueError(
            f"{wm}: test is empty; give the map seeds of the kept-apart maps, e.g. test = [100, 101]"
        )
    train = _seed_list(m["train"], wm, "train")
    test = _seed_list(m["test"], wm, "test")
    both = sorted(set(train) & set(test))
    if both:
        raise ValueError(f"{wm}: train and test share map seeds {both}; they must be disjoint")

    # ---- static config
    cfg = config_from_dict(_table(d, "config", where), where=f"{where} [config]")

    # ---- base parameters (everything not tuned)
    base = dict(PAPER_DEFAULTS)
    b = _table(d, "base", where)
    for k in b:
        if k in OBJECTIVE_WEIGHTS:
            raise ValueError(
                f"{where} [base]: {k!r} is fixed at {OBJECTIVE_WEIGHTS[k]:g}: λ1, λ2 define the "
                f"objective f of Eq. (1) that the tune minimises"
            )
    check_params(b, where=f"{where} [base]")
    if float(b.get("geodesic", 0.0)) != 0.0 and not cfg.geo_field:
        raise ValueError(
            f"{where} [base]: geodesic is nonzero but [config] geo_field is false; set geo_field = true"
        )
    base.update({k: float(v) for k, v in b.items()})
    base.update(OBJECTIVE_WEIGHTS)
    make_params(base, where=f"{where} [base]")

    # ---- tuned parameters
    pt = _table(d, "params", where)
    if not pt:
        raise ValueError(
            f"{where}: [params] is empty; name at least one parameter to tune, e.g. [params.alpha]"
        )
    dims, init = [], {}
    for name, t in pt.items():
        if name in OBJECTIVE_WEIGHTS:
            raise ValueError(
                f"{where} [params]: {name!r} cannot be tuned: λ1, λ2 define the objective f of Eq. (1)"
            )
        if name not in TUNABLE:
            raise ValueError(
                f"{where} [params]: unknown parameter {name!r}; tunable: {', '.join(TUNABLE)}"
            )
        if not isinstance(t, Mapping):
            raise ValueError(
                f"{where} [params]: {name} must be a table, e.g. [params.{name}] bounds = [lo, hi]"
            )
        if name == "geodesic" and not cfg.geo_field:
            raise ValueError(
                f"{where} [params.geodesic]: tuning geodesic needs the geodesic field; set "
                f"[config] geo_field = true"
            )
        dim = _dim(name, t, where)
        dims.append(dim)
        w = f"{where} [params.{name}] init"
        if "init" in t:
            x0 = _num(t["init"], f"{where} [params.{name}]", "init", positive=False)
        else:
            x0 = base["mu2"] if name == "mu_balance" else base[name]
        try:
            dim.coord(x0)
        except ValueError as e:
            raise ValueError(f"{w}: {e}") from None
        init[name] = float(x0)
    names = [x.name for x in dims]
    if "mu_balance" in names and ({"mu1", "mu2"} & set(names)):
        raise ValueError(f"{where} [params]: mu_balance sets mu1 and mu2; do not tune them as well")
    space = ParamSpace(tuple(dims), base)

    # ---- ES
    e = _table(d, "es", where)
    we = f"{where} [es]"
    _check_keys(
        e,
        (
            "steps",
            "pairs",
            "sigma",
            "seeds_per_map",
            "train_seed_offset",
            "fail_penalty",
            "shaping",
            "reference",
        ),
        we,
    )
    steps = _int(e.get("steps", 10), we, "steps")
    pairs = _int(e.get("pairs", 4), we, "pairs")
    sigma = _num(e.get("sigma", 0.3), we, "sigma")
    spm = _int(e.get("seeds_per_map", 2), we, "seeds_per_map")
    offset = _int(e.get("train_seed_offset", 1_000_000), we, "train_seed_offset")
    penalty = _num(e.get("fail_penalty", 3.0), we, "fail_penalty")
    shaping = e.get("shaping", "centred_ranks")
    if shaping not in _SHAPINGS:
        raise ValueError(
            f"{we}: shaping {shaping!r} is not allowed; allowed: {', '.join(_SHAPINGS)}"
        )
    reference = e.get("reference", "optimal")
    if reference not in _REFERENCES:
        raise ValueError(
            f"{we}: reference {reference!r} is not allowed; allowed: {', '.join(_REFERENCES)}"
        )

    # ---- optimizer
    o = _table(d, "optimizer", where)
    wo = f"{where} [optimizer]"
    _check_keys(o, ("name", "learning_rate"), wo)
    opt = o.get("name", "adam")
    if opt not in _OPTIMIZERS:
        raise ValueError(f"{wo}: name {opt!r} is not allowed; allowed: {', '.join(_OPTIMIZERS)}")
    lr = _num(o.get("learning_rate", 0.2), wo, "learning_rate")

    # ---- evaluation
    ev = _table(d, "eval", where)
    wv = f"{where} [eval]"
    _check_keys(ev, ("seeds", "grid_seeds_per_map"), wv)
    test_seeds = _seed_list(ev.get("seeds", 5), wv, "seeds")
    gspm = _int(ev.get("grid_seeds_per_map", spm), wv, "grid_seeds_per_map")
    if max(test_seeds) >= offset:
        raise ValueError(
            f"{wv}: seeds must stay below [es] train_seed_offset = {offset} (training colony seeds "
            f"start there), got {max(test_seeds)}"
        )
    if max(spm, gspm) > SEED_BLOCK:
        raise ValueError(f"{we}: at most {SEED_BLOCK} colony seeds per map")
    if offset + (steps + 1) * SEED_BLOCK >= 2**31:
        raise ValueError(
            f"{we}: train_seed_offset + (steps + 1)·{SEED_BLOCK} must stay below 2**31"
        )

    # ---- the Table 1 grid
    g = _table(d, "grid", where)
    wg = f"{where} [grid]"
    g_base = {"alpha": 1.0, "beta": 5.0, "rho": 0.5}
    g_axes: dict[str, tuple[float, ...]] = {
        "alpha": (1.0, 2.0, 3.0, 4.0, 5.0),
        "beta": (1.0, 3.0, 5.0, 7.0, 9.0),
        "rho": (0.2, 0.4, 0.5, 0.6, 0.8),
    }
    if g:
        _check_keys(g, ("base", "alpha", "beta", "rho"), wg)
        gb = g.get("base", g_base)
        if not isinstance(gb, Mapping):
            raise ValueError(
                f"{wg}: base must be a table, e.g. base = {{ alpha = 1, beta = 5, rho = 0.5 }}"
            )
        for k in gb:
            if k not in ("alpha", "beta", "rho"):
                raise ValueError(f"{wg}: base has unknown key {k!r}; allowed: alpha, beta, rho")
        check_params(dict(gb), where=f"{wg} base")
        g_base = {**g_base, **{k: float(v) for k, v in gb.items()}}
        for k in ("alpha", "beta", "rho"):
            if k in g:
                v = g[k]
                if not isinstance(v, list) or not v:
                    raise ValueError(f"{wg}: {k} must be a non-empty list of values")
                check_params({k: v}, where=f"{wg} {k}")
                g_axes[k] = tuple(float(x) for x in v)

    return TuneSpec(
        name=str(d.get("name", "tune")),
        description=str(d.get("description", "")),
        seed=seed,
        generator=gen,
        shape=tuple(int(v) for v in shape),  # type: ignore[arg-type]
        fill=float(fill),
        map_options=dict(opts),
        train_maps=train,
        test_maps=test,
        config=cfg,
        space=space,
        init=init,
        steps=steps,
        pairs=pairs,
        sigma=sigma,
        seeds_per_map=spm,
        train_seed_offset=offset,
        fail_penalty=penalty,
        shaping=shaping,
        reference=reference,
        optimizer=opt,
        learning_rate=lr,
        test_seeds=test_seeds,
        grid_seeds_per_map=gspm,
        grid_base=g_base,
        grid_axes=g_axes,
        where=where,
    )


def load_tune_config(path: str | Path) -> TuneSpec:
    """Read a tune TOML file (see ``configs/tune.toml``); every error names the file and key."""
    return tune_spec_from_dict(load_toml(path), where=str(path))


# ============================================================== the map family


@dataclass
class Family:
    """The training and test maps of a tune, on the host and stacked for the device."""

    names: list[str]  # one per map: training maps first, then the test maps
    worlds: list  # tgaco_jax.world.World, one per map
    dev: ColonyWorld  # stacked: legal uint32[W, X, Y, Z], start/goal int32[W, 3], geo float32[W, N or 1]
    ref: np.ndarray  # float[W], f_ref of every map (Eq. 1 with λ1 = 0.8, λ2 = 0.2)
    n_train: int

    @property
    def train(self) -> np.ndarray:
        return np.arange(self.n_train)

    @property
    def test(self) -> np.ndarray:
        return np.arange(self.n_train, len(self.names))


def prepare_family(spec: TuneSpec) -> Family:
    """Generate the maps (corner to opposite corner) and each map's reference ``f_ref``."""
    from .api import prepare_world
    from .maps import GENERATORS
    from .planners.colony import world_geo

    gen = GENERATORS[spec.generator]
    base = spec.space.base
    names, worlds, refs = [], [], []
    for part, seeds in (("train", spec.train_maps), ("test", spec.test_maps)):
        for s in seeds:
            name = f"{spec.generator}-{'x'.join(map(str, spec.shape))}-seed{s}"
            try:
                occ = gen(spec.shape, spec.fill, s, rule=spec.config.rule, **spec.map_options)
            except TypeError as e:
                raise ValueError(f"{spec.where} [maps] options: {e}") from None
            _, world = prepare_world(occ, None, None, spec.config.rule)
            if spec.reference == "optimal":
                from .planners.optimal import optimal

                r = optimal(
                    world.occupancy,
                    world.start,
                    world.goal,
                    rule=spec.config.rule,
                    lambda1=OBJECTIVE_WEIGHTS["lambda1"],
                    lambda2=OBJECTIVE_WEIGHTS["lambda2"],
                    max_turn_deg=float(base["max_turn_deg"]),
                    max_pitch_deg=float(base["max_pitch_deg"]),
                    legal=world.legal,
                )
                f_ref = r.objective
            else:
                from .planners.astar import astar

                r = astar(
                    world.occupancy,
                    world.start,
                    world.goal,
                    rule=spec.config.rule,
                    legal=world.legal,
                )
                f_ref = (
                    OBJECTIVE_WEIGHTS["lambda1"] * r.distance
                    + OBJECTIVE_WEIGHTS["lambda2"] * r.total_angle_deg
                )
            if not r.success or not math.isfinite(f_ref) or f_ref <= 0:
                raise ValueError(
                    f"{spec.where} [maps]: {part} map seed {s}: no reference path ({r.message}); "
                    f"change the seeds, the fill or the limits"
                )
            names.append(name)
            worlds.append(world)
            refs.append(float(f_ref))
    devs = [device_world(w, world_geo(w, spec.config, [base["geodesic"]])) for w in worlds]
    dev = jax.tree.map(lambda *a: jnp.stack(a), *devs)
    return Family(
        names=names, worlds=worlds, dev=dev, ref=np.array(refs), n_train=len(spec.train_maps)
    )


# ============================================================== the batched call


class _Evaluator:
    """Every evaluation of a tune through one compiled program of ``chunk`` runs.

    The chunk is the ES step's batch (candidates × training maps × seeds, rounded up to
    the devices), so a step is one call; the grid and test evaluations are padded into
    chunks of the same size (padded slots are skipped), and the whole tune compiles once.
    """

    def __init__(
        self, spec: TuneSpec, family: Family, *, budget_mb: float, devices=None, width=None
    ):
        self.spec, self.family = spec, family
        self.devices = list(devices or jax.devices())
        nd = len(self.devices)
        self.width = default_width(self.devices) if width is None else int(width)
        if self.width < 0:
            raise ValueError(f"width must be >= 0 (0 = the whole chunk), got {self.width}")
        if not budget_mb > 0:
            raise ValueError(f"--budget-mb must be positive, got {budget_mb:g}")
        step_runs = (2 * spec.pairs + 1) * family.n_train * spec.seeds_per_map
        chunk = -(-step_runs // nd) * nd
        per_run = run_memory_bytes(spec.shape, spec.config)
        budget = float(budget_mb) * 2**20
        fit = int(budget // (per_run * nd))  # runs that may be in flight on one device
        if fit < 1:
            raise ValueError(
                f"one run needs about {per_run / 2**20:.1f} MiB ({nd} device(s) run one each), more "
                f"than the budget of {budget_mb:g} MiB; raise the budget or lower n_ants"
            )
        if self.width == 0 and chunk // nd > fit:
            chunk = fit * nd  # all runs of a call are in flight: a step takes several calls
        elif self.width > fit:
            raise ValueError(
                f"width {self.width} needs about {self.width * per_run * nd / 2**20:.1f} MiB, more "
                f"than the budget of {budget_mb:g} MiB; lower the width or raise the budget"
            )
        self.chunk = chunk
        self.compile_s = 0.0
        self.run_s = 0.0
        self.calls = 0

    def __call__(self, sets: Sequence[Mapping[str, float]], map_idx, seeds) -> ColonyOutput:
        """Run ``sets[i]`` on map ``map_idx[i]`` with colony seed ``seeds[i]`` (host output)."""
        n = len(sets)
        map_idx = np.asarray(map_idx, np.int32)
        seeds = np.asarray(seeds, np.int64)
        outs = []
        for lo in range(0, n, self.chunk):
            idx = np.arange(lo, lo + self.chunk)
            valid = idx < n
            idx = np.minimum(idx, n - 1)
            cols = {k: np.array([sets[i][k] for i in idx], np.float32) for k in Params._fields}
            params = make_params(cols, where="tune")
            keys = jax.vmap(jax.random.key)(jnp.asarray(seeds[idx]))
            t0 = time.perf_counter()
            out, cs = run_batch(  # the stacked worlds: run i plans on map map_idx[i]
                self.family.dev,
                keys,
                params,
                self.spec.config,
                valid=valid,
                devices=self.devices,
                width=self.width,
                map_idx=map_idx[idx],
            )
            self.compile_s += cs
            self.run_s += time.perf_counter() - t0 - cs
            self.calls += 1
            host = jax.device_get(out)
            k = int(valid.sum())
            outs.append(jax.tree.map(lambda a, k=k: np.asarray(a)[:k], host))
        return jax.tree.map(lambda *a: np.concatenate(a), *outs)


def _scores(f: np.ndarray, ref: np.ndarray, penalty: float) -> np.ndarray:
    """The score of every run: ``f / f_ref`` (Eq. 1 over the map's reference), or the penalty."""
    f = np.asarray(f, np.float64)
    return np.where(np.isfinite(f), f / ref, penalty)


def _train_seeds(spec: TuneSpec, block: int, n: int) -> np.ndarray:
    """``int[n]`` training colony seeds of ``block`` (0 = grid selection, t + 1 = ES step t)."""
    return spec.train_seed_offset + block * SEED_BLOCK + np.arange(n)


def evaluate(
    spec: TuneSpec,
    family: Family,
    sets: Sequence[Mapping[str, float]],
    maps: Sequence[int],
    seeds: Sequence[int],
    *,
    evaluator: _Evaluator | None = None,
    budget_mb: float = DEFAULT_BUDGET_MB,
) -> dict[str, np.ndarray]:
    """Every parameter set on every map (indices into ``family``) with every colony seed.

    Returns ``objective float[S, M, K]`` (inf = failure), ``score float[S, M, K]``
    (``f / f_ref`` or the penalty) and ``fitness float[S]`` (the mean score), for ``S``
    sets, ``M`` maps and ``K`` seeds — all runs in batched calls of one compiled program.
    """
    ev = evaluator or _Evaluator(spec, family, budget_mb=budget_mb)
    S, M, K = len(sets), len(maps), len(seeds)
    for i, s in enumerate(sets):
        check_params(s, where=f"{spec.where}: set {i}")
    si, mi, ki = np.meshgrid(np.arange(S), np.arange(M), np.arange(K), indexing="ij")
    si, mi, ki = si.ravel(), mi.ravel(), ki.ravel()
    maps = np.asarray(maps, np.int32)
    out = ev([sets[i] for i in si], maps[mi], np.asarray(seeds, np.int64)[ki])
    f = np.asarray(out.best_objective, np.float64).reshape(S, M, K)
    score = _scores(f, family.ref[maps][None, :, None], spec.fail_penalty)
    return {"objective": f, "score": score, "fitness": score.mean(axis=(1, 2)), "output": out}


# ============================================================== the ES step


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


def _shape(fit: np.ndarray, how: str) -> np.ndarray:
    if how == "centred_ranks":
        return centred_ranks(fit)
    sd = fit.std()
    return (fit - fit.mean()) / sd if sd > 0 else np.zeros_like(fit)


def _optimizer(spec: TuneSpec):
    import optax

    return getattr(optax, spec.optimizer)(spec.learning_rate)


def _es_step(spec: TuneSpec, family: Family, ev: _Evaluator, opt, z: np.ndarray, opt_state, t: int):
    """One ES step from ``z float32[d]``: candidates, one batched evaluation, the update.

    ``g = Σ_i (u(z + σε_i) − u(z − σε_i))·ε_i / (2·P·σ)`` with ``u`` the shaped fitness
    (lower = better), an estimate of the gradient of the smoothed fitness; the optax
    optimizer then steps *against* it.
    """
    import optax

    space = spec.space
    P, d = spec.pairs, len(space.dims)
    key = jax.random.fold_in(jax.random.key(spec.seed), t)
    eps = np.asarray(jax.random.normal(key, (P, d), jnp.float32), np.float64)
    zc = np.asarray(z, np.float64)
    cands = np.concatenate([zc + spec.sigma * eps, zc - spec.sigma * eps, zc[None]])  # [2P+1, d]
    cands = np.clip(cands, -Z_MAX, Z_MAX)
    sets = [space.params(c) for c in cands]
    seeds = _train_seeds(spec, t + 1, spec.seeds_per_map)
    res = evaluate(spec, family, sets, family.train, seeds, evaluator=ev)
    fit = res["fitness"]  # [2P+1], the last one is the centre
    u = _shape(fit[: 2 * P], spec.shaping)
    g = ((u[:P] - u[P:]) @ eps) / (2 * P * spec.sigma)
    g32 = jnp.asarray(g, jnp.float32)
    z32 = jnp.asarray(z, jnp.float32)
    updates, opt_state = opt.update(g32, opt_state, z32)
    z_new = np.clip(np.asarray(optax.apply_updates(z32, updates), np.float32), -Z_MAX, Z_MAX)
    ok = np.isfinite(res["objective"][-1])
    record = {
        "step": t,
        "fitness": float(fit[-1]),  # the centre's mean f / f_ref on the training maps
        "success_rate": float(ok.mean()),
        "candidates_mean": float(fit[: 2 * P].mean()),
        "candidates_best": float(fit[: 2 * P].min()),
        "grad_norm": float(np.linalg.norm(g)),
        "params": space.show(zc),
        "z": [float(v) for v in z],
        "seeds": [int(s) for s in seeds],
    }
    return z_new.astype(np.float32), opt_state, record


# ============================================================== state on disk


def _save_state(path: Path, *, fingerprint: str, step: int, z, opt_state, history) -> None:
    """``state.npz`` atomically (a temporary file, then a rename)."""
    leaves = jax.tree.leaves(opt_state)
    arrays = {f"opt_{i}": np.asarray(v) for i, v in enumerate(leaves)}
    buf = io.BytesIO()
    np.savez(
        buf,
        fingerprint=np.array(fingerprint),
        step=np.array(step, np.int64),
        z=np.asarray(z, np.float32),
        history=np.array(json.dumps(history)),
        n_opt=np.array(len(leaves), np.int64),
        **arrays,
    )
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(buf.getvalue())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _load_state(path: Path, fingerprint: str, opt_state0):
    with np.load(path) as s:
        fp = str(s["fingerprint"])
        if fp != fingerprint:
            raise ValueError(
                f"{path}: holds a different tune (fingerprint {fp}, this config {fingerprint}); choose another --out"
            )
        n = int(s["n_opt"])
        leaves = [s[f"opt_{i}"] for i in range(n)]
        treedef = jax.tree.structure(opt_state0)
        if treedef.num_leaves != n:
            raise ValueError(f"{path}: the optimizer state does not match the config's optimizer")
        ref = jax.tree.leaves(opt_state0)
        leaves = [jnp.asarray(a, dtype=r.dtype) for a, r in zip(leaves, ref, strict=True)]
        opt_state = jax.tree.unflatten(treedef, leaves)
        return (
            int(s["step"]),
            np.asarray(s["z"], np.float32),
            opt_state,
            json.loads(str(s["history"])),
        )


# ============================================================== the result


@dataclass
class TuneResult:
    """What :func:`tune` returns.

    Attributes:
      params: the tuned full parameter dict (every field of :class:`Params`).
      tuned: the tuned values only (``mu_balance`` as ``mu1``, ``mu2``).
      history: one dict per ES step: ``fitness`` (the centre's mean ``f / f_ref`` on the
        training maps), ``success_rate``, ``candidates_mean``, ``candidates_best``,
        ``grad_norm``, ``params`` (the centre's tuned values) and ``z``.
      report: one row per method on the test maps (and on the training maps):
        ``method``, ``maps``, ``runs``, ``success_rate``, ``objective_mean``/``_std``
        (successful runs), ``score_mean``/``_std`` (``f / f_ref``, failures at the penalty).
      grid: the Table 1 grid on the training maps: one row per set, best first.
      comparison: tuned vs the defaults on the test maps, paired by (map, seed).
      paths: the files written (``state``, ``json``, ``plot``, ``report``).
      spec: the tune.
      compile_s, run_s: compilation and planning time of all batched calls, seconds.
      completed: False when the call stopped early (``stop_after``); then no report.
    """

    params: dict[str, float]
    tuned: dict[str, float]
    history: list[dict[str, Any]]
    report: list[dict[str, Any]]
    grid: list[dict[str, Any]]
    comparison: dict[str, Any]
    paths: dict[str, Path]
    spec: TuneSpec
    compile_s: float = 0.0
    run_s: float = 0.0
    completed: bool = True
    family: list[dict[str, Any]] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.spec.name,
            "description": self.spec.description,
            "fingerprint": self.spec.fingerprint(),
            "completed": self.completed,
            "tuned": self.tuned,
            # infinite values (no bound: tau_max, l_max) are left out; make_params(params)
            # restores them, since their defaults are infinite
            "params": {k: v for k, v in self.params.items() if math.isfinite(v)},
            "history": self.history,
            "report": self.report,
            "grid": self.grid,
            "comparison": self.comparison,
            "maps": self.family,
            "spec": self.spec.to_dict(),
            "compile_s": self.compile_s,
            "run_s": self.run_s,
            "environment": environment(),
        }


def _row(
    method: str, part: str, p: Mapping[str, float], res: Mapping[str, np.ndarray]
) -> dict[str, Any]:
    f = res["objective"].ravel()
    sc = res["score"].ravel()
    ok = np.isfinite(f)
    fo = f[ok]
    return {
        "method": method,
        "maps": part,
        "runs": int(f.size),
        "success_rate": float(ok.mean()),
        "objective_mean": float(fo.mean()) if fo.size else math.inf,
        "objective_std": float(fo.std(ddof=1)) if fo.size > 1 else 0.0,
        "score_mean": float(sc.mean()),
        "score_std": float(sc.std(ddof=1)) if sc.size > 1 else 0.0,
        "params": {k: float(p[k]) for k in ("alpha", "beta", "rho", "q", "mu1", "mu2")},
    }


def _fmt_row(r: Mapping[str, Any]) -> str:
    p = r["params"]
    return (
        f"| {r['method']} | {r['maps']} | {p['alpha']:.3g} | {p['beta']:.3g} | {p['rho']:.3g} "
        f"| {p['q']:.3g} | {p['mu1']:.3g} / {p['mu2']:.3g} | {r['runs']} "
        f"| {100 * r['success_rate']:.0f}% | {r['objective_mean']:.2f} ± {r['objective_std']:.2f} "
        f"| {r['score_mean']:.3f} ± {r['score_std']:.3f} |"
    )


def report_markdown(result: TuneResult) -> str:
    """The comparison table (test maps first) as markdown."""
    lines = [
        "| method | maps | α | β | ρ | Q | μ1 / μ2 | runs | success | objective f (mean ± std) | f / f_ref (mean ± std) |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    lines += [_fmt_row(r) for r in result.report]
    c = result.comparison
    if c:
        lines.append("")
        lines.append(
            f"Tuned vs defaults on the test maps, paired by (map, seed): mean difference of "
            f"f / f_ref {c['mean_diff']:+.4f} ± {c['stderr']:.4f} (standard error; negative = tuned "
            f"better), tuned better in {c['wins']}, equal in {c['ties']}, worse in {c['losses']} of "
            f"{c['n']} runs."
        )
        per_map = c.get("per_map", {})
        if per_map:
            methods = list(next(iter(per_map.values())))
            lines += [
                "",
                "Mean f / f_ref per test map:",
                "",
                "| test map | f_ref | " + " | ".join(methods) + " |",
                "|---|---:|" + "---:|" * len(methods),
            ]
            refs = {m["name"]: m["f_ref"] for m in result.family}
            for name, row in per_map.items():
                vals = " | ".join(f"{row[m]:.3f}" for m in methods)
                lines.append(f"| {name} | {refs.get(name, math.nan):.2f} | {vals} |")
    return "\n".join(lines) + "\n"


# ============================================================== the tune


def tune(
    config_path_or_spec: str | Path | TuneSpec,
    *,
    out_dir: str | Path | None = None,
    resume: bool = False,
    progress: bool = True,
    budget_mb: float = DEFAULT_BUDGET_MB,
    devices=None,
    width: int | None = None,
    stop_after: int | None = None,
    evaluate_report: bool = True,
    plot: bool = True,
) -> TuneResult:
    """Tune TGACO's dynamic parameters for a family of maps with evolution strategies.

    Args:
      config_path_or_spec: a tune TOML file (``configs/tune.toml``) or a :class:`TuneSpec`.
      out_dir: where ``state.npz`` (after every step), ``tune.json``, ``tune_convergence.png``
        and ``report.md`` go; None = nothing is written and nothing can be resumed.
      resume: continue the tune saved in ``out_dir`` (it must be the same tune).
      progress: show a progress bar (step, fitness, ETA).
      budget_mb: memory budget of one batched call (all devices), MiB.
      devices, width: as for :func:`tgaco_jax.batch.sweep`.
      stop_after: run at most this many ES steps in this call, then return (a partial
        result, ``completed=False``); the saved state lets ``resume`` continue.
      evaluate_report: evaluate the Table 1 grid and the test maps after the last step.
      plot: draw the convergence plot (with ``out_dir``).

    Returns:
      A :class:`TuneResult`.
    """
    spec = (
        config_path_or_spec
        if isinstance(config_path_or_spec, TuneSpec)
        else load_tune_config(config_path_or_spec)
    )
    if stop_after is not None and (isinstance(stop_after, bool) or int(stop_after) < 0):
        raise ValueError(f"stop_after must be a non-negative integer, got {stop_after!r}")
    out = Path(out_dir) if out_dir is not None else None
    state_path = out / "state.npz" if out is not None else None
    if resume and out is None:
        raise ValueError("resume needs out_dir (--out), the folder of the interrupted tune")
    fp = spec.fingerprint()
    opt = _optimizer(spec)
    z = spec.space.coords(spec.init)
    opt_state = opt.init(jnp.asarray(z))
    start, history = 0, []
    if state_path is not None and state_path.exists():
        if not resume:
            raise ValueError(
                f"{out}: already holds a tune; pass --resume to continue it, or choose another --out"
            )
        start, z, opt_state, history = _load_state(state_path, fp, opt_state)
    elif state_path is not None:
        out.mkdir(parents=True, exist_ok=True)

    family = prepare_family(spec)
    ev = _Evaluator(spec, family, budget_mb=budget_mb, devices=devices, width=width)
    end = spec.steps if stop_after is None else min(spec.steps, start + int(stop_after))

    bar = None
    if progress and end > start:
        from tqdm.auto import tqdm

        bar = tqdm(
            total=spec.steps,
            initial=start,
            unit="step",
            desc=f"tune {spec.name}",
            dynamic_ncols=True,
        )
    try:
        for t in range(start, end):
            z, opt_state, rec = _es_step(spec, family, ev, opt, z, opt_state, t)
            history.append(rec)
            if state_path is not None:
                _save_state(
                    state_path,
                    fingerprint=fp,
                    step=t + 1,
                    z=z,
                    opt_state=opt_state,
                    history=history,
                )
            if bar is not None:
                bar.set_postfix(fitness=f"{rec['fitness']:.4f}", grad=f"{rec['grad_norm']:.2f}")
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()

    tuned_params = spec.space.params(z)
    result = TuneResult(
        params={k: float(tuned_params[k]) for k in Params._fields},
        tuned=spec.space.show(z),
        history=history,
        report=[],
        grid=[],
        comparison={},
        paths={},
        spec=spec,
        completed=end >= spec.steps,
        family=[
            {
                "name": n,
                "part": "train" if i < family.n_train else "test",
                "f_ref": float(family.ref[i]),
                "reference": spec.reference,
            }
            for i, n in enumerate(family.names)
        ],
    )
    if state_path is not None:
        result.paths["state"] = state_path
    if result.completed and evaluate_report:
        _report(spec, family, ev, result)
    result.compile_s, result.run_s = ev.compile_s, ev.run_s
    if out is not None and result.completed:
        if plot and history:
            result.paths["plot"] = plot_tune(result, out / "tune_convergence.png")
        result.paths["json"] = out / "tune.json"
        write_json_atomic(result.paths["json"], jsonable(result.to_dict()))
        if result.report:
            result.paths["report"] = out / "report.md"
            write_text_atomic(result.paths["report"], report_markdown(result))
    return result


#: The planner's own parameters (what "paper defaults" resets); the rest (λ's, limits) is
#: the problem and comes from the tune's base.
_PLANNER_PARAMS = (
    "alpha",
    "beta",
    "rho",
    "q",
    "tau0",
    "tau_min",
    "tau_max",
    "mu1",
    "mu2",
    "straightness",
    "geodesic",
)


def paper_defaults(spec: TuneSpec) -> dict[str, float]:
    """The paper's parameters (PAPER_DEFAULTS) on the tune's problem (its λ's and limits)."""
    return {**spec.space.base, **{k: PAPER_DEFAULTS[k] for k in _PLANNER_PARAMS}}


def _report(spec: TuneSpec, family: Family, ev: _Evaluator, result: TuneResult) -> None:
    """The Table 1 grid on the training maps, then tuned / defaults / grid best on the test maps."""
    defaults = paper_defaults(spec)
    sets, labels, _ = build_param_sets(
        {**defaults, **spec.grid_base},
        spec.grid_axes,
        "one-at-a-time",
        where=f"{spec.where} [grid]",
    )
    uniq: dict[str, dict[str, float]] = {}
    for s, lab in zip(sets, labels, strict=True):
        key = json.dumps({k: s[k] for k in ("alpha", "beta", "rho")}, sort_keys=True)
        uniq.setdefault(key, {**s, "_label": lab})  # type: ignore[dict-item]
    grid_sets = [{k: v for k, v in s.items() if k != "_label"} for s in uniq.values()]
    grid_labels = [str(s["_label"]) for s in uniq.values()]

    # training maps: the grid, the defaults and the tuned set, with the same seeds
    seeds = _train_seeds(spec, 0, spec.grid_seeds_per_map)
    tr = evaluate(
        spec, family, grid_sets + [defaults, result.params], family.train, seeds, evaluator=ev
    )
    g = len(grid_sets)
    order = np.argsort(tr["fitness"][:g], kind="stable")
    result.grid = [
        {
            "label": grid_labels[i],
            "alpha": grid_sets[i]["alpha"],
            "beta": grid_sets[i]["beta"],
            "rho": grid_sets[i]["rho"],
            "score_mean": float(tr["fitness"][i]),
            "success_rate": float(np.isfinite(tr["objective"][i]).mean()),
        }
        for i in order
    ]
    best = grid_sets[int(order[0])]

    # test maps: the three methods, the same colony seeds (kept apart from training)
    methods = [("tuned", result.params), ("paper defaults", defaults), ("Table 1 best", best)]
    te = evaluate(spec, family, [p for _, p in methods], family.test, spec.test_seeds, evaluator=ev)
    rows = []
    for i, (name, p) in enumerate(methods):
        rows.append(_row(name, "test", p, {k: te[k][i] for k in ("objective", "score")}))
    for i, (name, p) in zip((g + 1, g, int(order[0])), methods, strict=True):
        rows.append(_row(name, "train", p, {k: tr[k][i] for k in ("objective", "score")}))
    result.report = rows
    diff = (te["score"][0] - te["score"][1]).ravel()
    result.comparison = {
        "n": int(diff.size),
        "mean_diff": float(diff.mean()),
        "stderr": float(diff.std(ddof=1) / math.sqrt(diff.size)) if diff.size > 1 else 0.0,
        "wins": int((diff < 0).sum()),
        "ties": int((diff == 0).sum()),
        "losses": int((diff > 0).sum()),
        "per_map": {
            family.names[m]: {
                name: float(te["score"][i, j].mean()) for i, (name, _) in enumerate(methods)
            }
            for j, m in enumerate(family.test)
        },
    }


# ============================================================== the picture


def plot_tune(result: TuneResult, file: str | os.PathLike, *, dpi: int = 120) -> Path:
    """Convergence of a tune, saved as PNG: the fitness per step (the centre's mean
    ``f / f_ref`` on the training maps, and the best and mean of the candidates), and the
    trajectory of every tuned parameter (each in its own panel)."""
    from .viz import _figure  # the plotting module owns matplotlib (lazy, Agg canvas)

    h = result.history
    if not h:
        raise ValueError("plot_tune: the tune has no steps yet")
    steps = np.array([r["step"] + 1 for r in h])
    last = len(h) + 1  # the tuned (final) values: after the last step's update
    names = [n for n in h[0]["params"] if n != "mu1" or "mu_balance" not in result.spec.space.names]
    n = len(names)
    cols = 3
    rows = 1 + -(-n // cols)
    fig = _figure((4.0 * cols, 3.0 * rows), dpi)
    ax = fig.add_subplot(rows, 1, 1)
    ax.plot(steps, [r["fitness"] for r in h], "o-", color="#1f77b4", lw=2, label="centre z")
    ax.plot(
        steps,
        [r["candidates_mean"] for r in h],
        "--",
        color="#7f7f7f",
        label="candidates z ± σε, mean",
    )
    ax.plot(
        steps, [r["candidates_best"] for r in h], ":", color="#ff7f0e", label="candidates, best"
    )
    for r in result.report:
        if r["maps"] == "train" and r["method"] in ("paper defaults", "tuned"):
            tuned = r["method"] == "tuned"
            ax.plot(
                [last],
                [r["score_mean"]],
                "*" if tuned else "s",
                ms=12 if tuned else 7,
                color="#2ca02c" if tuned else "#d62728",
                label=f"{r['method']}, re-evaluated (grid seeds)",
            )
    ax.set_xlabel("ES step (each on fresh training colony seeds)")
    ax.set_ylabel("mean f / f_ref, training maps")
    ax.set_title(f"tune {result.spec.name}: fitness (lower is better)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    for i, name in enumerate(names):
        a = fig.add_subplot(rows, cols, cols + i + 1)
        a.plot(steps, [r["params"][name] for r in h], "o-", ms=3, color="#9467bd")
        a.plot([last], [result.tuned[name]], "*", ms=10, color="#2ca02c")
        a.axhline(PAPER_DEFAULTS[name], color="#d62728", lw=1, ls="--", alpha=0.7)
        balance = name == "mu2" and "mu_balance" in result.spec.space.names
        what = "mu2 (μ1 = 1 − μ2)" if balance else name
        a.set_title(f"{what}; dashed: paper, star: tuned", fontsize=9)
        a.set_xlabel("ES step", fontsize=8)
        a.grid(True, alpha=0.3)
    fig.tight_layout()
    out = Path(file)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, format="png")
    return out


# ============================================================== the command line


def _add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", required=True, help="tune TOML file (e.g. configs/tune.toml)")
    p.add_argument(
        "--out",
        metavar="DIR",
        help="output folder: state.npz after every step, tune.json, tune_convergence.png, report.md",
    )
    p.add_argument("--resume", action="store_true", help="continue the interrupted tune in DIR")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument(
        "--budget-mb",
        type=float,
        default=DEFAULT_BUDGET_MB,
        help=f"memory budget of one batched call, MiB (default {DEFAULT_BUDGET_MB})",
    )


def add_cli(subparsers) -> argparse.ArgumentParser:
    """Add the ``tune`` subcommand to an argparse ``subparsers`` (``tgaco tune ...``)."""
    p = subparsers.add_parser(
        "tune",
        help="tune the dynamic parameters for a map family (evolution strategies + optax)",
        description=(
            "Tune TGACO's dynamic parameters on generated training maps with evolution strategies "
            "and report tuned vs paper defaults vs the Table 1 grid's best on kept-apart maps."
        ),
    )
    _add_arguments(p)
    p.set_defaults(func=cli_tune)
    return p


def cli_tune(args: argparse.Namespace) -> int:
    """Run a tune from parsed arguments and print its report; ``ValueError`` for bad input."""
    if args.resume and not args.out:
        raise ValueError("--resume needs --out DIR, the folder of the interrupted tune")
    if not args.budget_mb > 0:
        raise ValueError(f"--budget-mb must be positive, got {args.budget_mb:g}")
    res = tune(
        args.config,
        out_dir=args.out,
        resume=args.resume,
        progress=not args.no_progress,
        budget_mb=args.budget_mb,
    )
    s = res.spec
    print(
        f"tune {s.name}: {s.steps} ES steps x {2 * s.pairs + 1} candidates x {len(s.train_maps)} maps "
        f"x {s.seeds_per_map} seeds; {s.config.n_ants} ants x {s.config.n_iters} iterations; "
        f"compile {res.compile_s:.1f} s, runs {res.run_s:.1f} s"
    )
    print("tuned: " + ", ".join(f"{k}={v:.4g}" for k, v in res.tuned.items()))
    print(report_markdown(res), end="")
    for k, v in res.paths.items():
        print(f"{k}: {v}")
    return 0


def main(argv: list[str] | None = None) -> int:
    """``python -m tgaco_jax.tune --config FILE [--out DIR] ...``: the same as ``tgaco tune``."""
    from .cli import main as cli_main

    return cli_main(["tune", *(sys.argv[1:] if argv is None else argv)])


if __name__ == "__main__":
    sys.exit(main())
