"""Hostile and careless input: every case gives the documented behaviour (a table each).

* the command line: input, expected exit code, words the one stderr line must hold;
* outputs: never destroy what is at a path (devices, FIFOs, folders, symlinks), honour the
  umask, pick the picture format from the ending, strict JSON;
* resume: a stored run is re-checked, never trusted; a broken chunk is reported and redone;
* the API: misuse is a ``ValueError``/``TypeError`` in the user's terms.
"""

from __future__ import annotations

import json
import math
import os
import warnings
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import tgaco_jax as tj
from tgaco_jax.batch import sweep
from tgaco_jax.batch.store import StoreWarning
from tgaco_jax.cli import main

FAST = ["--set", "n_ants=4", "--set", "n_iters=2"]
OCC = np.zeros((5, 5, 5), bool)
SMALL = {"n_ants": 4, "n_iters": 2}


def run(args, capsys):
    rc = main(args)
    out, err = capsys.readouterr()
    return rc, out, err


# --------------------------------------------------------------------------- the command line

TOML = {
    "params_not_table": "params = 5\n",
    "config_not_table": "config = [1, 2]\n",
    "early_list": "[config]\nearly_fraction = [1]\n",
    "alpha_bool": "[params]\nalpha = true\n",
    "alpha_string": '[params]\nalpha = "2"\n',
    "bad_rule": 'rule = "diagonal"\n',
    "rule_in_config": '[config]\nrule = "none"\n',
    "turn_out_of_range": "[problem]\nmax_turn_deg = 200\n",
    "unknown_table": "[solver]\nx = 1\n",
    "n_ants_float": "[config]\nn_ants = 2.5\n",
}

CLI_CASES = [
    # (name, args (TOML: the file of TOML[name]), exit code, words in the stderr line)
    ("params_not_table", ["--config", "TOML"], 2, ["[params] must be a table"]),
    ("config_not_table", ["--config", "TOML"], 2, ["[config] must be a table"]),
    ("early_list", ["--config", "TOML"], 2, ["early_fraction must be a number", "[1]"]),
    ("alpha_bool", ["--config", "TOML"], 2, ["'alpha' must be a number", "True"]),
    ("alpha_string", ["--config", "TOML"], 2, ["'alpha' must be a number", "'2'"]),
    ("bad_rule", ["--config", "TOML"], 2, ["rule 'diagonal' is not allowed", "strict"]),
    ("rule_in_config", ["--config", "TOML"], 2, ["the corner rule belongs to the map"]),
    ("turn_out_of_range", ["--config", "TOML"], 2, ["max_turn_deg = 200", "[0, 180]"]),
    ("unknown_table", ["--config", "TOML"], 2, ["unknown key 'solver'"]),
    ("n_ants_float", ["--config", "TOML"], 2, ["n_ants must be a positive integer", "2.5"]),
    ("not_utf8", ["--config", "NOT_UTF8"], 2, ["not UTF-8"]),
    ("q_overflow", ["--set", "q=1e39"], 2, ["'q=1e39'", "becomes inf", "(0, inf)"]),
    ("tau0_underflow", ["--set", "tau0=1e-50"], 2, ["'tau0=1e-50'", "becomes 0"]),
    ("set_bool", ["--set", "alpha=true"], 2, ["alpha must be a number"]),
    ("set_unknown", ["--set", "gamma=1"], 2, ["unknown key 'gamma'"]),
    ("set_int_type", ["--set", "n_ants=many"], 2, ["n_ants must be of type int"]),
    ("negative_start", ["--start", "-1,0,0"], 2, ["start (-1, 0, 0) is outside the map"]),
    ("bad_goal", ["--goal", "1,2"], 2, ["expected three integers"]),
    ("plot_jpg", ["--plot", "OUT/p.jpg"], 2, ["unknown picture format '.jpg'", ".png, .pdf, .svg"]),
    ("plot_no_ext", ["--plot", "OUT/p"], 2, ["unknown picture format '(none)'"]),
    ("json_device", ["--json", "/dev/null"], 2, ["/dev/null", "not a regular file"]),
    ("json_folder", ["--json", "OUT"], 2, ["is a folder"]),
    ("csv_without_smooth", ["--csv", "OUT/t.csv"], 2, ["--csv needs --smooth"]),
    ("memory_budget", ["--memory-budget", "0.01"], 2, ["needs about", "memory budget"]),
    ("too_many_ants", ["--set", "n_ants=1000000000"], 2, ["needs about", "at most n_ants ="]),
    ("steps_too_big", ["--set", "max_steps=100000000"], 2, ["needs about", "max_steps"]),
    ("iters_too_many", ["--set", "n_iters=1000000000"], 2, ["needs about", "at most n_iters"]),
    ("huge_3dmap", ["--map", "HUGE", "--algorithm", "astar"], 2, ["1290x1290x1290", "needs about"]),
    ("no_path", ["--algorithm", "astar", "--set", "max_turn_deg=10"], 1, []),
    ("seed_negative", ["--seed", "-3"], 2, ["seed must be in [0, 2**32)"]),
    (
        "steps_huge_few_ants",
        ["--set", "max_steps=100000000", "--set", "n_ants=4"],
        2,
        ["needs about", "memory available"],
    ),
    ("json_empty", ["--json", ""], 2, ["output file name is empty"]),
    ("json_proc", ["--json", "/proc/x.json"], 2, ["/proc/x.json: cannot write there"]),
    (
        "same_file_twice",
        ["--json", "OUT/a.json", "--plot", "OUT/a.json"],
        2,
        ["name the same file"],
    ),
    ("float_map", ["--map", "FLOATMAP"], 2, ["found 0.5 at"]),
]


