"""This tree against another commit of the package, interleaved in one run: fig6 end to end and one Newton solve.

    python benchmarks/against_commit.py [--ref HEAD~1] [--rounds 5]

The other commit is checked out into a temporary git worktree; both trees run in fresh
interpreters (``PYTHONPATH`` set to the tree), alternately, ``rounds`` times:

* ``fig6``: ``python -m ringchain_ida run configs/fig6.yaml --quiet`` (interpreter start, imports,
  computation, figure, files), wall time of the command;
* ``newton``: one KINSOL polish of the N = 1000, F = 1 constricted state from the F = 0.98 state
  (the polisher set up once, timed over 20 solves, best of 3).

Prints the medians and the ratio old / new (> 1: this tree is faster).  Single-threaded
(OMP/OpenBLAS 1 thread each) so that other load on the machine shows as noise, not as
thread contention.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent.parent

NEWTON = r"""
import time, numpy as np
import ringchain_ida as rc
try:
    mk = rc.ring_chain
except AttributeError:
    mk = rc.RingChain
from ringchain_ida.solvers.polish import NewtonPolisher
m0, m1 = mk(N=1000, K=64.0, P=0.01, F=0.98), mk(N=1000, K=64.0, P=0.01, F=1.0)
s0 = rc.steady_state(m0)
p = rc.Problem(m1, rc.Constraints())
pol = NewtonPolisher(p, ftol=1e-10)
y0 = p.free(s0.r)
best = 1e9
for _ in range(3):
    t = time.perf_counter()
    for _ in range(20):
        pol.solve(y0)
    best = min(best, (time.perf_counter() - t) / 20)
print(best)
"""


def env_for(tree: Path) -> dict[str, str]:
    env = dict(os.environ, PYTHONPATH=str(tree), OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    return env


def fig6(tree: Path, out: Path) -> float:
    t = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "ringchain_ida", "run", str(tree / "configs/fig6.yaml"), "--quiet", "--out", str(out)],
        cwd=tree,
        env=env_for(tree),
        check=True,
        capture_output=True,
    )
    return time.perf_counter() - t


def newton(tree: Path) -> float:
    res = subprocess.run(
        [sys.executable, "-c", NEWTON], cwd=tree, env=env_for(tree), check=True, capture_output=True, text=True
    )
    return float(res.stdout.strip().splitlines()[-1])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ref", default="HEAD~1", help="the commit to compare with (default HEAD~1)")
    ap.add_argument("--rounds", type=int, default=5)
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        old = Path(tmp) / "old"
        subprocess.run(
            ["git", "-C", str(HERE), "worktree", "add", "--detach", str(old), a.ref], check=True, capture_output=True
        )
        try:
            times: dict[tuple[str, str], list[float]] = {}
            for k in range(a.rounds):
                for name, tree in (("old", old), ("new", HERE)):
                    times.setdefault((name, "fig6"), []).append(fig6(tree, Path(tmp) / f"out_{name}"))
                    times.setdefault((name, "newton"), []).append(newton(tree))
                print(f"round {k + 1}/{a.rounds} done", file=sys.stderr)
        finally:
            subprocess.run(["git", "-C", str(HERE), "worktree", "remove", "--force", str(old)], check=False)
    print(f"against {a.ref}, {a.rounds} interleaved rounds (medians)")
    print(f"{'case':<8} {'old':>10} {'new':>10} {'old/new':>8}")
    for case, unit, scale in (("fig6", "s", 1.0), ("newton", "ms", 1e3)):
        o, n = statistics.median(times[("old", case)]), statistics.median(times[("new", case)])
        print(f"{case:<8} {o * scale:>8.3f}{unit:>2} {n * scale:>8.3f}{unit:>2} {o / n:>8.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
