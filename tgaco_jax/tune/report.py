"""What a tune returns (:class:`TuneResult`) and its report: rows, comparison, markdown."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..provenance import environment
from .family import Family
from .spec import TuneSpec

__all__ = ["TuneResult", "report_row", "comparison", "report_markdown"]


@dataclass
class TuneResult:
    """What :func:`~tgaco_jax.tune.tune` returns.

    Attributes:
      params: the tuned full parameter dict (every colony parameter and problem field, as
        :func:`~tgaco_jax.params.resolve` takes them).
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
      traces: how often the batched program was traced (1: the whole tune compiled once).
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
    traces: int = 0  # how often the batched program was traced (1: one compile)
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


def report_row(
    method: str, part: str, p: Mapping[str, float], res: Mapping[str, np.ndarray]
) -> dict[str, Any]:
    """One row of the report: a method's runs on the test (or training) maps."""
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


def comparison(
    family: Family, test: Mapping[str, np.ndarray], methods: Sequence[str]
) -> dict[str, Any]:
    """Method 0 (tuned) vs method 1 (defaults) on the test maps, paired by (map, seed), and
    every method's mean score per test map (``test``: :func:`~tgaco_jax.tune.evaluator.evaluate` on the test maps)."""
    diff = (test["score"][0] - test["score"][1]).ravel()
    return {
        "n": int(diff.size),
        "mean_diff": float(diff.mean()),
        "stderr": float(diff.std(ddof=1) / math.sqrt(diff.size)) if diff.size > 1 else 0.0,
        "wins": int((diff < 0).sum()),
        "ties": int((diff == 0).sum()),
        "losses": int((diff > 0).sum()),
        "per_map": {
            family.names[m]: {
                name: float(test["score"][i, j].mean()) for i, name in enumerate(methods)
            }
            for j, m in enumerate(family.test)
        },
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
