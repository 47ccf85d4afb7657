"""The search space of a tune: unconstrained coordinates ``z`` and the parameters they map to.

Each tuned parameter lives in an unconstrained coordinate ``z``; :class:`ParamSpace` maps
``z`` into the parameter's valid range (``PARAM_RANGES``, tightened by the config's
``bounds``): ``lo + (hi − lo)·sigmoid(z)`` for a bounded one (or the same in ``log``
space), ``lo + exp(z)`` / ``lo + softplus(z)`` for a half-open one, and the *μ balance*
``μ2 = sigmoid(z)``, ``μ1 = 1 − μ2`` (only the ratio μ2/μ1 of Eq. (8) matters, since
``η^β`` is normalised in Eq. (6); ``z = log(μ2/μ1)``). No ``z`` can leave the range: ``z``
is clipped to ``[−Z_MAX, Z_MAX]`` and every value is snapped into its range in float32.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from ..errors import InputError

__all__ = ["Z_MAX", "Dim", "ParamSpace"]

#: Every coordinate of the unconstrained vector is clipped to ``[−Z_MAX, Z_MAX]``.
Z_MAX = 20.0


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
            raise InputError(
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
            raise InputError(f"z must have {len(self.dims)} coordinates, got shape {z.shape}")
        if np.isnan(z).any():
            raise InputError("z contains NaN")
        out = {}
        for i, d in enumerate(self.dims):
            v = _snap_f32(d.value(z[..., i]), d.lo, d.hi, d.lo_open)
            out[d.name] = v.astype(np.float64)
        return out

    def params(self, z) -> dict[str, float]:
        """The full parameter dict of one ``z float[d]`` (valid for :func:`~tgaco_jax.params.resolve`)."""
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
