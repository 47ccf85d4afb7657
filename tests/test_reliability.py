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
from hypothesis import given
from hypothesis import strategies as st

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
    ("problem_f32_overflow", lambda: tj.Problem(l_max=1e39), ValueError, "becomes inf"),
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


# --------------------------------------------------------------------------- hostile input II
# Each case: a file (or nothing) made in tmp_path, the command line, and the words the one
# ``tgaco: error:`` line must hold. Every case returns within seconds: none of them may hang
# (an unbounded inflate, a write into a FIFO), print a traceback or run on a silently
# different input.


def _npy_header(shape, descr="|b1") -> bytes:
    """A .npy header declaring ``shape`` with no data behind it."""
    import struct

    hdr = f"{{'descr': '{descr}', 'fortran_order': False, 'shape': {tuple(shape)}, }}"
    hdr += " " * (118 - len(hdr)) + "\n"
    return b"\x93NUMPY\x01\x00" + struct.pack("<H", len(hdr)) + hdr.encode()


def _npy_bytes(a) -> bytes:
    import io

    buf = io.BytesIO()
    np.save(buf, a)
    return buf.getvalue()


def _dup_npz(p):
    """An .npz holding the member occupancy.npy twice (two different maps)."""
    import zipfile

    o = np.zeros((5, 5, 5), bool)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # zipfile warns of the duplicate name
        with zipfile.ZipFile(p, "w") as z:
            z.writestr("occupancy.npy", _npy_bytes(o))
            o[2, 2, 2] = True
            z.writestr("occupancy.npy", _npy_bytes(o))


def _write_huge(tmp_path, name):
    import zipfile

    head = _npy_header((3000, 3000, 3000))
    if name == "huge.npy":
        (tmp_path / name).write_bytes(head)
    elif name == "sparse.npy":
        with open(tmp_path / name, "wb") as f:  # a 27 GB file of holes: nothing on disk
            f.write(head)
            f.truncate(27 * 10**9 + len(head))
    else:
        with zipfile.ZipFile(tmp_path / name, "w") as z:
            z.writestr("occupancy.npy", head)


SCEN_HEAD = "version 1\nsmall.3dmap\n"
FILES = {
    "small.npy": lambda p: np.save(p, np.zeros((6, 6, 4), bool)),
    "small.3dmap": "voxel 6 6 4\n2 2 2\n",
    "bigint.3dmap": "voxel " + "9" * 5000 + " 4 4\n",
    "bigvox.3dmap": "voxel 4 4 4\n" + "1" * 5000 + " 1 1\n",
    "ff.3dmap": "voxel 6 6 4\n1 1 1\x0c2 2 2\n3 3 3\n",
    "gs.3dmap": "voxel 6 6 4\n1 1\x1d1\n",
    "big.3dmap.3dscen": SCEN_HEAD + "1" * 5000 + " 0 0 1 1 1 1.0 1.0\n",
    "bigcost.3dmap.3dscen": SCEN_HEAD + "0 0 0 5 5 3 " + "9" * 400 + " 1.0\n",
    "small.3dmap.3dscen": SCEN_HEAD + "0 0 0 5 5 3 8.0 1.0\n1 1 1 4 4 3 5.0 1.0\n",
    "same.3dmap.3dscen": SCEN_HEAD + "0 0 0 5 5 3 8.0 1.0\n1 1 1 1 1 1 0.0 1.0\n",
    "blocked.3dmap.3dscen": SCEN_HEAD + "2 2 2 5 5 3 8.0 1.0\n",
    "neg.3dmap.3dscen": SCEN_HEAD + "0 0 0 5 5 3 -8.0 1.0\n",
    "deep.toml": "[params]\nalpha = " + "[" * 100_000 + "]" * 100_000 + "\n",
    "both.toml": "[params]\nlambda1 = 0.5\n[problem]\nlambda1 = 0.9\n",
    "array.toml": "[params]\nalpha = [" + ",".join(["1"] * 10_000) + "]\n",
    "nlname.npz": lambda p: np.savez(p, occupancy=np.zeros((5, 5, 5), bool), name="a\nb"),
    "bytesname.npz": lambda p: np.savez(p, occupancy=np.zeros((5, 5, 5), bool), name=b"\xff"),
    "arrname.npz": lambda p: np.savez(
        p, occupancy=np.zeros((5, 5, 5), bool), name=np.array(["a", "b"])
    ),
    "fifo": lambda p: os.mkfifo(p),
    "fifo.3dmap.3dscen": lambda p: os.mkfifo(p),
    "inf_shape.npz": lambda p: np.savez(
        p, occupancy_bits=np.packbits(np.zeros(125, bool)), shape=np.array([np.inf, 5, 5])
    ),
    "frac_shape.npz": lambda p: np.savez(
        p, occupancy_bits=np.packbits(np.zeros(125, bool)), shape=np.array([5.7, 5, 5])
    ),
    "object_start.npz": lambda p: np.savez(
        p, occupancy=np.zeros((5, 5, 5), bool), start=np.array([0, 0, 0], object), allow_pickle=True
    ),
    "trailing.npy": lambda p: p.write_bytes(_npy_bytes(np.zeros((5, 5, 5), bool)) + b"junk"),
    "dup.npz": lambda p: _dup_npz(p),
    "v.npy": lambda p: np.save(p, np.zeros((5, 5, 5), bool)),
    "keep.npy": lambda p: np.save(p, np.zeros((5, 5, 5), bool)),
    "zero.3dmap.3dscen": SCEN_HEAD + "0 0 0 5 5 3 0 1.0\n",
    "base_list.toml": 'map = "paper-20"\nseeds = 1\n[base]\nalpha = [1, 2]\n[axes]\nbeta = [1]\n',
    "seeds_repeat.toml": 'map = "paper-20"\nseeds = [1, 1]\n[axes]\nalpha = [1]\n',
    "many_runs.toml": 'map = "paper-20"\nmode = "grid"\nseeds = 10000000\n[axes]\nrho = ['
    + ", ".join(str(0.001 + 0.001 * i) for i in range(40))
    + "]\nmu1 = [0.01, 0.02]\n",
    "sweep_map_int.toml": "map = 5\n[axes]\nalpha = [1]\n",
    "turn_a_hair_over.toml": "[problem]\nmax_turn_deg = 180.0000001\n",
    "sweep.toml": 'map = "paper-20"\nseeds = 1\n[config]\nn_ants = 2\nn_iters = 1\n[axes]\nalpha = [1]\n',
    "occupied/runs.csv": "precious\n",
    "loop.json": lambda p: os.symlink(p.name, p),
    "loop.npz": lambda p: os.symlink(p.name, p),
}
for _huge in ("huge.npy", "sparse.npy", "huge.npz"):
    FILES[_huge] = _huge

