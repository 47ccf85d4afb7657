"""``tgaco``: the command line. Argument parsing and printing only; the work is in the API.

Bad input gives one line on stderr (``tgaco: error: ...``) and exit code 2, never a traceback.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

from .errors import InputError

__all__ = ["main", "build_parser"]


class CLIError(InputError):
    """A usage error: printed as one line, exit code 2."""


#: The exit status of every command (``--help`` and the README say the same).
EXIT_CODES = """exit status:
  0  success (a path was found)
  1  no path found (the result, with the reason, is still printed and written)
  2  bad input: one line on stderr that says what was wrong"""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage dump
        raise CLIError(message)


def _add_plan(sub) -> None:
    from .api import ALGORITHMS
    from .maps import DEFAULT_MAP
    from .world import CORNER_RULES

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
        help="override a parameter or config key (repeatable)",
    )
    p.add_argument(
        "--free-is-one",
        action="store_true",
        help="the map file uses the paper's convention 0 = obstacle, 1 = free",
    )
    p.add_argument(
        "--memory-budget",
        type=float,
        metavar="MB",
        help="refuse a plan that needs more memory than this many MiB (default: what is available)",
    )
    p.add_argument("--json", metavar="FILE", help="write the result as JSON")
    p.add_argument(
        "--plot",
        metavar="FILE",
        help="write a 3D picture of the map and the path (.png, .pdf or .svg)",
    )
    p.add_argument(
        "--smooth", action="store_true", help="also smooth the path into a flyable trajectory"
    )
    p.add_argument("--csv", metavar="FILE.csv", help="with --smooth: write the trajectory as CSV")
    p.set_defaults(func=_cmd_plan)


def _add_maps(sub) -> None:
    p = sub.add_parser(
        "maps",
        help="list the built-in maps or export one",
        description="List or export built-in maps.",
    )
    p.add_argument(
        "--export",
        nargs=2,
        metavar=("NAME", "FILE"),
        help="write built-in map NAME to FILE (.npy, .npz or .3dmap)",
    )
    p.set_defaults(func=_cmd_maps)


def _add_scen(sub) -> None:
    from .api import ALGORITHMS

    p = sub.add_parser(
        "scen",
        help="run the scenarios of a MovingAI .3dmap.3dscen file",
        description="Plan scenarios of a MovingAI scenario file (its map resolved beside it) "
        "and report success, validity, distance / optimal cost, f, turns and times.",
        epilog=EXIT_CODES.replace("(a path was found)", "(every scenario found a path)"),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("file", help="a .3dmap.3dscen file; the .3dmap it names must be beside it")
    p.add_argument(
        "--algorithm", default="tgaco", choices=ALGORITHMS, help="planner (default tgaco)"
    )
    pick = p.add_mutually_exclusive_group()
    pick.add_argument("--sample", type=int, metavar="N", help="a seeded sample of N scenarios")
    pick.add_argument("--index", metavar="I,J,...", help="these scenarios (0-based)")
    p.add_argument("--seed", type=int, default=0, help="seed of the sample and of the colonies")
    p.add_argument("--config", help="TOML file with [config], [params] and [problem] tables")
    p.add_argument(
        "--set", action="append", metavar="KEY=VALUE", help="override a key (repeatable)"
    )
    p.add_argument("--memory-budget", type=float, metavar="MB", help="memory of one batched call")
    p.add_argument("--json", metavar="FILE", help="write every scenario and the summary as JSON")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_scen, rule=None)


def _cmd_scen(args) -> int:
    from .provenance import environment, output_path, write_json_atomic
    from .result import jsonable
    from .scen import run_scenarios

    if args.json:
        output_path(args.json)
    index = None
    if args.index:
        try:
            index = [int(v) for v in args.index.split(",")]
        except ValueError:
            raise InputError(f"--index {args.index!r}: expected integers I,J,...") from None
    params, config, _ = _load_settings(args)
    rep = run_scenarios(
        args.file,
        algorithm=args.algorithm,
        sample=args.sample,
        seed=args.seed,
        index=index,
        params=params,
        config=config,
        progress=not args.no_progress,
        memory_budget_mb=args.memory_budget,
    )
    if len(rep.rows) <= 20:
        print(f"{'#':>5} {'optimal':>8} {'distance':>9} {'ratio':>6} {'f':>9} {'turns':>5}  valid")
        for r in rep.rows:
            print(
                f"{r['index']:>5} {r['optimal_cost']:>8.2f} {_fmt(r['distance'], 2):>9} "
                f"{_fmt(r['ratio'], 3):>6} {_fmt(r['objective'], 2):>9} {r['turns']:>5}  {r['valid']}"
            )
    sm = rep.summary
    print(
        f"{rep.algorithm} on {rep.map}: {sm['scenarios']} scenarios, success "
        f"{100 * sm['success_rate']:.0f}%, valid {100 * sm['valid_rate']:.0f}%, distance / optimal "
        f"mean {_fmt(sm['ratio_mean'])}, median {_fmt(sm['ratio_median'])}, worst "
        f"{_fmt(sm['ratio_worst'])}; run time median {sm['runtime_median_s']:.4f} s, compile "
        f"{sm['compile_s']:.2f} s, wall {sm['wall_s']:.2f} s"
    )
    if args.json:
        doc = {**rep.to_dict(), "seed": args.seed, "params": params, "config": config}
        write_json_atomic(args.json, jsonable({**doc, "environment": environment()}))
    return 0 if sm["success_rate"] == 1.0 else 1


def _add_sweep(sub) -> None:
    from .batch import DEFAULT_BUDGET_MB

    p = sub.add_parser(
        "sweep",
        help="run a batched parameter sweep from a TOML file",
        description="Run every (parameter set x seed) of a sweep file in one compiled, sharded call.",
    )
    p.add_argument("--config", required=True, help="sweep TOML file (e.g. configs/table1.toml)")
    p.add_argument(
        "--out",
        required=True,
        metavar="DIR",
        help="output folder (manifest, one JSON per chunk, summary)",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="continue an interrupted sweep in DIR, skipping finished chunks",
    )
    p.add_argument(
        "--budget-mb",
        type=float,
        default=DEFAULT_BUDGET_MB,
        help=f"memory budget of one chunk, MiB (default {DEFAULT_BUDGET_MB})",
    )
    p.add_argument(
        "--width",
        type=int,
        help="runs a device advances in lockstep (vmap width); 0 = all; default 1 on CPU, 0 on GPU",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_sweep)


def _add_tune(sub) -> None:
    from .batch import DEFAULT_BUDGET_MB

    p = sub.add_parser(
        "tune",
        help="tune the dynamic parameters for a map family (evolution strategies + optax)",
        description=(
            "Tune TGACO's dynamic parameters on generated training maps with evolution strategies "
            "and report tuned vs paper defaults vs the Table 1 grid's best on kept-apart maps."
        ),
    )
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
    p.set_defaults(func=_cmd_tune)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="tgaco",
        description="3D UAV path planning on voxel grids with TGACO (JAX).",
        epilog=EXIT_CODES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    from importlib import metadata

    try:
        version = metadata.version("tgaco-jax")
    except metadata.PackageNotFoundError:
        version = "unknown"
    parser.add_argument("--version", action="version", version=f"tgaco {version}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    _add_plan(sub)
    _add_maps(sub)
    _add_sweep(sub)
    _add_scen(sub)
    _add_tune(sub)
    return parser


def _fmt(v, digits=3) -> str:
    if isinstance(v, float):
        return "inf" if not math.isfinite(v) else f"{v:.{digits}f}"
    return str(v)


def _load_settings(args) -> tuple[dict, dict, str | None]:
    """(params dict, config dict, rule) from --config and --set, validated with file/flag names.

    A plan TOML file holds ``[params]`` (colony parameters and problem fields), ``[problem]``
    (problem fields), ``[config]`` and an optional top-level ``rule``.
    """
    from .grid import CORNER_RULES
    from .params import check_params, config_from_dict, load_toml, parse_overrides
    from .problem import make_problem
    from .schema import check_keys, choice, table

    params: dict = {}
    config: dict = {}
    rule = None
    if args.config:
        where = str(args.config)
        d = load_toml(args.config)
        check_keys(d, ("params", "problem", "config", "rule", "name", "description"), where)
        pt, prob, ct = (table(d, k, where) for k in ("params", "problem", "config"))
        check_params(pt, where=f"{where} [params]")
        make_problem(prob, where=f"{where} [problem]")
        params.update(pt)
        params.update(prob)
        config.update(ct)
        config_from_dict(config, where=f"{where} [config]")
        if "rule" in d:
            rule = choice(d["rule"], CORNER_RULES, where, "rule")
    p2, c2 = parse_overrides(args.set)
    params.update(p2)
    config.update(c2)
    return params, config, getattr(args, "rule", None) or rule


def _plan_rows(res, md, world, cfg, prob, args, smooth_res) -> list[tuple[str, object]]:
    """The table ``tgaco plan`` prints."""
    from .metrics import path_metrics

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
            ("distance", _fmt(m.distance)),
            ("total angle (deg)", _fmt(m.total_angle_deg, 1)),
            ("attitude changes", m.turns),
            (f"objective (l1={prob.lambda1:g}, l2={prob.lambda2:g})", _fmt(m.objective)),
        ]
    rows += [("runtime (s)", _fmt(res.runtime_s, 4)), ("compile (s)", _fmt(res.compile_s, 2))]
    times = res.extras.get("times")
    if times:
        rows.append(("times (s)", ", ".join(f"{k[:-2]} {v:.3g}" for k, v in times.items())))
    if cfg is not None:
        rows.insert(4, ("seed", args.seed))
        rows.append(("ants x iterations", f"{cfg.n_ants} x {cfg.n_iters}"))
    rows.append(("message", res.message))
    if smooth_res is not None:
        b, a = smooth_res.before, smooth_res.after
        rows += [
            ("smoothed", f"{smooth_res.smoothed} (collision-free: {smooth_res.collision_free})"),
            ("length before/after", f"{_fmt(b['length'])} / {_fmt(a['length'])}"),
            (
                "max curvature before/after",
                f"{_fmt(b['max_curvature'])} / {_fmt(a['max_curvature'])}",
            ),
            (
                "total turning (deg) before/after",
                f"{_fmt(b['total_turning_deg'], 1)} / {_fmt(a['total_turning_deg'], 1)}",
            ),
            ("smoothing", smooth_res.message),
        ]
    return rows


def _plan_json(res, md, world, cfg, prob, colony_values, args, smooth_res) -> dict:
    """The document ``tgaco plan --json`` writes."""
    from .provenance import environment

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
        "params": colony_values if cfg is not None else None,
        "config": cfg.__dict__ if cfg is not None else None,
        "environment": environment(),
    }
    if smooth_res is not None:
        out["smoothing"] = smooth_res.to_dict()
    return out


def _cmd_plan(args) -> int:
    from .api import plan, prepare_world
    from .params import ALGORITHM_PRESETS, COLONY_DEFAULTS, resolve, split_params
    from .provenance import write_json_atomic
    from .result import jsonable

    _check_outputs(args)
    params, config, rule = _load_settings(args)
    colony = args.algorithm in ALGORITHM_PRESETS
    cfg, _, prob = resolve(args.algorithm if colony else "tgaco", params, config)
    from .api import resolve_map
    from .maps import load_map

    t0 = time.perf_counter()
    md = load_map(args.map, free_is_one=True) if args.free_is_one else resolve_map(args.map)
    t1 = time.perf_counter()
    md, world = prepare_world(md, args.start, args.goal, rule)
    t2 = time.perf_counter()
    # prepared once: plan() reuses its legal-move mask
    res = plan(
        world,
        algorithm=args.algorithm,
        params=params,
        config=cfg,
        seed=args.seed,
        memory_budget_mb=args.memory_budget,
    )
    res.extras["map"] = md.name
    res.extras["times"].update(load_s=t1 - t0, prepare_s=t2 - t1)
    smooth_res = None
    if args.smooth:
        if not res.success:
            print("tgaco: note: no path, nothing to smooth", file=sys.stderr)
        else:
            from .smooth import smooth, write_trajectory_csv

            smooth_res = smooth(res.path, world.occupancy, rule=world.rule)
            if args.csv:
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
    if args.plot:
        _plan_plot(res, md, world, smooth_res, args.plot)
    return 0 if res.success else 1


def _check_outputs(args) -> None:
    """Every output path and picture format of ``tgaco plan``, checked before any work."""
    from .provenance import output_path

    if args.csv and not args.smooth:
        raise InputError("--csv needs --smooth")
    seen: dict = {}
    for flag, file in (("--json", args.json), ("--csv", args.csv), ("--plot", args.plot)):
        if file is not None:
            try:
                target = output_path(file)
            except InputError as e:
                raise InputError(f"{flag} {e}") from None
            if target in seen:
                raise InputError(f"{flag} and {seen[target]} name the same file {file}")
            seen[target] = flag
    if args.plot:
        from .viz import picture_format

        picture_format(args.plot)


def _plan_plot(res, md, world, smooth_res, file) -> None:
    from .viz import plot_paths

    paths = {res.algorithm: res.path} if res.success else {}
    traj = {"smoothed": smooth_res.trajectory} if smooth_res is not None else None
    title = f"{res.algorithm} on {md.name}" + ("" if res.success else " (no path)")
    plot_paths(
        world.occupancy,
        paths,
        file,
        trajectories=traj,
        start=world.start,
        goal=world.goal,
        title=title,
    )


def _cmd_maps(args) -> int:
    from .maps import builtin_map, list_maps, save_map

    if args.export:
        name, file = args.export
        md = builtin_map(name)
        save_map(file, md.occupancy, md.start, md.goal)
        print(f"wrote {name} {md.occupancy.shape} to {file}")
        return 0
    rows = list_maps()
    print(f"{'name':<11} {'shape':<15} {'blocked':>7}  description")
    for name, shape, fill, desc in rows:
        print(f"{name:<11} {'x'.join(map(str, shape)):<15} {100 * fill:6.1f}%  {desc}")
    return 0


def _cmd_sweep(args) -> int:
    from .batch import load_sweep_config, summary_markdown, sweep
    from .provenance import write_text_atomic

    spec = load_sweep_config(args.config)
    if args.budget_mb <= 0:
        raise InputError(f"--budget-mb must be positive, got {args.budget_mb:g}")
    res = sweep(
        spec.map,
        params_batch=spec,
        budget_mb=args.budget_mb,
        width=args.width,
        out_dir=args.out,
        resume=args.resume,
        progress=not args.no_progress,
    )
    table = summary_markdown(res)
    head = (
        f"# sweep {spec.name}\n\n{spec.meta.get('description', '')}\n\n"
        f"map {spec.map}, {spec.algorithm}, {spec.config.n_ants} ants x {spec.config.n_iters} iterations, "
        f"{len(spec.param_sets)} parameter sets x {len(spec.seeds)} seeds = {spec.n_runs} runs; "
        f"{res.n_chunks} chunk(s) of {res.chunk_size} on {res.n_devices} device(s); "
        f"compile {res.compile_s:.2f} s, run {res.runtime_s:.2f} s\n\n"
    )
    write_text_atomic(Path(args.out) / "summary.md", head + table)
    print(head + table, end="")
    return 0


def _cmd_tune(args) -> int:
    from .tune import report_markdown, tune

    if args.resume and not args.out:
        raise InputError("--resume needs --out DIR, the folder of the interrupted tune")
    if not args.budget_mb > 0:
        raise InputError(f"--budget-mb must be positive, got {args.budget_mb:g}")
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


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Warnings of the package (a stored run that is recomputed, ...) as one line each."""
    print(f"tgaco: warning: {message}", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``tgaco`` console script."""
    import warnings

    with warnings.catch_warnings():
        warnings.showwarning = _show_warning
        return _main(argv)


#: Options whose value may start with a minus (a cell such as ``-1,0,0``): argparse would
#: read it as an option, so ``--start -1,0,0`` is joined to ``--start=-1,0,0`` first.
_CELL_OPTIONS = ("--start", "--goal")


def _join_negative_values(argv: list[str]) -> list[str]:
    out: list[str] = []
    i = 0
    while i < len(argv):
        a = argv[i]
        nxt = argv[i + 1] if i + 1 < len(argv) else None
        if a in _CELL_OPTIONS and nxt is not None and nxt[:1] == "-" and nxt[1:2].isdigit():
            out.append(f"{a}={nxt}")
            i += 2
            continue
        out.append(a)
        i += 1
    return out


def _main(argv: list[str] | None) -> int:
    parser = build_parser()
    argv = _join_negative_values(list(sys.argv[1:] if argv is None else argv))
    try:
        args = parser.parse_args(argv)
        if args.command is None:
            parser.print_help()
            return 2
        return int(args.func(args) or 0)
    except (InputError, OSError) as e:  # the user's input or file system; anything else is a bug
        msg = str(e).splitlines()[0] if str(e) else type(e).__name__
        print(f"tgaco: error: {msg}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("tgaco: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
