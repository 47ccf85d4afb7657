"""``tgaco plan``: plan one path and print its metrics (parsing and printing only)."""

from __future__ import annotations

import argparse
import sys
import time

from ..api import plan, prepare_world, resolve_map
from ..errors import InputError, clip
from ..keys import key_table
from ..maps import DEFAULT_MAP, load_map
from ..metrics import ATTITUDE_COUNTS, attitude_changes, path_metrics
from ..params import ALGORITHM_PRESETS, COLONY_DEFAULTS, resolve, split_params
from ..provenance import environment, output_path, write_json_atomic
from ..result import jsonable
from ..smooth import smooth, write_timed_csv, write_trajectory_csv
from ..smooth.timing import check_limits
from ..static import BUILTIN_ALGORITHMS as ALGORITHMS
from ..world import CORNER_RULES, inflate
from .common import EXIT_CODES, check_not_inputs, fmt, load_settings

__all__ = ["add_plan"]


def add_plan(sub) -> None:

    p = sub.add_parser(
        "plan",
        help="plan a path and print its metrics",
        description="Plan a 3D path on a voxel map.",
        epilog=EXIT_CODES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--map",
        default=DEFAULT_MAP,
        help=f"built-in map name or .npy/.npz/.3dmap file (default {DEFAULT_MAP})",
    )
    p.add_argument("--start", help="start cell x,y,z (default: the map's own, else 0,0,0)")
    p.add_argument(
        "--goal", help="goal cell x,y,z (default: the map's own, else the opposite corner)"
    )
    p.add_argument(
        "--algorithm", default="tgaco", choices=ALGORITHMS, help="planner (default tgaco)"
    )
    p.add_argument(
        "--rule", choices=CORNER_RULES, help="corner rule (default strict, or the config's)"
    )
    p.add_argument("--seed", type=int, default=0, help="random seed of the colonies (default 0)")
    p.add_argument("--config", help="TOML file with [config] and [params] tables")
    p.add_argument(
        "--set",
        action="append",
        metavar="KEY=VALUE",
        help="override a parameter or config key (repeatable); keys: "
        + ", ".join(k for k, *_ in key_table())
        + " (defaults, ranges and meanings: tgaco params)",
    )
    _add_map_options(p)
    _add_output_options(p)
    p.set_defaults(func=_cmd_plan)


def _add_map_options(p) -> None:
    """How the map file is read and changed, the time and the memory of the plan."""
    p.add_argument(
        "--free-is-one",
        action="store_true",
        help="the map file uses the paper's convention 0 = obstacle, 1 = free",
    )
    p.add_argument(
        "--time-limit",
        type=float,
        metavar="SECONDS",
        help="anytime colony: run as many iterations as fit in this much run time (blocks "
        "sized by the clock end within max(5%%, 50 ms) of it) and return the best path",
    )
    p.add_argument(
        "--threshold",
        type=float,
        metavar="T",
        help="the map file holds other numbers (occupancy probabilities, 0-255): values >= T "
        "are blocked (free with --free-is-one)",
    )
    p.add_argument(
        "--inflate",
        type=float,
        metavar="R",
        help="grow every obstacle by a ball of R cells (a vehicle's radius) before planning",
    )
    p.add_argument(
        "--memory-budget",
        type=float,
        metavar="MB",
        help="refuse a plan that needs more memory than this many MiB (default: what is available)",
    )


