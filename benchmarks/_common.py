"""What the benchmark scripts share: the best-of-n timer, and the committed output: a script prints
its figures and writes the same text beside itself (``benchmarks/<script>.out.txt``), which README
and docs quote (tests/test_doc_quotes.py)."""

from __future__ import annotations

import contextlib
import io
import math
import multiprocessing as mp
import os
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path


def best_of(fn: Callable[[], object], repeat: int = 3) -> float:
    """The shortest wall time of ``repeat`` calls of ``fn``, s."""
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _busy_loop() -> None:
    """One core's worth of other work (never returns)."""
    while True:
        pass


@contextlib.contextmanager
def cores_busy(on: bool = True) -> Iterator[None]:
    """While inside, one busy-loop process per core (``os.cpu_count()``), as on a machine where
    training or another job runs; nothing when ``on`` is false. The processes end on exit."""
    hogs = [mp.Process(target=_busy_loop, daemon=True) for _ in range(os.cpu_count() or 1)] if on else []
    for h in hogs:
        h.start()
    try:
        yield
    finally:
        for h in hogs:
            h.terminate()
        for h in hogs:
            h.join()


@contextlib.contextmanager
def recorded(script: str) -> Iterator[None]:
    """Print as usual, and on a clean exit write what was printed, under a line naming the date,
    the cores and the load average, to ``<script without .py>.out.txt`` (atomically)."""
    buf = io.StringIO()

    class Tee(io.TextIOBase):
        def write(self, s: str) -> int:
            sys.__stdout__.write(s)
            return buf.write(s)

    old = sys.stdout
    sys.stdout = Tee()
    try:
        yield
    finally:
        sys.stdout = old
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    head = f"# {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {os.cpu_count()} cores, load average {load:.1f}\n"
    out = Path(script).with_suffix(".out.txt")
    tmp = out.with_suffix(".tmp")
    tmp.write_text(head + buf.getvalue())
    tmp.replace(out)