@pytest.mark.parametrize("name, args, code, words", CLI_CASES, ids=[c[0] for c in CLI_CASES])
def test_cli_table(name, args, code, words, tmp_path, capsys):
    """Each case: the documented exit code and one stderr line (no traceback) with the words."""
    subst = {"OUT": str(tmp_path)}
    if "TOML" in args:
        (tmp_path / "c.toml").write_text(TOML[name])
        subst["TOML"] = str(tmp_path / "c.toml")
    if "NOT_UTF8" in args:
        (tmp_path / "bad.toml").write_bytes(b"\xff\xfe[params]\n")
        subst["NOT_UTF8"] = str(tmp_path / "bad.toml")
    if "FLOATMAP" in args:
        np.save(tmp_path / "half.npy", np.full((4, 4, 4), 0.5))
        subst["FLOATMAP"] = str(tmp_path / "half.npy")
    if "HUGE" in args:
        (tmp_path / "huge.3dmap").write_text("voxel 1290 1290 1290\n1 1 1\n")
        subst["HUGE"] = str(tmp_path / "huge.3dmap")
    args = [
        a.replace("OUT", subst["OUT"]) if a.startswith("OUT") else subst.get(a, a) for a in args
    ]
    extra = FAST if not any(a.startswith(("n_", "max_steps")) for a in args) else []
    rc, out, err = run(["plan", *args, *extra], capsys)
    assert rc == code, err
    if code == 2:
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("tgaco: error: "), err
        for w in words:
            assert w in lines[0], (w, lines[0])
        assert "Traceback" not in err and "np.float64" not in err and "Warning" not in err


def test_no_path_exits_1_and_still_writes_the_result(tmp_path, capsys):
    """A plan that finds no path exits 1 with the reason, and its JSON is written (strict)."""
    f = tmp_path / "r.json"
    args = ["plan", "--algorithm", "astar", "--set", "max_turn_deg=10", "--json", str(f)]
    rc, out, err = run(args, capsys)
    assert rc == 1 and "breaks a limit" in out
    d = json.loads(f.read_text(), parse_constant=_no_constant)
    assert d["success"] is False and d["distance"] == "inf" and d["objective"] == "inf"