def _add_output_options(p) -> None:
    """What ``tgaco plan`` writes beside its table: JSON, pictures, a smoothed trajectory."""
    p.add_argument("--json", metavar="FILE", help="write the result as JSON")
    p.add_argument(
        "--plot",
        metavar="FILE",
        help="write a picture of the map and the path (.png, .pdf or .svg): a 3D view with a "
        "top and a side view",
    )
    p.add_argument(
        "--view",
        metavar="ELEV,AZIM",
        help="with --plot: the 3D camera angles in degrees (default 24,-58)",
    )
    p.add_argument(
        "--html",
        metavar="FILE.html",
        help="write an interactive 3D view to rotate (needs plotly: pip install 'tgaco-jax[viz]')",
    )
    p.add_argument(
        "--smooth", action="store_true", help="also smooth the path into a flyable trajectory"
    )
    p.add_argument(
        "--v-max",
        type=float,
        metavar="V",
        help="with --smooth: time the trajectory for a top speed of V cells/s (needs --a-max)",
    )
    p.add_argument(
        "--a-max",
        type=float,
        metavar="A",
        help="with --smooth: ... and an acceleration (along and across the path) of A cells/s²",
    )
    p.add_argument(
        "--csv",
        metavar="FILE.csv",
        help="with --smooth: write the trajectory as CSV (x,y,z; timed: t,x,y,z,vx,vy,vz,speed)",
    )
    p.add_argument(
        "--corridor",
        action="store_true",
        help="with --smooth and --plot: draw the trajectory's safe corridor (its free boxes)",
    )


def _plan_rows(res, md, world, cfg, prob, args, smooth_res) -> list[tuple[str, object]]:
    """The table ``tgaco plan`` prints."""

    rows = [
        ("algorithm", res.algorithm),
        ("map", f"{md.name} {tuple(world.occupancy.shape)}"),
        (
            "start -> goal",
            f"{tuple(int(v) for v in world.start)} -> {tuple(int(v) for v in world.goal)}",
        ),
        ("rule", world.rule),
        ("success", res.success),
    ]
    if res.success:
        m = path_metrics(res.path, problem=prob)
        rows += [
            ("cells", m.n_cells),
            ("distance", fmt(m.distance)),
            ("total angle (deg)", fmt(m.total_angle_deg, 1)),
            (
                "attitude changes",
                f"{m.turns} (counted per axis: {m.axis_changes}; heading and climb apart: "
                f"{m.heading_climb_changes})",
            ),
            (
                f"objective (l1={prob.lambda1:g}, l2={prob.lambda2:g} per {prob.angle_unit})",
                fmt(m.objective),
            ),
        ]
    rows += [("runtime (s)", fmt(res.runtime_s, 4)), ("compile (s)", fmt(res.compile_s, 2))]
    times = res.extras.get("times")
    if times:
        rows.append(("times (s)", ", ".join(f"{k[:-2]} {v:.3g}" for k, v in times.items())))
    geo = res.extras.get("geodesic")
    if geo:
        covers = (
            "the whole map"
            if geo["radius"] == float("inf")
            else f"paths up to {geo['radius']:.3g}x the shortest"
        )
        rows.append(("geodesic field", f"{geo['cells']} cells: {covers}"))
    if cfg is not None:
        rows.insert(4, ("seed", args.seed))
        rows.append(("ants x iterations", f"{cfg.n_ants} x {cfg.n_iters}"))
        if "iterations_run" in res.extras:
            rows.append(
                (
                    "iterations run",
                    f"{res.extras['iterations_run']} (time limit {res.extras['time_limit_s']:g} s)",
                )
            )
    rows.append(("message", res.message))
    if smooth_res is not None:
        b, a = smooth_res.before, smooth_res.after
        rows += [
            ("smoothed", f"{smooth_res.smoothed} (collision-free: {smooth_res.collision_free})"),
            ("length before/after", f"{fmt(b['length'])} / {fmt(a['length'])}"),
            (
                "max curvature before/after",
                f"{fmt(b['max_curvature'])} / {fmt(a['max_curvature'])}",
            ),
            (
                "total turning (deg) before/after",
                f"{fmt(b['total_turning_deg'], 1)} / {fmt(a['total_turning_deg'], 1)}",
            ),
            ("smoothing", smooth_res.message),
        ]
        timed, check = smooth_res.timed, smooth_res.timed_check
        if timed is not None and check is not None:
            rows += [
                ("flight time (s)", fmt(float(timed.duration), 2)),
                (
                    "max speed / along / across",
                    f"{fmt(check.max_speed, 2)} cells/s / {fmt(check.max_tangential_accel, 2)} / "
                    f"{fmt(check.max_lateral_accel, 2)} cells/s² (limits {args.v_max:g}, "
                    f"{args.a_max:g}; verified: {check.ok})",
                ),
            ]
    return rows


