"""Shared helpers of the benchmark scripts: interleaved timing, medians, tables, machine info."""

from __future__ import annotations

import gc
import os
import platform
import statistics
import subprocess
import time
from collections.abc import Callable
from importlib.metadata import version

# Single thread, as in the issue: SUNDIALS' SuperLU_MT (CVODE 'sparse') is built with OpenMP and
# otherwise runs on both cores, and multi-threaded OpenBLAS on a loaded machine makes the eigen-solves'
# small QR/eig calls 10-50x slower (measured: numpy qr of 750 x 14 blocks 0.4 ms -> 21 ms).  Both are
# read when the libraries load, so every benchmark imports this module before numpy, scipy,
# ringchain_ida, sksundae or sundials4py (``import _common`` sorts first among the third-party imports).
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

# The calibration workload's time on this machine when quiet (the minimum of 200 runs, see
# ``calibrate``); calibration now / this = how loaded the machine is (1 = quiet, 2 = half a core).
CALIBRATION_QUIET = 0.0145


def machine() -> dict[str, str]:
    """nproc, CPU model, Python and the versions of the numerical packages."""
    cpu = platform.processor() or "unknown"
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {
        "nproc": str(os.cpu_count()),
        "cpu": cpu,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": version("scipy"),
        "scikit-sundae": version("scikit-sundae"),
        "sundials4py": version("sundials4py"),
    }


def package_state() -> str:
    """The git commit of the package measured, and its uncommitted changed files (if any)."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    try:
        head = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], cwd=root, capture_output=True, text=True, timeout=10
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--", "ringchain_ida"],
            cwd=root,
            capture_output=True,
            text=True,
            timeout=10,
        ).stdout.split("\n")
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    changed = [line[3:] for line in dirty if line.strip()]
    return head + (f" + uncommitted changes in {', '.join(changed)}" if changed else " (clean)")


def machine_line() -> str:
    """The machine and the package state as two lines (printed above every table)."""
    m = machine()
    return (
        f"machine: nproc={m['nproc']}, {m['cpu']}, Python {m['python']}, numpy {m['numpy']}, "
        f"scipy {m['scipy']}, scikit-sundae {m['scikit-sundae']}, sundials4py {m['sundials4py']}\n"
        f"package: ringchain_ida at git {package_state()}"
    )


def interleaved(
    cases: dict[str, Callable[[], object]], rounds: int, number: dict[str, int] | None = None
) -> dict[str, list[float]]:
    """Time every case once per round, cases interleaved (order rotated each round).

    ``number[name]`` calls are made per timing for very fast cases; the time per call
    is recorded.  Returns the per-call times (s) of every round.
    """
    number = number or {}
    names = list(cases)
    times: dict[str, list[float]] = {k: [] for k in names}
    for r in range(rounds):
        gc.collect()
        for k in names[r % len(names) :] + names[: r % len(names)]:
            fn, m = cases[k], number.get(k, 1)
            t0 = time.perf_counter()
            for _ in range(m):
                fn()
            times[k].append((time.perf_counter() - t0) / m)
    return times


def med(ts: list[float]) -> float:
    """Median of a list of times."""
    return statistics.median(ts)


def fmt_time(s: float) -> str:
    """A time in s as a short string in ms (or s when long)."""
    if s != s:  # nan
        return "n/a"
    if s >= 10.0:
        return f"{s:.1f} s"
    if s >= 1.0:
        return f"{s:.2f} s"
    if s >= 1e-3:
        return f"{s * 1e3:.3g} ms"
    return f"{s * 1e3:.3f} ms"


def table(headers: list[str], rows: list[list[object]]) -> str:
    """A Markdown table (also readable in a terminal)."""
    cells = [[str(c) for c in row] for row in [headers, *rows]]
    w = [max(len(r[i]) for r in cells) for i in range(len(headers))]
    line = ["| " + " | ".join(c.ljust(w[i]) for i, c in enumerate(r)) + " |" for r in cells]
    sep = "|" + "|".join("-" * (x + 2) for x in w) + "|"
    return "\n".join([line[0], sep, *line[1:]])


def nearby_states(N: int, P: float, K: float = 64.0, F0: float = 0.98, F1: float = 1.0) -> tuple:
    """The target model (F1), the start model (F0), the F0 steady state and the circle (full r)."""
    from ringchain_ida import Problem, SteadySolver, circle, ring_chain
    from ringchain_ida.solvers.polish import NewtonPolisher

    m0 = ring_chain(N=N, K=K, P=P, F=F0)
    m1 = ring_chain(N=N, K=K, P=P, F=F1)
    r_circle = circle(N, m1.circle_radius)
    p0 = Problem(m0)
    try:  # Newton from the circle is fast and lands on the dynamic state for these F
        r0 = p0.full(NewtonPolisher(p0).solve(p0.free(r_circle)).y)
    except Exception:  # noqa: BLE001 - fall back to the full pipeline
        r0 = SteadySolver().solve(m0, r_circle).r
    return m1, m0, r0, r_circle


def _calibration_work() -> float:
    """A fixed CPU workload independent of the package: numpy sorts and a Python loop (~20 ms)."""
    rng = np.random.default_rng(1)
    x = rng.standard_normal(100_000)
    acc = 0.0
    for _ in range(5):
        acc += float(np.sort(x)[50_000])
    for i in range(100_000):
        acc += i * 1e-9
    return acc


def calibrate(repeats: int = 5) -> float:
    """Median wall time of the calibration workload (s): a yardstick for the machine's load right now."""
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        _calibration_work()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


class Clock:
    """Wall and CPU time since creation: cpu/wall near 1 shows the run was single-threaded."""

    def __init__(self) -> None:
        self.wall0, self.cpu0 = time.perf_counter(), time.process_time()

    def line(self) -> str:
        w = time.perf_counter() - self.wall0
        c = time.process_time() - self.cpu0
        return f"total wall {w:.1f} s, cpu/wall {c / w:.2f} (1.00 = single thread)"


def main_for(doc: str, measure: Callable, report: Callable, rounds: int, argv: list[str] | None = None) -> int:
    """The command line every per-target benchmark shares: --N, --rounds, --quick (N = 64, one round)."""
    import argparse

    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("--N", type=int, default=1000)
    ap.add_argument("--rounds", type=int, default=rounds)
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args(argv)
    if a.quick:
        a.N, a.rounds = 64, 1
    clock = Clock()
    print(machine_line())
    print(report(measure(a.N, a.rounds)))
    print(clock.line())
    return 0