def test_help_documents_the_exit_codes(capsys):
    """tgaco --help and tgaco plan --help name the exit codes 0, 1 and 2."""
    for args in (["--help"], ["plan", "--help"]):
        with pytest.raises(SystemExit):
            main(args)
        out = capsys.readouterr().out
        assert "exit status" in out and "1  no path found" in out and "2  bad input" in out


# --------------------------------------------------------------------------- outputs


def _no_constant(name):
    raise AssertionError(f"not strict JSON: {name}")


def test_json_writes_through_a_symlink_and_keeps_it(tmp_path, capsys):
    """--json link.json writes the file the link points to; the link stays a link."""
    target = tmp_path / "real.json"
    link = tmp_path / "link.json"
    link.symlink_to(target)
    rc, _, err = run(["plan", "--algorithm", "astar", "--json", str(link)], capsys)
    assert rc == 0, err
    assert link.is_symlink() and json.loads(target.read_text())["success"] is True


def test_a_fifo_is_refused_before_any_work(tmp_path, capsys):
    """--json FIFO: one line, exit 2, and the FIFO is still a FIFO."""
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    rc, _, err = run(["plan", "--algorithm", "astar", "--json", str(fifo)], capsys)
    assert rc == 2 and "not a regular file" in err
    assert not fifo.is_file() and fifo.exists()


def test_outputs_honour_the_umask(tmp_path, capsys):
    """A new output file gets 0666 & ~umask (colleagues can read results), not 0600."""
    old = os.umask(0o022)
    try:
        f = tmp_path / "r.json"
        assert run(["plan", "--algorithm", "astar", "--json", str(f)], capsys)[0] == 0
    finally:
        os.umask(old)
    assert f.stat().st_mode & 0o777 == 0o644


@pytest.mark.parametrize(
    "suffix, magic", [(".png", b"\x89PNG"), (".pdf", b"%PDF"), (".svg", b"<?xml")]
)
def test_plot_format_follows_the_file_ending(tmp_path, capsys, suffix, magic):
    """--plot p.pdf writes a PDF, p.svg an SVG, p.png a PNG (not PNG bytes under every name)."""
    f = tmp_path / f"p{suffix}"
    assert run(["plan", "--algorithm", "astar", "--plot", str(f)], capsys)[0] == 0
    assert f.read_bytes()[: len(magic)] == magic


def test_every_written_json_is_strict(tmp_path):
    """The sweep manifest and chunk files hold no NaN/Infinity: infinity is the string 'inf'."""
    out = tmp_path / "sw"
    sweep(OCC, (0, 0, 0), (4, 4, 4), [{"alpha": 1.0}], [0], SMALL, out_dir=out, progress=False)
    for f in out.glob("*.json"):
        d = json.loads(f.read_text(), parse_constant=_no_constant)
        assert d
    man = json.loads((out / "manifest.json").read_text())
    assert man["param_sets"][0]["tau_max"] == "inf" and man["param_sets"][0]["l_max"] == "inf"


def test_a_result_round_trips_through_its_json(tmp_path, capsys):
    """load_result(plan --json file) equals the result: path, figures, history."""
    f = tmp_path / "r.json"
    assert run(["plan", "--json", str(f), *FAST], capsys)[0] == 0
    r = tj.load_result(f)
    d = json.loads(f.read_text())
    assert r.success and r.path.tolist() == d["path"] and r.objective == d["objective"]
    assert len(r.history["best_objective"]) == 2
    no_path = tj.plan(OCC, (0, 0, 0), (0, 0, 4), algorithm="astar", params={"max_pitch_deg": 0.0})
    failed = tj.PlanResult.from_dict(no_path.to_dict())
    assert failed.distance == math.inf and not failed.success


# --------------------------------------------------------------------------- resume