def _attitude(res) -> dict | None:
    """The path's attitude changes counted three ways (``metrics.attitude_changes``)."""
    if not res.success:
        return None

    return {c: attitude_changes(res.path, c) for c in ATTITUDE_COUNTS}


def _plan_json(res, md, world, cfg, prob, colony_values, args, smooth_res) -> dict:
    """The document ``tgaco plan --json`` writes."""

    d = res.to_dict()
    out = {
        "algorithm": res.algorithm,
        "map": md.name,
        "shape": list(world.occupancy.shape),
        "start": [int(v) for v in world.start],
        "goal": [int(v) for v in world.goal],
        "rule": world.rule,
        "seed": args.seed,
        **{k: v for k, v in d.items() if k != "algorithm"},
        "problem": prob.to_dict(),
        "attitude_changes": _attitude(res),
        "params": colony_values if cfg is not None else None,
        "config": cfg.__dict__ if cfg is not None else None,
        "environment": environment(),
    }
    if smooth_res is not None:
        out["smoothing"] = smooth_res.to_dict()
    return out


def _cmd_plan(args) -> int:

    _check_outputs(args)
    params, config, rule = load_settings(args)
    colony = args.algorithm in ALGORITHM_PRESETS
    cfg, _, prob = resolve(args.algorithm if colony else "tgaco", params, config)

    t0 = time.perf_counter()
    if args.free_is_one or args.threshold is not None:
        md = load_map(args.map, free_is_one=args.free_is_one, threshold=args.threshold)
    else:
        md = resolve_map(args.map)
    t1 = time.perf_counter()
    if args.inflate:
        md = md._replace(occupancy=inflate(md.occupancy, args.inflate))
    try:
        md, world = prepare_world(md, args.start, args.goal, rule)
    except InputError as e:
        if not args.inflate:
            raise
        raise InputError(f"{e} (on the map grown by --inflate {args.inflate:g})") from None
    t2 = time.perf_counter()
    # prepared once: plan() reuses its legal-move mask
    res = plan(
        world,
        algorithm=args.algorithm,
        params=params,
        config=cfg,
        seed=args.seed,
        memory_budget_mb=args.memory_budget,
        time_limit=args.time_limit,
    )
    res.extras["map"] = md.name
    res.extras["map_options"] = {
        "free_is_one": bool(args.free_is_one),
        "threshold": args.threshold,
        "inflate": args.inflate or 0.0,
    }
    res.extras["times"].update(load_s=t1 - t0, prepare_s=t2 - t1)
    smooth_res = None
    if args.smooth:
        if not res.success:
            print("tgaco: note: no path, nothing to smooth", file=sys.stderr)
        else:
            smooth_res = smooth(
                res.path, world.occupancy, rule=world.rule, v_max=args.v_max, a_max=args.a_max
            )
            if args.csv and smooth_res.timed is not None:
                write_timed_csv(args.csv, smooth_res.timed)
            elif args.csv:
                write_trajectory_csv(args.csv, smooth_res.trajectory)
    shown_cfg = cfg if colony else None
    rows = _plan_rows(res, md, world, shown_cfg, prob, args, smooth_res)
    w = max(len(k) for k, _ in rows)
    for k, v in rows:
        print(f"{k:<{w}}  {v}")
    if args.json:
        values = {**COLONY_DEFAULTS, **ALGORITHM_PRESETS.get(args.algorithm, ({}, {}))[1]}
        values.update(split_params(params)[0])
        doc = _plan_json(res, md, world, shown_cfg, prob, values, args, smooth_res)
        write_json_atomic(args.json, jsonable(doc, keep_inf=True))
    if args.plot or args.html:
        _plan_plot(res, md, world, smooth_res, args)
    return 0 if res.success else 1