ASTAR = ["--algorithm", "astar"]
HOSTILE_CLI = [
    # (name, args, words in the one error line); files of FILES are named by their key
    (
        "inflate_beyond_diagonal",
        ["plan", "--map", "small.3dmap", "--inflate", "200", *ASTAR],
        ["default start corner (0, 0, 0) is blocked", "--inflate 200"],
    ),
    (
        "inflate_1e9",
        ["plan", "--map", "small.3dmap", "--inflate", "1e9", *ASTAR],
        ["is blocked", "--inflate 1e+09"],
    ),
    (
        "config_init_fifo",
        ["config", "init", "tgaco", "fifo", "--force"],
        ["fifo: is not a regular file"],
    ),
    (
        "config_init_loop",
        ["config", "init", "tgaco", "loop.json", "--force"],
        ["loop.json: is a symbolic link that loops"],
    ),
    (
        "int_5000_digits_header",
        ["plan", "--map", "bigint.3dmap", *ASTAR],
        ["bigint.3dmap:1:", "(5000 digits) is out of range", "at most 18 digits"],
    ),
    (
        "int_5000_digits_voxel",
        ["plan", "--map", "bigvox.3dmap", *ASTAR],
        ["bigvox.3dmap:2:", "(5000 digits) is out of range"],
    ),
    (
        "int_5000_digits_scen",
        ["scen", "big.3dmap.3dscen", *ASTAR],
        ["big.3dmap.3dscen:3: coordinate", "(5000 digits) is out of range"],
    ),
    (
        "cost_400_digits_scen",
        ["scen", "bigcost.3dmap.3dscen", *ASTAR],
        ["bigcost.3dmap.3dscen:3: optimal cost", "is not a finite number"],
    ),
    (
        "npy_header_27GB",
        ["plan", "--map", "huge.npy", *ASTAR],
        ["huge.npy: map size (3000, 3000, 3000) is too large"],
    ),
    (
        "npy_sparse_27GB",
        ["plan", "--map", "sparse.npy", *ASTAR],
        ["sparse.npy: map size (3000, 3000, 3000) is too large"],
    ),
    (
        "npz_header_27GB",
        ["plan", "--map", "huge.npz", *ASTAR],
        ["huge.npz: occupancy: map size (3000, 3000, 3000) is too large"],
    ),
    (
        "scen_seed_negative",
        ["scen", "small.3dmap.3dscen", "--sample", "2", "--seed", "-1", *ASTAR],
        ["a seed must be in [0, 2**32), got -1"],
    ),
    (
        "toml_nested_100000",
        ["plan", "--config", "deep.toml", *ASTAR],
        ["deep.toml: invalid TOML: values nested too deeply"],
    ),
    (
        "lambda1_in_both_tables",
        ["plan", "--config", "both.toml", *ASTAR],
        ["both.toml: 'lambda1' is set in both [params] and [problem]"],
    ),
    (
        "toml_array_for_a_plan",
        ["plan", "--config", "array.toml", *ASTAR],
        ["array.toml [params]: alpha must be one value, got a list of 10000 items"],
    ),
    (
        "set_key_100000_chars",
        ["plan", "--set", "k" * 100_000 + "=1", *ASTAR],
        ["--set: unknown key 'kkkk", "...'"],
    ),
    (
        "v_max_1e-300",
        ["plan", *ASTAR, "--smooth", "--v-max", "1e-300", "--a-max", "1"],
        ["--v-max must be in [1e-06, 1e+06] cells/s, got 1e-300"],
    ),
    (
        "scen_start_is_goal",
        ["scen", "same.3dmap.3dscen", *ASTAR],
        ["same.3dmap.3dscen: scenario 1: start and goal are the same cell (1, 1, 1)"],
    ),
    (
        "scen_blocked_start",
        ["scen", "blocked.3dmap.3dscen", *ASTAR],
        ["blocked.3dmap.3dscen: scenario 0: start (2, 2, 2) is a blocked cell"],
    ),
    (
        "scen_negative_cost",
        ["scen", "neg.3dmap.3dscen", *ASTAR],
        ["neg.3dmap.3dscen:3: optimal cost '-8.0' is negative"],
    ),
    (
        "form_feed_in_3dmap",
        ["plan", "--map", "ff.3dmap", *ASTAR],
        ["ff.3dmap:2: control character '\\x0c'"],
    ),
    (
        "group_separator_in_3dmap",
        ["plan", "--map", "gs.3dmap", *ASTAR],
        ["gs.3dmap:2: control character '\\x1d'"],
    ),
    ("config_empty", ["plan", "--config", "", *ASTAR], ["--config is empty"]),
    (
        "index_empty",
        ["scen", "small.3dmap.3dscen", "--index", "", *ASTAR],
        ["--index '': expected scenario numbers"],
    ),
    (
        "index_junk",
        ["scen", "small.3dmap.3dscen", "--index", "1,,2", *ASTAR],
        ["--index '1,,2': expected scenario numbers"],
    ),
    (
        "ray_for_astar",
        ["scen", "small.3dmap.3dscen", "--executor", "ray", *ASTAR],
        ["executor 'ray' runs chunks of colony queries", "'astar'"],
    ),
    (
        "json_into_symlink_loop",
        ["plan", *ASTAR, "--json", "loop.json"],
        ["--json loop.json: is a symbolic link that loops"],
    ),
    (
        "export_into_symlink_loop",
        ["maps", "--export", "paper-20", "loop.npz"],
        ["loop.npz: is a symbolic link that loops"],
    ),
    (
        "view_nan_before_planning",
        ["plan", *ASTAR, "--plot", "p.png", "--view", "nan,0", "--json", "v.json"],
        ["--view: expected two finite numbers"],
    ),
    (
        "npz_name_newline",
        ["plan", "--map", "nlname.npz", *ASTAR],
        ["nlname.npz: 'name' must be one non-empty line of printable text"],
    ),
    ("npz_name_bytes", ["plan", "--map", "bytesname.npz", *ASTAR], ["'name' is not UTF-8 text"]),
    (
        "npz_name_array",
        ["plan", "--map", "arrname.npz", *ASTAR],
        ["'name' must be a single string", "shape (2,)"],
    ),
    ("bare_tgaco", [], ["no command given; choose one of plan"]),
    (
        "scen_fifo",
        ["scen", "fifo.3dmap.3dscen"],
        ["fifo.3dmap.3dscen: exists but is not a regular file"],
    ),
    (
        "npz_shape_inf",
        ["plan", "--map", "inf_shape.npz", *ASTAR],
        ["inf_shape.npz: 'shape' must hold three positive integers"],
    ),
    (
        "npz_shape_fraction",
        ["plan", "--map", "frac_shape.npz", *ASTAR],
        ["frac_shape.npz: 'shape' must hold three positive integers", "5.7"],
    ),
    (
        "npz_object_start",
        ["plan", "--map", "object_start.npz", *ASTAR],
        ["object_start.npz: cannot read the array 'start'"],
    ),
    (
        "npy_trailing_bytes",
        ["plan", "--map", "trailing.npy", *ASTAR],
        ["trailing.npy: holds 4 bytes after its 5x5x5 array"],
    ),
    (
        "npz_member_twice",
        ["plan", "--map", "dup.npz", *ASTAR],
        ["dup.npz: holds the member 'occupancy.npy' more than once"],
    ),
    (
        "json_onto_the_map",
        ["plan", "--map", "v.npy", *ASTAR, "--json", "v.npy"],
        ["--json v.npy is the input map"],
    ),
    (
        "export_over_a_file",
        ["maps", "--export", "paper-20", "keep.npy"],
        ["keep.npy: exists; choose another file or pass --force"],
    ),
    ("scen_cost_zero", ["scen", "zero.3dmap.3dscen", *ASTAR], ["optimal cost '0' is below 1"]),
    (
        "scen_index_twice",
        ["scen", "small.3dmap.3dscen", "--index", "0,0", *ASTAR],
        ["--index names scenario 0 twice"],
    ),
    (
        "json_trailing_slash",
        ["plan", *ASTAR, "--json", "newdir/"],
        ["names a folder (it ends in /)"],
    ),
    (
        "start_unicode_digits",
        ["plan", *ASTAR, "--start", "\uff11,\uff12,\uff13"],
        ["start: expected three integers 'x,y,z'"],
    ),
    ("set_underscore_digits", ["plan", "--set", "n_ants=4_0"], ["n_ants must be of type int"]),
    ("set_arabic_digits", ["plan", "--set", "alpha=\u0664"], ["alpha must be a number"]),
    (
        "negative_inflate",
        ["plan", *ASTAR, "--inflate", "-1e3"],
        ["inflate radius must be a finite number >= 0 cells, got -1000.0"],
    ),
    (
        "lambda_huge",
        ["plan", *ASTAR, "--set", "lambda1=1e38"],
        ["'lambda1' = 1e+38 is out of range; allowed: [0, 1e+06]"],
    ),
    (
        "range_shows_the_value",
        ["plan", *ASTAR, "--config", "turn_a_hair_over.toml"],
        ["max_turn_deg = 180.0000001 is out of range"],
    ),
    (
        "set_names_the_flag",
        ["plan", "--set", "heuristic=x"],
        ["--set: config.heuristic = 'x' is not allowed"],
    ),
    (
        "map_is_a_device",
        ["plan", "--map", "/dev/null", *ASTAR],
        ["/dev/null: exists but is not a regular file"],
    ),
    (
        "sweep_base_list",
        ["sweep", "--config", "base_list.toml", "--out", "o"],
        ["base_list.toml [base]: alpha must be one number"],
    ),
    (
        "sweep_seeds_repeat",
        ["sweep", "--config", "seeds_repeat.toml", "--out", "o"],
        ["seeds repeat the seed 1"],
    ),
    (
        "sweep_too_many_runs",
        ["sweep", "--config", "many_runs.toml", "--out", "o"],
        ["80 parameter sets x 1e+07 seeds make 8e+08 runs"],
    ),
    (
        "sweep_map_not_a_string",
        ["sweep", "--config", "sweep_map_int.toml", "--out", "o"],
        ["sweep_map_int.toml: map must be a built-in name or a file path"],
    ),
    ("sweep_out_empty", ["sweep", "--config", "sweep.toml", "--out", ""], ["--out is empty"]),
    (
        "sweep_out_of_other_files",
        ["sweep", "--config", "sweep.toml", "--out", "occupied"],
        ["occupied: holds other files (runs.csv) but no manifest.json"],
    ),
]


