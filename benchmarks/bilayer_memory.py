"""Peak memory of a bilayer steady state at N = 10^4 and 10^5: is it O(N)?

The bilayer (kind 'bilayer', 2N sites) with K = 32 per leaflet (2K = 64 per site), P = 10 / N (the same
shape at every N, as in ``scaling.py``), K_h = K, h = 0.05 R (R the mid radius), planar, quarter symmetry:
the F = 1.0 steady state by the full ``SteadySolver`` pipeline (CVODE with contact events, then KINSOL
Newton, then the stability verification) from the F = 0.98 steady state (the same pipeline from the
circle, not measured).  Newton polishes to 1e-8 x force scale: at N = 10^5 the bilayer's Jacobian is
so ill-conditioned (the slowest rate is ~1e-9 of the fastest) that Newton converges only linearly near
its round-off floor (~3e-10 x force scale), where the default 1e-10 is out of reach.  Each N runs
in a fresh interpreter (through /bin/sh, so that ru_maxrss starts afresh; see ``scaling.run_child``)
and reports

* tracemalloc's peak of the Python/numpy allocations during the solve (above what was live before it),
* ru_maxrss of the whole process (SUNDIALS' C allocations included) and the imports-only baseline.

    python benchmarks/bilayer_memory.py                 # N = 10000 and 100000, about 5 minutes
    python benchmarks/bilayer_memory.py --N 2000 4000   # other sizes
    python benchmarks/bilayer_memory.py --quick         # N = 400, 800
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import shlex
import subprocess
import sys
import time
import tracemalloc

import _common  # noqa: F401  (single-thread SUNDIALS before it is loaded)


def child(N: int) -> dict:
    out: dict = {"N": N}
    if N > 0:
        from ringchain_ida.model import make_model
        from ringchain_ida.model.problem import Constraints
        from ringchain_ida.solvers.options import SolverOptions
        from ringchain_ida.solvers.steady import SteadySolver

        solver = SteadySolver(SolverOptions(tol=1e-8))  # see the module docstring

        P = 10.0 / N
        R = P / (8 * 32.0 * math.sin(math.pi / N) ** 2)
        m = make_model("bilayer", N=N, K=32.0, P=P, K_h=32.0, h=0.05 * R, F=1.0)
        t0 = time.perf_counter()
        r098 = solver.solve(m.with_(F=0.98), m.initial_state(), Constraints()).r
        out["setup_wall_s"] = time.perf_counter() - t0
        tracemalloc.start()
        base = tracemalloc.get_traced_memory()[0]
        t0 = time.perf_counter()
        st = SteadySolver(solver.options).solve(m, r098, Constraints())
        out["wall_s"] = time.perf_counter() - t0
        out["solve_peak_MB"] = (tracemalloc.get_traced_memory()[1] - base) / 2**20
        tracemalloc.stop()
        out["n_unknowns"] = st.problem.dofs.n
        out["bandwidths"] = list(st.problem.dofs.bandwidths())
        out["X_over_R"] = st.X / R
        out["residual"] = st.residual
    out["ru_maxrss_MB"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return out


def run_child(N: int) -> dict:
    line = " ".join(shlex.quote(c) for c in [sys.executable, __file__, "--child", str(N)]) + "; exit $?"
    res = subprocess.run(["/bin/sh", "-c", line], capture_output=True, text=True)
    if res.returncode:
        raise RuntimeError(f"N = {N}: {res.stderr.strip().splitlines()[-1]}")
    return json.loads(res.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--N", type=int, nargs="+", default=[10_000, 100_000])
    ap.add_argument("--quick", action="store_true", help="N = 400 and 800 (a few seconds; for the tests)")
    ap.add_argument("--child", type=int, help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.quick:
        a.N = [400, 800]
    if a.child is not None:
        print(json.dumps(child(a.child)))
        return 0
    base = run_child(0)
    rows = [run_child(N) for N in a.N]
    print(f"imports only: ru_maxrss {base['ru_maxrss_MB']:.0f} MB")
    print(
        f"{'N':>8} {'unknowns':>9} {'band':>8} {'wall [s]':>9} {'tracemalloc peak [MB]':>22} "
        f"{'ru_maxrss [MB]':>15} {'above imports [MB]':>19} {'X/R':>7}"
    )
    for r in rows:
        above = r["ru_maxrss_MB"] - base["ru_maxrss_MB"]
        print(
            f"{r['N']:>8} {r['n_unknowns']:>9} {str(tuple(r['bandwidths'])):>8} {r['wall_s']:>9.1f} "
            f"{r['solve_peak_MB']:>22.1f} {r['ru_maxrss_MB']:>15.0f} {above:>19.0f} {r['X_over_R']:>7.4f}"
        )
    if len(rows) >= 2:
        lo, hi = rows[0], rows[-1]
        a_lo, a_hi = (r["ru_maxrss_MB"] - base["ru_maxrss_MB"] for r in (lo, hi))
        print(
            f"ratios N {hi['N']} / {lo['N']} = {hi['N'] / lo['N']:g}: tracemalloc peak "
            f"{hi['solve_peak_MB'] / lo['solve_peak_MB']:.2f}, ru_maxrss above imports {a_hi / max(a_lo, 1e-9):.2f}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