def _check_outputs(args) -> None:
    """Every output path and picture format of ``tgaco plan``, checked before any work."""

    if args.csv and not args.smooth:
        raise InputError("--csv needs --smooth")
    if args.corridor and not (args.smooth and args.plot):
        raise InputError(
            "--corridor needs --smooth and --plot (it draws the trajectory's corridor)"
        )
    for flag, v in (("--v-max", args.v_max), ("--a-max", args.a_max)):
        if v is not None and not args.smooth:
            raise InputError(f"{flag} needs --smooth (it times the smoothed trajectory)")
    if (args.v_max is None) != (args.a_max is None):
        given, missing = ("--v-max", "--a-max") if args.a_max is None else ("--a-max", "--v-max")
        raise InputError(f"{given} needs {missing} too: a timed trajectory needs both limits")
    if args.v_max is not None:
        try:
            check_limits(args.v_max, args.a_max)
        except InputError as e:
            raise InputError(f"--{str(e).replace('_', '-', 1)}") from None

    outputs = (("--json", args.json), ("--csv", args.csv), ("--plot", args.plot))
    check_not_inputs(
        (*outputs, ("--html", args.html)), (("map", args.map), ("config", args.config))
    )
    seen: dict = {}
    for flag, file in (*outputs, ("--html", args.html)):
        if file is not None:
            try:
                target = output_path(file)
            except InputError as e:
                raise InputError(f"{flag} {e}") from None
            if target in seen:
                raise InputError(f"{flag} and {seen[target]} name the same file {file}")
            seen[target] = flag
    if args.plot:
        # deferred: loads matplotlib (only when a figure is drawn)
        from ..viz import picture_format

        picture_format(args.plot)
    if args.view is not None:
        if not args.plot:
            raise InputError("--view needs --plot")
        args.view = _parse_view(args.view)
    if args.html:
        # deferred: loads matplotlib (only when a figure is drawn)
        from ..viz import html_path

        # deferred: loads plotly (only for --html)
        from ..viz.html import require_plotly

        html_path(args.html)
        require_plotly()  # a missing plotly is said before planning, not after


def _parse_view(text: str) -> tuple[float, float]:
    import math

    parts = text.split(",")
    try:
        elev, azim = (float(p) for p in parts)
    except ValueError:
        elev = azim = math.nan
    if not (math.isfinite(elev) and math.isfinite(azim)):
        raise InputError(
            f"--view: expected two finite numbers 'elev,azim' in degrees, got {clip(text, 60)!r}"
        )
    return elev, azim


def _plan_plot(res, md, world, smooth_res, args) -> None:
    """--plot: the three-panel picture; --html: the interactive view. A smoothed trajectory
    is drawn with its grid path (and coloured by speed when it is timed)."""
    name = res.algorithm
    paths = {name: res.path} if res.success else {}
    traj = {name: smooth_res.trajectory} if smooth_res is not None else None
    speeds = None
    if smooth_res is not None and smooth_res.timed is not None:
        traj = {name: smooth_res.timed.position}
        speeds = {name: smooth_res.timed.speed}
    title = f"{name} on {md.name}" + ("" if res.success else " (no path)")
    common = dict(trajectories=traj, speeds=speeds, start=world.start, goal=world.goal, title=title)
    if args.plot:
        # deferred: loads matplotlib (only when a figure is drawn)
        from ..viz import plot_paths

        view = {} if args.view is None else {"view": args.view}
        boxes = None
        if args.corridor and smooth_res is not None:
            boxes = smooth_res.extras.get("corridor")
        plot_paths(
            world.occupancy, paths, args.plot, layout="panels", boxes=boxes, **view, **common
        )
    if args.html:
        # deferred: loads plotly (only for --html)
        from ..viz.html import write_html

        write_html(world.occupancy, paths, args.html, **common)
