"""TGACO compiled with numba, one thread, one loop per ant: the strongest CPU peer of the engine.

The same faithful algorithm as the JAX engine's default and as ``numpy_tgaco.py`` (DESIGN §3:
node pheromone, the target guidance of Eqs. 8–9, anti-deadlock backtracking with dead marks
kept for the walk, Eq. 11's deposit, the turn/pitch/L_max candidate rule, the legal-move mask
of the map computed once), written the way a performance-minded researcher would write it
for a CPU: plain loops over iterations, ants, steps and the 26 moves, compiled by numba to
machine code, with the engine's own shortcuts (the heuristic from a table, lazy evaporation:
only deposited cells are touched; the marks of a walk cleared by the cells it entered; the
turn and pitch limits in the legal-move word) and the ant's cell tracked by its moves (no
divisions a step). By default (``variant="tables"``) Eq. (6)'s weights are products of
tables, with no log or exp a candidate: 1.6–1.7x faster than the engine's log-space
arithmetic in the same loops (``variant="log"``), on the same walks. It is benchmark-only
(the optional ``bench`` extra: ``pip install -e .[bench]``), never imported by the package.

    python experiments/numba_tgaco.py --map paper-20 [--seeds 3] [--ants 50 --iters 50]
        [--variant tables|log]

Its random stream is NumPy's inside numba (``np.random.seed``): a seed repeats its path, but
only distributions can agree with the engine.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from typing import NamedTuple

import numpy as np

try:
    import numba

    _njit = numba.njit
except ImportError:  # pragma: no cover - the bench extra is optional
    numba = None

    def _njit(*args, **kwargs):  # without numba the functions stay Python (run() refuses)
        return lambda f: f


from tgaco_jax.grid import MOVE_LENGTHS, MOVE_PITCH_DEG, MOVES, TURN_EXT
from tgaco_jax.metrics import ANGLE_TOL_DEG, LENGTH_TOL
from tgaco_jax.params import PAPER_DEFAULTS, Config

__all__ = ["available", "NumbaResult", "run"]


def available() -> bool:
    """Whether numba is installed (the ``bench`` extra)."""
    return numba is not None


class NumbaResult(NamedTuple):
    success: bool
    path: np.ndarray  # int[K, 3]
    objective: float
    runtime_s: float  # the colony alone (compiled; the first call compiles and is not timed)
    ant_steps: int  # forward moves and backtracks of every walk


@_njit(inline="always")
def _deposit(tau, tau_a, alpha, last, c, amount, t, keep, tau_min, tau_max):
    if last[c] <= t:  # first deposit on c this iteration: bring it up to date
        age = t - last[c]
        tau[c] = max(tau[c] * keep**age, tau_min) * keep
        last[c] = t + 1
    tau[c] = min(tau[c] + amount, tau_max)
    tau_a[c] = tau[c] ** alpha  # τ^α as of iteration last[c]: the table of the linear form


@_njit(inline="always")
def _log_weight(tau, last, c, t, log_keep, log_tmin, alpha, beta, le):
    """Eq. (6) in log space for cell ``c``: lazy evaporation (τ decayed by its age, floored at
    τ_min) and ``le`` = log η from the table."""
    lt = math.log(max(tau[c], 1e-30)) + (t - last[c]) * log_keep
    return alpha * max(lt, log_tmin) + beta * le


def _make_kernel(tables: bool):
    """The colony's kernel with Eq. (6) as products of tables (``tables``) or in log space.

    ``tables`` is a constant of the compiled code (numba freezes a closure's variables), so
    each kernel holds only its own form's branches.
    """

    @_njit(nogil=True)
    def kernel(
        legal,  # uint32[N]
        off,  # int64[26]
        shape,  # int64[3]
        start,  # int64
        goal,  # int64
        limit,  # uint32[27]: the moves within the turn limit after move prev and the pitch limit
        lengths,  # float64[26]
        turn_deg,  # float64[27, 27]
        moves_xyz,  # int64[26, 3]
        p,  # float64[]: alpha beta rho q tau0 tau_min tau_max mu1 mu2 lambda1 lambda2 l_max
        log_eta,  # float64[26, 7]: log η of move m when C_G − S_G = k − 3
        n_ants,
        n_iters,
        n_steps,
        n_early,
        seed,
    ):
        np.random.seed(seed)
        alpha, beta, rho, q, tau0, tau_min, tau_max = p[0], p[1], p[2], p[3], p[4], p[5], p[6]
        lam1, lam2, l_max = p[9], p[10], p[11]  # mu1, mu2 (p[7], p[8]) are in log_eta
        n = legal.shape[0]
        Y, Z = shape[1], shape[2]
        gx, gy, gz = goal // (Y * Z), (goal // Z) % Y, goal % Z
        sx, sy, sz = start // (Y * Z), (start // Z) % Y, start % Z
        tau = np.full(n, tau0)
        last = np.zeros(n, np.int64)  # the iteration each cell's τ is up to date for
        keep = 1.0 - rho
        log_keep = math.log(keep) if keep > 0 else -1e30
        log_tmin = math.log(max(tau_min, 1e-30))
        # the tables of the linear form of Eq. (6): τ^α of every cell as of its last deposit, the
        # decay keep^(α·age) by age, τ_min^α, and η^β by move and C_G − S_G
        tau_a = np.full(n, tau0**alpha)
        kpow = np.exp(alpha * log_keep * np.arange(n_iters + 2))
        tmin_a = tau_min**alpha if tau_min > 0 else 0.0
        eta_b = np.exp(beta * log_eta)
        mark = np.zeros(n, np.uint8)  # on the path or dead, this walk
        cells = np.zeros((n_ants, n_steps + 1), np.int64)
        mvs = np.zeros((n_ants, n_steps + 1), np.int64)
        depth = np.zeros(n_ants, np.int64)
        fval = np.full(n_ants, np.inf)
        entered = np.zeros(n_steps + 1, np.int64)
        best_f = np.inf
        best_cells = np.zeros(n_steps + 1, np.int64)
        best_depth = -1
        w = np.zeros(26)
        ks = np.zeros(26, np.int64)  # C_G − S_G + 3 of each candidate (the fallback reads it)
        total = 0
        sqrt2m1 = math.sqrt(2.0) - 1.0
        sqrt3m2 = math.sqrt(3.0) - math.sqrt(2.0)
        for t in range(n_iters):
            for a in range(n_ants):
                d = 0
                cells[a, 0] = start
                mvs[a, 0] = 26  # NO_MOVE
                mark[start] = 1
                n_ent = 0
                dist = 0.0
                reached = False
                pos = start
                x, y, z = sx, sy, sz
                for _ in range(n_steps):
                    total += 1
                    prev = mvs[a, d]
                    cg = abs(gx - x) + abs(gy - y) + abs(gz - z)
                    bits = legal[pos] & limit[prev]
                    wmax = -np.inf
                    for m in range(26):
                        w[m] = -np.inf
                        if not (bits >> m) & 1:
                            continue
                        nb = pos + off[m]
                        if mark[nb]:
                            continue
                        rx = abs(gx - x - moves_xyz[m, 0])
                        ry = abs(gy - y - moves_xyz[m, 1])
                        rz = abs(gz - z - moves_xyz[m, 2])
                        if l_max < np.inf:
                            hi = max(rx, max(ry, rz))
                            lo = min(rx, min(ry, rz))
                            mid = rx + ry + rz - hi - lo
                            octile = hi + sqrt2m1 * mid + sqrt3m2 * lo
                            if dist + lengths[m] + octile > l_max:
                                continue
                        k = cg - (rx + ry + rz) + 3  # C_G − S_G + 3 (Eqs. 8-9), 0..6
                        if tables:  # τ^α decayed by its age, floored, times η^β: no log, no exp
                            w[m] = max(tau_a[nb] * kpow[t - last[nb]], tmin_a) * eta_b[m, k]
                            ks[m] = k
                        else:
                            w[m] = _log_weight(
                                tau, last, nb, t, log_keep, log_tmin, alpha, beta, log_eta[m, k]
                            )
                        if w[m] > wmax:
                            wmax = w[m]
                    if wmax == -np.inf:  # stuck: backtrack (the cell stays marked: dead)
                        if d == 0:
                            break
                        dist -= lengths[prev]
                        pos -= off[prev]
                        x -= moves_xyz[prev, 0]
                        y -= moves_xyz[prev, 1]
                        z -= moves_xyz[prev, 2]
                        d -= 1
                        continue
                    s = 0.0
                    log_space = not tables
                    if tables:
                        for m in range(26):
                            if w[m] > -np.inf:
                                s += w[m]
                        if 0.0 < s < np.inf:
                            for m in range(26):
                                w[m] = max(w[m], 0.0)
                        else:  # the products under- or overflowed: this step in log space
                            wmax = -np.inf
                            for m in range(26):
                                if w[m] > -np.inf:
                                    w[m] = _log_weight(
                                        tau,
                                        last,
                                        pos + off[m],
                                        t,
                                        log_keep,
                                        log_tmin,
                                        alpha,
                                        beta,
                                        log_eta[m, ks[m]],
                                    )
                                    wmax = max(wmax, w[m])
                            log_space = True
                    if log_space:
                        s = 0.0
                        for m in range(26):
                            w[m] = math.exp(w[m] - wmax) if w[m] > -np.inf else 0.0
                            s += w[m]
                    u = np.random.random() * s
                    c = 0.0
                    pick = -1
                    for m in range(26):
                        if w[m] > 0.0:
                            pick = m
                            c += w[m]
                            if c > u:
                                break
                    nb = pos + off[pick]
                    pos = nb
                    x += moves_xyz[pick, 0]
                    y += moves_xyz[pick, 1]
                    z += moves_xyz[pick, 2]
                    d += 1
                    cells[a, d] = nb
                    mvs[a, d] = pick
                    mark[nb] = 1
                    entered[n_ent] = nb
                    n_ent += 1
                    dist += lengths[pick]
                    if nb == goal:
                        reached = True
                        break
                # clear the marks of this walk (the cells it entered, and the start)
                for i in range(n_ent):
                    mark[entered[i]] = 0
                mark[start] = 0
                depth[a] = d
                if reached:
                    ang = 0.0
                    for i in range(1, d):
                        ang += turn_deg[mvs[a, i], mvs[a, i + 1]]
                    fval[a] = lam1 * dist + lam2 * ang
                else:
                    fval[a] = np.inf
            for a in range(n_ants):
                if fval[a] < best_f:
                    best_f = fval[a]
                    best_depth = depth[a]
                    best_cells[: best_depth + 1] = cells[a, : best_depth + 1]
            # Eqs. (10)-(11), lazily (as the engine does): only the deposited cells are touched;
            # each is brought up to date (decayed by its age, floored, evaporated once more)
            # before its first deposit of the iteration, then capped
            if t < n_early:
                if best_depth >= 0:
                    for i in range(best_depth + 1):
                        _deposit(
                            tau,
                            tau_a,
                            alpha,
                            last,
                            best_cells[i],
                            q / best_f,
                            t,
                            keep,
                            tau_min,
                            tau_max,
                        )
            else:
                for a in range(n_ants):
                    if fval[a] < np.inf:
                        for i in range(depth[a] + 1):
                            _deposit(
                                tau,
                                tau_a,
                                alpha,
                                last,
                                cells[a, i],
                                q / fval[a],
                                t,
                                keep,
                                tau_min,
                                tau_max,
                            )
        return best_f, best_cells, best_depth, total

    return kernel


#: The two kernels, by variant (each compiles on its first call).
_KERNELS = {"tables": _make_kernel(True), "log": _make_kernel(False)}


def run(
    world, config: Config | None = None, seed: int = 0, params=None, variant: str = "tables"
) -> NumbaResult:
    """Faithful TGACO with numba on a prepared :class:`~tgaco_jax.world.World`.

    ``variant``: ``"tables"`` (the default, the faster) computes Eq. (6)'s weights as products
    of tables, ``max(τ^α · keep^(α·age), τ_min^α) · η^β``: τ^α of a cell is kept beside τ at
    each deposit, the decay by age and η^β (by move and ``C_G − S_G``) are tables of the run,
    so a candidate costs two reads and two products, no log and no exp; a step whose products
    under- or overflow (never with the paper's parameters) falls back to log space.
    ``"log"`` computes them in log space as the engine does (``α·log τ + β·log η``, one log and
    one exp a candidate). Both draw one number a forward step in the same order, so a seed
    gives both the same walks up to the rounding of the weights.
    """
    if variant not in ("tables", "log"):
        raise ValueError(f"variant must be 'tables' or 'log', got {variant!r}")
    if numba is None:
        raise RuntimeError("numba is not installed: pip install -e .[bench]")
    cfg = config or Config()
    p = dict(PAPER_DEFAULTS, **(params or {}))
    shape = np.asarray(world.legal.shape, np.int64)
    X, Y, Z = (int(v) for v in shape)
    legal = np.ascontiguousarray(np.asarray(world.legal, np.uint32).reshape(-1))
    off = (MOVES @ np.array([Y * Z, Z, 1])).astype(np.int64)
    flat = lambda c: int((int(c[0]) * Y + int(c[1])) * Z + int(c[2]))  # noqa: E731
    turn_ok = np.vstack(
        [TURN_EXT[:26, :26] <= p["max_turn_deg"] + ANGLE_TOL_DEG, np.ones((1, 26), bool)]
    )
    pitch_ok = MOVE_PITCH_DEG <= p["max_pitch_deg"] + ANGLE_TOL_DEG
    bit = np.left_shift(np.uint32(1), np.arange(26, dtype=np.uint32))
    limit = np.where(turn_ok & pitch_ok, bit, np.uint32(0)).sum(axis=1).astype(np.uint32)
    l_max = float(p["l_max"]) + LENGTH_TOL  # the engine's tolerance
    pv = np.array(
        [
            p[k]
            for k in (
                "alpha",
                "beta",
                "rho",
                "q",
                "tau0",
                "tau_min",
                "tau_max",
                "mu1",
                "mu2",
                "lambda1",
                "lambda2",
            )
        ]
        + [l_max],
        np.float64,
    )
    diff = np.arange(-3, 4)
    tg = (np.sin(diff * np.pi / 6.0) + 1.0) / 2.0
    log_eta = np.log(np.maximum(p["mu1"] / MOVE_LENGTHS[:, None] + p["mu2"] * tg[None, :], 1e-12))
    n_steps = cfg.steps_for(world.legal.shape)
    n_early = int(round(cfg.early_fraction * cfg.n_iters))
    args = (
        legal,
        off,
        shape,
        flat(world.start),
        flat(world.goal),
        limit,
        MOVE_LENGTHS.astype(np.float64),
        TURN_EXT.astype(np.float64),
        MOVES.astype(np.int64),
        pv,
        np.ascontiguousarray(log_eta, np.float64),
        cfg.n_ants,
        cfg.n_iters,
        n_steps,
        n_early,
        int(seed),
    )
    t0 = time.perf_counter()
    best_f, best_cells, best_depth, total = _KERNELS[variant](*args)
    dt = time.perf_counter() - t0
    if best_depth < 0 or not math.isfinite(best_f):
        path = np.zeros((0, 3), np.int64)
    else:
        c = best_cells[: best_depth + 1]
        path = np.stack([c // (Y * Z), (c // Z) % Y, c % Z], -1)
    return NumbaResult(bool(len(path)), path, float(best_f), dt, int(total))


def warm_up(world, config: Config | None = None) -> float:
    """Compile both kernels (one short run each); returns the seconds it took."""
    cfg = config or Config()
    t0 = time.perf_counter()
    tiny = Config(n_ants=2, n_iters=1, max_steps=min(8, cfg.steps_for(world.legal.shape)))
    for variant in _KERNELS:
        run(world, tiny, variant=variant)
    return time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--map", default="paper-20")
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--ants", type=int, default=Config.n_ants)
    ap.add_argument("--iters", type=int, default=Config.n_iters)
    ap.add_argument("--variant", choices=("tables", "log"), default="tables")
    a = ap.parse_args(argv)
    if not available():
        print("numba is not installed: pip install -e .[bench]", file=sys.stderr)
        return 2
    from tgaco_jax.api import prepare_world
    from tgaco_jax.metrics import check_path

    md, world = prepare_world(a.map)
    cfg = Config(n_ants=a.ants, n_iters=a.iters)
    print(f"compile {warm_up(world, cfg):.2f} s")
    for s in range(a.seeds):
        r = run(world, cfg, seed=s, variant=a.variant)
        bad = check_path(r.path, world) if r.success else "no path"
        print(
            f"seed {s}: f {r.objective:.2f}, {r.runtime_s:.4f} s, {r.ant_steps} ant-steps "
            f"({r.ant_steps / r.runtime_s / 1e6:.1f} M/s), valid {bad is None}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