@pytest.mark.parametrize("name, args, words", HOSTILE_CLI, ids=[c[0] for c in HOSTILE_CLI])
def test_hostile_cli_table(name, args, words, tmp_path, capsys, monkeypatch):
    """Each case: exit 2, one ``tgaco: error:`` line with the words, no traceback, and no
    output written that the case refused (``v.json`` of the bad view)."""
    monkeypatch.chdir(tmp_path)
    for key, make in FILES.items():
        if (
            key in args
            or (key == "small.3dmap" and any(".3dscen" in a for a in args))
            or (key == "occupied/runs.csv" and "occupied" in args)
        ):
            (tmp_path / key).parent.mkdir(exist_ok=True)
            if callable(make):
                make(tmp_path / key)
            elif make == key:
                _write_huge(tmp_path, key)
            else:
                (tmp_path / key).write_text(make)
    rc, out, err = run(args, capsys)
    lines = err.strip().splitlines()
    assert rc == 2 and len(lines) == 1 and lines[0].startswith("tgaco: error: "), (rc, err)
    assert len(lines[0]) <= 1000, lines[0][:400]
    for w in words:
        assert w in lines[0], (w, lines[0])
    assert "Traceback" not in err and not (tmp_path / "v.json").exists()
    for link in ("loop.json", "loop.npz"):
        if link in args:  # the loop is left as it was
            assert os.readlink(tmp_path / link) == link
    for kept in ("v.npy", "keep.npy"):  # an input, an existing file: still the same map
        if kept in args:
            assert np.load(tmp_path / kept).shape == (5, 5, 5)
    if "occupied" in args:
        assert (tmp_path / "occupied" / "runs.csv").read_text() == "precious\n"


