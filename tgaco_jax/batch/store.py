"""The result store of a sweep: ``manifest.json`` and one ``runs_LO_HI.json`` per chunk.

The manifest holds the sweep's fingerprint (the sweep and the map itself); a folder with
another fingerprint is never reused. Each chunk file is written atomically as soon as its
chunk is done, so an interrupted sweep resumes from the runs already stored, whatever
chunking wrote them (a run is placed by its index and checked by its set and seed).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import InputError
from ..provenance import environment, write_json_atomic
from ..result import PlanResult

if TYPE_CHECKING:
    from .spec import SweepSpec

__all__ = ["open_store", "write_chunk", "run_record", "record_result"]


def run_record(r: PlanResult, set_i: int, seed: int) -> dict[str, Any]:
    """The stored record of one run: its result's dict with its set and seed."""
    d = r.to_dict()
    d.update(set=set_i, seed=seed)
    return d


def record_result(d: Mapping[str, Any]) -> PlanResult:
    """The :class:`PlanResult` of a stored record (``None`` figures are infinite)."""

    def num(v):
        return math.inf if v is None else float(v)

    return PlanResult(
        algorithm=d["algorithm"],
        success=bool(d["success"]),
        path=np.asarray(d["path"], dtype=np.int64).reshape(-1, 3),
        distance=num(d["distance"]),
        total_angle_deg=num(d["total_angle_deg"]),
        turns=int(d["turns"]),
        objective=num(d["objective"]),
        runtime_s=float(d["runtime_s"]),
        compile_s=float(d["compile_s"]),
        message=d["message"],
        history={k: np.array([num(x) for x in v]) for k, v in (d.get("history") or {}).items()},
        extras=d.get("extras", {}),
    )


def _manifest(spec: SweepSpec, md, world, fp: str) -> dict[str, Any]:
    return {
        "fingerprint": fp,
        "name": spec.name,
        "map": md.name,
        "shape": list(world.occupancy.shape),
        "start": [int(v) for v in world.start],
        "goal": [int(v) for v in world.goal],
        "algorithm": spec.algorithm,
        "config": spec.config.__dict__,
        "param_sets": spec.param_sets,
        "labels": spec.labels,
        "seeds": spec.seeds,
        "n_runs": spec.n_runs,
        "environment": environment(),
    }


def _stored_runs(out_path: Path, set_idx: np.ndarray, run_seeds: np.ndarray) -> dict[int, Any]:
    """Run index -> record of every stored run that is run ``i`` of this sweep."""
    n_runs = len(set_idx)
    stored: dict[int, dict[str, Any]] = {}
    for f in sorted(out_path.glob("runs_*.json")):
        doc = json.loads(f.read_text())
        for j, rec in enumerate(doc["runs"]):
            i = int(doc["lo"]) + j
            if (
                i < n_runs
                and rec.get("set") == int(set_idx[i])
                and rec.get("seed") == int(run_seeds[i])
            ):
                stored[i] = rec
    return stored


def open_store(
    out_path: Path,
    spec: SweepSpec,
    md,
    world,
    *,
    resume: bool,
    set_idx: np.ndarray,
    run_seeds: np.ndarray,
) -> dict[int, dict[str, Any]]:
    """Open the store of a sweep in ``out_path``: the runs already stored (run index ->
    record). A new folder gets the manifest; a folder of another sweep, a folder of this
    sweep without ``resume``, or a path that is not a folder is a ``ValueError``."""
    if out_path.exists() and not out_path.is_dir():
        raise InputError(f"{out_path}: exists and is not a folder; choose another --out")
    manifest = out_path / "manifest.json"
    fp = spec.fingerprint(world)
    if not manifest.exists():
        write_json_atomic(manifest, _manifest(spec, md, world, fp))
        return {}
    try:
        old = json.loads(manifest.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError):
        raise InputError(
            f"{manifest}: not a readable sweep manifest; choose another --out"
        ) from None
    if old.get("fingerprint") != fp:
        raise InputError(
            f"{out_path}: holds a different sweep (fingerprint {old.get('fingerprint')}); choose another --out"
        )
    if not resume:
        raise InputError(
            f"{out_path}: already holds this sweep; pass --resume to continue it, or choose another --out"
        )
    return _stored_runs(out_path, set_idx, run_seeds)


def write_chunk(out_path: Path, lo: int, hi: int, records: list[dict[str, Any]]) -> None:
    """Write the records of runs ``lo .. hi`` as ``runs_LO_HI.json``, atomically."""
    write_json_atomic(
        out_path / f"runs_{lo:06d}_{hi:06d}.json", {"lo": lo, "hi": hi, "runs": records}
    )