def _first_sweep(out, resume: bool = False):
    """Two sets x two seeds on the open 5³ map, stored in ``out``."""
    sets = [{"alpha": 1.0}, {"rho": 0.5}]
    return sweep(
        OCC, (0, 0, 0), (4, 4, 4), sets, [0, 1], SMALL, out_dir=out, resume=resume, progress=False
    )


def _resume(out):
    """Resume the sweep of :func:`_first_sweep` in ``out``: ``(result, warnings caught)``."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        return _first_sweep(out, resume=True), caught


BROKEN = {
    "edited_path": lambda d: _edit(d, path=[[0, 0, 0], [4, 4, 4]], objective=1.0),
    "edited_objective": lambda d: _edit(d, objective=1.0),
    "empty_object": lambda d: {},
    "a_list": lambda d: [],
    "truncated": None,  # the file is cut in the middle
    "wrong_lo": lambda d: {**d, "lo": d["lo"] + 1},
}


def _edit(doc, **changes):
    doc["runs"][0].update(changes)
    return doc


@pytest.mark.parametrize("how", list(BROKEN))
def test_resume_never_trusts_a_stored_run(tmp_path, how):
    """A tampered, malformed or truncated chunk is reported by file name and recomputed; the
    resumed sweep equals the uninterrupted one, and the bad file is moved aside."""
    out = tmp_path / "sw"
    first = _first_sweep(out)
    chunk = sorted(out.glob("runs_*.json"))[0]
    if BROKEN[how] is None:
        chunk.write_text(chunk.read_text()[: len(chunk.read_text()) // 2])
    else:
        chunk.write_text(json.dumps(BROKEN[how](json.loads(chunk.read_text()))))
    again, caught = _resume(out)
    msgs = [str(w.message) for w in caught if issubclass(w.category, StoreWarning)]
    assert len(msgs) == 1 and chunk.name in msgs[0] and "computed again" in msgs[0]
    for a, b in zip(first.results, again.results, strict=True):
        np.testing.assert_array_equal(a.path, b.path)
        assert a.objective == b.objective
    assert (chunk.parent / (chunk.name + ".rejected")).exists()


def test_cli_resume_reports_a_broken_chunk_as_one_warning_line(tmp_path, capsys):
    """tgaco sweep --resume over a truncated chunk: 'tgaco: warning: FILE: ...' and exit 0."""
    cfg = tmp_path / "s.toml"
    cfg.write_text(
        'map = "paper-20"\nseeds = 2\n[config]\nn_ants = 4\nn_iters = 2\n'
        "[axes]\nalpha = [1.0, 2.0]\n"
    )
    out = tmp_path / "out"
    assert run(["sweep", "--config", str(cfg), "--out", str(out), "--no-progress"], capsys)[0] == 0
    chunk = sorted(out.glob("runs_*.json"))[0]
    chunk.write_text("{")
    rc, _, err = run(
        ["sweep", "--config", str(cfg), "--out", str(out), "--resume", "--no-progress"], capsys
    )
    assert rc == 0 and err.count("tgaco: warning: ") == 1 and chunk.name in err


def test_fingerprint_names_the_package_version(tmp_path, monkeypatch):
    """A store written by another package version is another sweep: never mixed into a resume."""
    import tgaco_jax.batch.spec as spec_mod

    out = tmp_path / "sw"
    _first_sweep(out)
    monkeypatch.setattr(spec_mod, "_package_version", lambda: "9.9.9")
    with pytest.raises(ValueError, match="holds a different sweep"):
        sweep(
            OCC,
            (0, 0, 0),
            (4, 4, 4),
            [{"alpha": 1.0}, {"rho": 0.5}],
            [0, 1],
            SMALL,
            out_dir=out,
            resume=True,
            progress=False,
        )


# --------------------------------------------------------------------------- the API

API_CASES = [
    # (name, call, exception type, words)
    ("alpha_string", lambda: tj.plan(OCC, params={"alpha": "2"}), TypeError, "must be a number"),
    ("alpha_bool", lambda: tj.plan(OCC, params={"alpha": True}), TypeError, "must be a number"),
    ("params_list", lambda: tj.plan(OCC, params=[1, 2]), TypeError, "params must be a dict"),
    ("config_string", lambda: tj.plan(OCC, config="strict"), TypeError, "config must be a Config"),
    ("start_inf", lambda: tj.plan(OCC, (math.inf, 0, 0), (4, 4, 4)), ValueError, "integers"),
    (
        "batched_params",
        lambda: tj.plan(OCC, params=tj.make_colony_params(alpha=[1.0, 2.0])),
        ValueError,
        "one number for plan()",
    ),
    (
        "sweep_dict",
        lambda: sweep(OCC, params_batch={"alpha": 1.0}),
        TypeError,
        "list of parameter dicts",
    ),
    (
        "sweep_width_float",
        lambda: sweep(OCC, params_batch=[{}], width=2.5, progress=False),
        TypeError,
        "width must be an integer",
    ),
    ("seed_and_key", lambda: tj.plan(OCC, seed=1, key=jax.random.key(1)), ValueError, "not both"),
    (
        "key_batch",
        lambda: tj.plan(OCC, key=jax.random.split(jax.random.key(1), 2)),
        ValueError,
        "one key",
    ),
    (
        "problem_bool",
        lambda: tj.plan(OCC, problem={"lambda1": True}),
        TypeError,
        "must be a number",
    ),
    ("unknown_algorithm", lambda: tj.plan(OCC, algorithm="dijkstra"), ValueError, "allowed: tgaco"),
    (
        "world_other_rule",
        lambda: tj.plan(
            tj.make_world(OCC, (0, 0, 0), (4, 4, 4), "sides"), rule="none", algorithm="astar"
        ),
        ValueError,
        "owns its rule",
    ),
    ("problem_f32_overflow", lambda: tj.Problem(lambda1=1e39), ValueError, "becomes inf"),
    (
        "check_path_problem_dict",
        lambda: tj.check_path([[0, 0, 0], [1, 1, 1]], OCC, problem={"max_turn_deg": 400}),
        ValueError,
        "max_turn_deg = 400",
    ),
    (
        "check_path_negative_limit",
        lambda: tj.check_path([[0, 0, 0]], OCC, max_turn_deg=-5),
        ValueError,
        "max_turn_deg = -5",
    ),
    (
        "smooth_iterations",
        lambda: tj.smooth([[0, 0, 0], [1, 0, 0], [2, 0, 0]], OCC, iterations=10**12),
        ValueError,
        "iterations must be",
    ),
    (
        "sweep_seed_count",
        lambda: sweep(OCC, params_batch=[{}], seeds=10**12),
        ValueError,
        "seeds must be a count",
    ),
]


@pytest.mark.parametrize("name, call, exc, words", API_CASES, ids=[c[0] for c in API_CASES])
def test_api_table(name, call, exc, words):
    """API misuse: a ValueError/TypeError in the user's terms (no internals, no NumPy reprs)."""
    with pytest.raises(exc, match=None) as e:
        call()
    assert words in str(e.value), str(e.value)
    assert "np.float" not in str(e.value)


