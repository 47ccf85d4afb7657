"""What long calls say: the compiling notice (CLI only) and bars that leave compiling out."""

from __future__ import annotations

import threading

import pytest

from tgaco_jax import feedback
from tgaco_jax.cli import main


def test_compiling_is_silent_without_a_reporter_and_announces_with_one():
    lines: list[str] = []
    with feedback.compiling("x", after=0.0):  # no reporter: nothing, whatever the time
        pass
    seen = threading.Event()

    def report(line: str) -> None:
        lines.append(line)
        seen.set()

    old = feedback.set_reporter(report)
    try:
        with feedback.compiling("the colony", after=0.0):
            assert seen.wait(10)  # the notice comes while the compile still runs
        with feedback.compiling("a quick one", after=60.0):
            pass  # over before the notice is due: nothing said
    finally:
        feedback.set_reporter(old)
    assert lines[0] == "compiling the colony … (first run for this size class)"
    assert lines[1].startswith("compiled the colony in ") and lines[1].endswith(" s")
    assert len(lines) == 2


def test_plan_says_compiling_on_stderr(monkeypatch, capsys):
    monkeypatch.setattr(feedback, "AFTER_S", 0.0)
    rc = main(["plan", "--set", "n_ants=3", "--set", "n_iters=3", "--set", "chunk=5"])
    err = capsys.readouterr().err
    assert rc == 0
    assert "tgaco: compiling the colony (3 ants x 3 iterations, maps of up to 9,408 cells)" in err
    assert "tgaco: compiled the colony" in err
    assert feedback._reporter is None  # the CLI's reporter is gone after the command


def test_bar_names_the_compiling_phase_and_leaves_it_out_of_the_rate():
    pytest.importorskip("tqdm")
    bar = feedback.Bar(10, unit="run", desc="sweep t", initial=2)
    try:
        assert bar.bar.desc == "sweep t (compiling)"
        t0 = bar.bar.start_t
        bar.update(3, compile_s=5.0)
        assert bar.bar.desc == "sweep t" and bar.bar.n == 5
        assert bar.bar.start_t == pytest.approx(t0 + 5.0)  # elapsed (and ETA) without compiling
        assert bar.bar.format_dict["initial"] == 2  # resumed units do not count in the rate
    finally:
        bar.close()
    done = feedback.Bar(4, unit="run", desc="sweep t", initial=4)
    assert done.bar.desc == "sweep t"  # nothing left to run: no compiling phase
    done.close()
