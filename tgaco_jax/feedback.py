"""What a long call says while it works: the "compiling …" notice (used by the command line).

Nothing is said unless a reporter is set (:func:`set_reporter`; ``tgaco`` sets one that
writes to stderr): the API stays silent. :func:`compiling` wraps a compilation: if it is
still running after ``after`` seconds (a compile from the persistent cache takes a fraction
of one), the reporter gets ``compiling WHAT … (first run for this size class)``, and when it ends
``compiled WHAT in S s``.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

__all__ = ["compiling", "set_reporter", "say", "Bar"]

_reporter: Callable[[str], None] | None = None
#: How long a compilation runs before it is announced, seconds.
AFTER_S = 1.0


def set_reporter(fn: Callable[[str], None] | None) -> Callable[[str], None] | None:
    """Set the function that receives the notices (``None``: silent); returns the old one."""
    global _reporter
    old, _reporter = _reporter, fn
    return old


def say(message: str) -> None:
    """Pass one line to the reporter, if any."""
    if _reporter is not None:
        _reporter(message)


@contextmanager
def compiling(what: str, after: float | None = None) -> Iterator[None]:
    """Announce the compilation of ``what`` once it has lasted ``after`` seconds (default
    :data:`AFTER_S`)."""
    report = _reporter
    after = AFTER_S if after is None else after
    if report is None:
        yield
        return
    t0 = time.perf_counter()
    shown = threading.Event()

    def announce() -> None:
        shown.set()
        report(f"compiling {what} … (first run for this size class)")

    timer = threading.Timer(after, announce)
    timer.daemon = True
    timer.start()
    try:
        yield
    finally:
        timer.cancel()
        if shown.is_set():
            report(f"compiled {what} in {time.perf_counter() - t0:.1f} s")


class Bar:
    """A tqdm bar whose first phase is named (``sweep table1 (compiling)``) until the first
    unit of work lands, and whose rate and ETA leave compilation out.

    ``initial`` units are done already (a resumed run): they count on the bar but not in its
    rate. ``update(n, compile_s)``: ``n`` more units, ``compile_s`` of the time since the last
    update went into compiling (left out of the rate: the ETA is the run time's).
    """

    def __init__(self, total: int, *, unit: str, desc: str, initial: int = 0, first="compiling"):
        from tqdm.auto import tqdm

        self.desc = desc
        self._first = bool(first) and initial < total
        self.bar = tqdm(
            total=total,
            initial=initial,
            unit=unit,
            desc=f"{desc} ({first})" if self._first else desc,
            dynamic_ncols=True,
            smoothing=0,  # the rate is (done - initial) / elapsed, elapsed without compiling
        )

    def update(self, n: int, compile_s: float = 0.0) -> None:
        if compile_s > 0:
            self.bar.start_t += compile_s
        if self._first:
            self.bar.set_description_str(self.desc, refresh=False)
            self._first = False
        self.bar.update(n)

    def set_postfix(self, **kw) -> None:
        self.bar.set_postfix(**kw)

    def write(self, line: str) -> None:
        self.bar.write(line)

    def close(self) -> None:
        self.bar.close()