def test_seeds_and_keys_of_every_integer_kind_give_the_same_path():
    """seed=3, seed=np.int64(3), seed=jnp.int32(3) and key=jax.random.key(3) plan the same."""
    kw = dict(config=SMALL)
    want = tj.plan("paper-20", seed=3, **kw).path
    for other in (dict(seed=np.int64(3)), dict(seed=jnp.int32(3)), dict(key=jax.random.key(3))):
        np.testing.assert_array_equal(tj.plan("paper-20", **other, **kw).path, want)
    raw = jax.random.key_data(jax.random.key(3))
    np.testing.assert_array_equal(tj.plan("paper-20", key=raw, **kw).path, want)


def test_memory_refusal_comes_before_any_compile():
    """A plan over the budget is refused at once (no trace, no compile), saying what fits."""
    with pytest.raises(ValueError, match=r"at most n_ants = \d+ fits") as e:
        tj.plan("paper-20", config={"n_ants": 10_000_000}, memory_budget_mb=64)
    assert "more than the memory budget (64.0 MiB)" in str(e.value)


def test_output_path_refuses_what_is_not_a_regular_file(tmp_path):
    """provenance.output_path: a folder or device is an InputError; a new file is fine."""
    from tgaco_jax.provenance import output_path

    with pytest.raises(ValueError, match="is a folder"):
        output_path(tmp_path)
    with pytest.raises(ValueError, match="not a regular file"):
        output_path("/dev/null")
    assert output_path(tmp_path / "new.json") == Path(os.path.realpath(tmp_path)) / "new.json"