def test_missing_plotly_is_said_before_planning(tmp_path, capsys, monkeypatch):
    """--html without plotly: one line before any work (no --json written)."""
    import builtins

    real = builtins.__import__

    def no_plotly(name, *a, **k):
        if name.startswith("plotly"):
            raise ImportError(name)
        return real(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", no_plotly)
    j = tmp_path / "r.json"
    rc, _, err = run(["plan", *ASTAR, "--html", str(tmp_path / "v.html"), "--json", str(j)], capsys)
    assert rc == 2 and "needs plotly" in err and len(err.strip().splitlines()) == 1
    assert not j.exists()


def test_a_write_that_fails_names_the_file(tmp_path, capsys):
    """ulimit -f (EFBIG), a full disk: the error line names the file being written."""
    import subprocess
    import sys

    f = tmp_path / "big.npy"
    code = "import sys; from tgaco_jax.cli import main; sys.exit(main(sys.argv[1:]))"
    p = subprocess.run(
        [
            "bash",
            "-c",
            f'ulimit -f 1; exec "{sys.executable}" -c "{code}" maps --export paper-20 {f}',
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 2 and "Traceback" not in p.stderr, p.stderr
    assert f"{f}: cannot write there (File too large)" in p.stderr
    assert not f.exists() and not list(tmp_path.glob(".tgaco-*"))


def test_colony_names_the_limit_that_makes_the_goal_unreachable(capsys):
    """A goal a limit makes unreachable is said as A* says it, never "reachable ... raise
    max_steps"; a reachable one says a path within the limits exists."""
    cases = [
        (
            ["--set", "max_pitch_deg=30"],
            "not reachable from the start under rule 'strict' within the limits "
            "max_turn_deg 90 and max_pitch_deg 30",
        ),
        (
            ["--set", "l_max=2"],
            "no path fits the limit l_max 2: the shortest path within max_turn_deg 90 "
            "and max_pitch_deg 90 is 38.366 long",
        ),
        (["--set", "max_steps=5"], "although a path within the limits exists"),
    ]
    for extra, words in cases:
        rc, out, err = run(["plan", *FAST, *extra], capsys)
        assert rc == 1 and words in out, out
        assert "although it is reachable" not in out


def test_stored_endpoints_are_used_one_by_one(tmp_path):
    """start only: that start, the default goal; goal only: the default start, that goal."""
    from tgaco_jax.api import prepare_world

    occ = np.zeros((5, 5, 5), bool)
    for key, cell, want in (
        ("start", (1, 1, 1), ((1, 1, 1), (4, 4, 4))),
        ("goal", (2, 3, 1), ((0, 0, 0), (2, 3, 1))),
    ):
        f = tmp_path / f"{key}.npz"
        np.savez(f, occupancy=occ, **{key: np.array(cell)})
        _, world = prepare_world(str(f))
        assert (tuple(world.start.tolist()), tuple(world.goal.tolist())) == want


def _deep_json(tmp_path, name: str, depth: int = 100_000) -> Path:
    f = tmp_path / name
    f.write_text("[" * depth + "]" * depth)
    return f


HOSTILE_API = [
    # (name, call taking tmp_path, exception type, words)
    (
        "inflate_radius_1e6",
        lambda t: tj.inflate(np.eye(5, dtype=bool)[:, :, None].repeat(3, 2), 1e6),
        None,
        "",
    ),
    ("inflate_radius_nan", lambda t: tj.inflate(OCC, math.nan), ValueError, "finite number >= 0"),
    ("inflate_radius_str", lambda t: tj.inflate(OCC, "2"), TypeError, "number of cells"),
    (
        "load_result_nested",
        lambda t: tj.load_result(_deep_json(t, "r.json")),
        ValueError,
        "nested too deeply",
    ),
    (
        "params_and_problem_both",
        lambda t: tj.plan(OCC, params={"lambda1": 0.5}, problem={"lambda1": 0.9}),
        ValueError,
        "'lambda1' given both in params and in problem",
    ),
    (
        "plan_many_same_cell",
        lambda t: tj.plan_many(
            OCC, [(0, 0, 0), (1, 1, 1)], [(4, 4, 4), (1, 1, 1)], algorithm="astar"
        ),
        ValueError,
        "query 1: start and goal are the same cell (1, 1, 1)",
    ),
    (
        "plan_many_first_query",
        lambda t: tj.plan_many(OCC, [(2, 2, 2)], [(2, 2, 2)], algorithm="astar"),
        ValueError,
        "query 0: start and goal are the same cell",
    ),
    (
        "plan_many_ray_astar",
        lambda t: tj.plan_many(OCC, [(0, 0, 0)], [(4, 4, 4)], algorithm="astar", executor="ray"),
        ValueError,
        "executor 'ray' runs chunks of colony queries",
    ),
    (
        "load_npz_name_array",
        lambda t: (
            np.savez(t / "m.npz", occupancy=OCC, name=np.array([1, 2])),
            tj.load_map(t / "m.npz"),
        ),
        ValueError,
        "'name' must be a single string",
    ),
]


def _fifo(t, name):
    os.mkfifo(t / name)
    return t / name


def _result_with(t, **changes):
    """A result file of A* on OCC with fields changed (a string value is written as raw JSON
    text: ``"1e400"``, which Python's json cannot write)."""
    f = t / "r.json"
    d = tj.plan(OCC, algorithm="astar").to_dict()
    raw = {k: v for k, v in changes.items() if isinstance(v, str)}
    d.update({k: v for k, v in changes.items() if k not in raw})
    text = json.dumps(d)
    for k, v in raw.items():
        text = text.replace(f'"{k}": {json.dumps(d[k])}', f'"{k}": {v}')
    f.write_text(text)
    return f


HOSTILE_API += [
    (
        "load_result_fifo",
        lambda t: tj.load_result(_fifo(t, "r.json")),
        ValueError,
        "not a regular file",
    ),
    ("load_map_fifo", lambda t: tj.load_map(_fifo(t, "m.npy")), ValueError, "not a regular file"),
    (
        "load_result_turns_1e400",
        lambda t: tj.load_result(_result_with(t, turns="1e400")),
        ValueError,
        "turns must be a non-negative integer",
    ),
    (
        "load_result_float_path",
        lambda t: tj.load_result(_result_with(t, path=[[0, 0, 0.7], [1, 1, 1.9]])),
        ValueError,
        "path must be a list of [x, y, z] integer cells",
    ),
    (
        "load_result_huge_path",
        lambda t: tj.load_result(_result_with(t, path=[[10**30, 0, 0]])),
        ValueError,
        "path must be a list",
    ),
    ("inflate_mapdata", lambda t: tj.inflate(tj.load_map("paper-20"), 1), None, ""),
    ("inflate_1e400", lambda t: tj.inflate(OCC, 10**400), ValueError, "finite number >= 0"),
    ("inflate_edges_str", lambda t: tj.inflate(OCC, 1, edges="no"), TypeError, "True or False"),
    (
        "free_is_one_str",
        lambda t: tj.plan(np.ones((5, 5, 5)), algorithm="astar", free_is_one="no"),
        TypeError,
        "free_is_one must be True or False",
    ),
    (
        "plan_many_ragged",
        lambda t: tj.plan_many(OCC, [[0, 0, 0], [1, 1]], [[4, 4, 4], [3, 3, 3]], algorithm="astar"),
        ValueError,
        "starts and goals must be lists of (x, y, z) cells",
    ),
    ("smooth_ragged", lambda t: tj.smooth([[0, 0, 0], [1, 1]], OCC), ValueError, "shape (K, 3)"),
    ("save_map_nul", lambda t: tj.save_map(t / "a\0.npy", OCC), ValueError, "NUL character"),
    ("algorithm_list", lambda t: tj.plan(OCC, algorithm=["astar"]), TypeError, "a planner's name"),
    ("load_map_int", lambda t: tj.load_map(5), TypeError, "a built-in name or a file path"),
    (
        "sweep_array_value",
        lambda t: sweep(OCC, params_batch=[{"alpha": np.array([1.0])}], progress=False),
        TypeError,
        "params_batch[0]: alpha must be one number",
    ),
    (
        "sweep_seeds_repeat",
        lambda t: sweep(OCC, params_batch=[{}], seeds=[1, 1], progress=False),
        ValueError,
        "seeds repeat the seed 1",
    ),
    (
        "sweep_too_many_runs",
        lambda t: sweep(OCC, params_batch=[{}] * 3, seeds=5_000_000, progress=False),
        ValueError,
        "make 1.5e+07 runs; a sweep has at most 1e+07",
    ),
    (
        "refine_radius_beyond_the_map",
        lambda t: tj.plan(OCC, algorithm="tgaco-plus", config={**SMALL, "refine_radius": 1000}),
        None,
        "",
    ),
]


@pytest.mark.parametrize("name, call, exc, words", HOSTILE_API, ids=[c[0] for c in HOSTILE_API])
def test_hostile_api_table(name, call, exc, words, tmp_path):
    """Hostile API input: the documented ValueError/TypeError (or, ``None``, a result)."""
    if exc is None:
        call(tmp_path)
        return
    with pytest.raises(exc) as e:
        call(tmp_path)
    assert words in str(e.value), str(e.value)
    assert not isinstance(e.value, RecursionError | MemoryError)


def test_inflating_beyond_the_diagonal_blocks_everything_at_once():
    """A radius past the map's diagonal blocks every cell of a map with an obstacle (with
    ``edges``, of any map past half its smallest side); without either it changes nothing."""
    occ = np.zeros((6, 6, 4), bool)
    assert not tj.inflate(occ, 1e9).any()
    assert tj.inflate(occ, 2.0, edges=True).all()  # no cell lies over 2 from the outside
    assert not tj.inflate(occ, 1.9, edges=True)[2:4, 2:4, 1:3].any()
    odd = np.zeros((5, 7, 5), bool)  # odd sides: (2, 2..4, 2) lie 3 from the outside
    assert tj.inflate(odd, 2.9, edges=True).sum() == odd.size - 3
    assert tj.inflate(odd, 3.0, edges=True).all()
    occ[5, 5, 3] = True
    assert tj.inflate(occ, math.sqrt(5**2 + 5**2 + 3**2)).all()  # exactly the diagonal
    assert not tj.inflate(occ, math.sqrt(5**2 + 5**2 + 3**2) - 1e-3)[0, 0, 0]


def _ball_dilation(occ, r, edges):
    """Reference: a cell is blocked when a blocked cell (or one outside, with ``edges``) lies
    within ``r`` (inclusive), by brute force over every pair."""
    X, Y, Z = occ.shape
    k = int(math.ceil(r)) + 1
    big = np.pad(occ, k, constant_values=bool(edges))
    pts = np.argwhere(big) - k
    cells = np.argwhere(np.ones_like(occ))
    if not len(pts):
        return np.zeros_like(occ)
    d2 = ((cells[:, None, :] - pts[None, :, :]) ** 2).sum(-1).min(1)
    return (d2 <= r * r * (1 + 1e-9)).reshape(occ.shape)


@given(
    shape=st.tuples(*(st.integers(1, 6),) * 3),
    fill=st.sampled_from([0.0, 0.05, 0.3]),
    r=st.sampled_from([0.5, 1.0, math.sqrt(2), math.sqrt(3), 2.0, 2.9, 4.0, 6.0, 7.5, 9.0]),
    edges=st.booleans(),
    seed=st.integers(0, 2**16),
)
def test_inflate_is_the_exact_ball_dilation_both_ways(shape, fill, r, edges, seed):
    """inflate = brute-force ball dilation, by shifted windows (radius <= 6) and by the
    distance transform (beyond): both forms computed for every example."""
    from tgaco_jax.world import _inflate_edt, _inflate_windows

    occ = np.random.default_rng(seed).random(shape) < fill
    want = _ball_dilation(occ, r, edges)
    assert np.array_equal(tj.inflate(occ, r, edges=edges), want)
    r2 = r * r * (1 + 1e-9)
    assert np.array_equal(_inflate_edt(occ, r2, edges), want)
    assert np.array_equal(_inflate_windows(occ, r2, int(math.floor(math.sqrt(r2))), edges), want)


def test_available_memory_is_the_tightest_limit(monkeypatch):
    """MemAvailable, the cgroup's room and RLIMIT_AS's room: the smallest one counts."""
    from tgaco_jax import memory

    for rooms, want in (((8, 5, 7), 5), ((8, None, 3), 3), ((8, None, None), 8)):
        monkeypatch.setattr(memory, "_meminfo_available", lambda v=rooms[0]: v * 2**30)
        monkeypatch.setattr(memory, "_cgroup_room", lambda v=rooms[1]: v and v * 2**30)
        monkeypatch.setattr(memory, "_address_space_room", lambda v=rooms[2]: v and v * 2**30)
        assert memory.available_bytes() == want * 2**30


def test_address_space_room_reads_rlimit_as(monkeypatch):
    """Under ``ulimit -v`` the room is the soft limit minus the address space in use."""
    import resource

    from tgaco_jax import memory

    monkeypatch.setattr(resource, "getrlimit", lambda _: (2**40, resource.RLIM_INFINITY))
    room = memory._address_space_room()
    assert room is not None and 0 < room < 2**40
    monkeypatch.setattr(resource, "getrlimit", lambda _: (resource.RLIM_INFINITY,) * 2)
    assert memory._address_space_room() is None


@pytest.mark.parametrize("suffix", [".npy", ".npz"])
def test_a_header_beyond_memory_is_refused_before_loading(tmp_path, monkeypatch, suffix):
    """A 1000³ map (1e9 cells, under the cell cap) declared by its header is refused by the
    memory check, against a 1 GiB budget, before a byte of it is read."""
    import zipfile

    from tgaco_jax import memory

    monkeypatch.setattr(memory, "available_bytes", lambda: 2**30)
    head = _npy_header((1000, 1000, 1000))
    f = tmp_path / f"m{suffix}"
    if suffix == ".npy":
        f.write_bytes(head)
    else:
        with zipfile.ZipFile(f, "w") as z:
            z.writestr("occupancy.npy", head)
    with pytest.raises(ValueError, match=r"a map of 1000x1000x1000 cells \(bool\) needs about"):
        tj.load_map(f)


def test_resume_refuses_a_manifest_that_is_not_an_object(tmp_path):
    """manifest.json holding ``[]``, a string or nesting too deep: one ValueError."""
    for body in ("[]", '"x"', "[" * 100_000 + "]" * 100_000):
        out = tmp_path / f"s{len(body)}"
        out.mkdir()
        (out / "manifest.json").write_text(body)
        with pytest.raises(ValueError, match="not a readable sweep manifest"):
            _first_sweep(out, resume=True)


def test_a_deeply_nested_chunk_is_recomputed(tmp_path):
    """A chunk nested too deeply for json is reported and its runs computed again, the
    resumed sweep equal to the uninterrupted one."""
    out = tmp_path / "s"
    first = _first_sweep(out)
    chunk = sorted(out.glob("runs_*.json"))[0]
    _deep_json(chunk.parent, chunk.name)
    again, caught = _resume(out)
    msgs = [str(w.message) for w in caught if issubclass(w.category, StoreWarning)]
    assert len(msgs) == 1 and chunk.name in msgs[0] and "nested too deeply" in msgs[0]
    for a, b in zip(first.results, again.results, strict=True):
        np.testing.assert_array_equal(a.path, b.path)


def test_a_long_legal_output_name_is_written(tmp_path, capsys):
    """A 246-character name (under the 255 of the file system) is written: the temporary
    file beside it has a short name of its own."""
    f = tmp_path / ("d" * 241 + ".json")
    rc, _, err = run(["plan", *ASTAR, "--json", str(f)], capsys)
    assert rc == 0 and f.is_file(), err


def test_a_negative_camera_angle_is_a_value(tmp_path, capsys):
    """--view -10,30 is an elevation of -10 degrees, not an unknown option."""
    png = tmp_path / "p.png"
    rc, _, err = run(["plan", *ASTAR, "--plot", str(png), "--view", "-10,30"], capsys)
    assert rc == 0 and png.read_bytes()[:4] == b"\x89PNG", err


def test_a_fifo_chunk_is_rejected_and_recomputed(tmp_path):
    """A chunk file that is a FIFO is never read (it would block): reported, recomputed."""
    out = tmp_path / "s"
    first = _first_sweep(out)
    chunk = sorted(out.glob("runs_*.json"))[0]
    chunk.unlink()
    os.mkfifo(chunk)
    again, caught = _resume(out)
    msgs = [str(w.message) for w in caught if issubclass(w.category, StoreWarning)]
    assert len(msgs) == 1 and "not a regular file" in msgs[0]
    for a, b in zip(first.results, again.results, strict=True):
        np.testing.assert_array_equal(a.path, b.path)