SWEEP_FILES = [
    ("axes_list", "axes = [1, 2]\n", "axes must be a table"),
    ("axis_scalar", "[axes]\nalpha = 2\n", "axis 'alpha' must be a list"),
    ("cases_ints", 'mode = "cases"\ncases = [1, 2]\n', "entry 0 must be a table"),
    ("cases_lists", "cases = [[1, 2]]\n", "entry 0 must be a table"),
    (
        "grid_huge",
        'mode = "grid"\n[axes]\n'
        + "".join(
            f"{k} = [{', '.join(['1.0'] * 10)}]\n"
            for k in ("alpha", "beta", "rho", "q", "tau0", "mu1", "mu2", "straightness")
        ),
        "at most 1e+07",
    ),
    ("seeds_huge", "seeds = 100000000000\n[axes]\nalpha = [1.0]\n", "seeds must be a count"),
    (
        "grid_and_cases",
        'mode = "grid"\n[axes]\nalpha = [1.0]\n[[cases]]\nalpha = 2.0\n',
        "not both",
    ),
]


@pytest.mark.parametrize("name, body, words", SWEEP_FILES, ids=[c[0] for c in SWEEP_FILES])
def test_bad_sweep_files_are_one_line(tmp_path, capsys, name, body, words):
    """Each bad sweep file: exit 2 and one line (no traceback, no hang), before any run."""
    f = tmp_path / "s.toml"
    f.write_text('map = "paper-20"\n' + body)
    rc, _, err = run(["sweep", "--config", str(f), "--out", str(tmp_path / "o")], capsys)
    assert rc == 2 and err.count("\n") == 1 and words in err, err


def test_a_run_copied_to_another_slot_is_not_trusted(tmp_path):
    """A stored run moved to another (set, seed) with its labels rewritten fails its digest:
    reported and recomputed, and the resumed sweep equals the uninterrupted one."""
    out = tmp_path / "sw"
    first = _first_sweep(out)
    chunks = sorted(out.glob("runs_*.json"))
    a, b = (json.loads(c.read_text()) for c in chunks[:2])
    moved = dict(b["runs"][0], set=a["runs"][0]["set"], seed=a["runs"][0]["seed"])
    a["runs"][0] = moved
    chunks[0].write_text(json.dumps(a))
    again, caught = _resume(out)
    assert any("digest" in str(w.message) for w in caught)
    for x, y in zip(first.results, again.results, strict=True):
        np.testing.assert_array_equal(x.path, y.path)


def test_load_result_refuses_nan_and_folders(tmp_path):
    """load_result: NaN is not strict JSON; a folder is not a result file (ValueError each)."""
    f = tmp_path / "r.json"
    f.write_text('{"algorithm": "astar", "success": true, "path": [], "distance": NaN}')
    with pytest.raises(ValueError, match="not strict JSON"):
        tj.load_result(f)
    with pytest.raises(ValueError, match="is a folder"):
        tj.load_result(tmp_path)
