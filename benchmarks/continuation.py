"""Planar continuation in F (circle -> fold -> contact -> held branch -> release) against natural stepping.

    python benchmarks/continuation.py [--rounds 3] [--N 1000]
    python benchmarks/continuation.py --quick    # N = 64 (test suite)

Both cases start from the same F = 0 steady state of ``ring_chain(N, K=64, P=10/N)`` (P = 0.01 at
N = 1000), labels on, timed interleaved in one process:

* ``continuation``: ``experiments.continuation.continue_model(m, "F", start)`` (pseudo-arclength,
  bordered KINSOL corrector, every point labelled, fold, contact, held branch, release located);
* ``natural``: natural stepping in F with dF = 0.005: Newton from the previous point
  (``SteadySolver.polish_only``), then ``solvers.stability.label(problem, r, warm=previous)``,
  until Newton fails (the fold) or the state leaves the rule or turns unstable.

Natural stepping covers only the stable open branch up to the fold; the continuation covers
the whole loop.  Target: natural / continuation >= 10.
"""

from __future__ import annotations

import sys

from _common import fmt_time, interleaved, main_for, med, table


def setup(N: int):
    from ringchain_ida import SteadySolver, ring_chain

    m = ring_chain(N=N, K=64.0, P=10.0 / N, F=0.0)
    solver = SteadySolver()
    start = solver.solve(m, m.initial_state())
    return m, solver, start


def continuation_case(m, start):
    from ringchain_ida.experiments.continuation import continue_model

    def run():
        return continue_model(m, "F", start, labels=True)

    return run


def natural_case(m, solver, start, dF: float):
    from ringchain_ida.solvers import contacts
    from ringchain_ida.solvers.errors import SolverError
    from ringchain_ida.solvers.stability import label

    def run():
        prev, warm, F, pts = start, None, 0.0, 0
        while True:
            F = round(F + dF, 12)
            try:
                st = solver.polish_only(m.with_(F=F), prev.r, prev.problem.constraints)
            except SolverError:
                break  # the fold
            if contacts.violation(st.problem, st.r) is not None:
                break
            warm = label(st.problem, st.r, warm=warm)
            pts += 1
            if not warm.stable:
                break
            prev = st
        return pts, F - dF

    return run


def measure(N: int = 1000, rounds: int = 3, dF: float = 0.005) -> dict:
    m, solver, start = setup(N)
    cont = continuation_case(m, start)
    nat = natural_case(m, solver, start, dF)  # with P = 10/N the fold is near F = 1.7 at every N
    c = cont()  # warm-up (numba caches, polishers) and the counts
    n_pts, F_last = nat()
    times = interleaved({"continuation": cont, "natural": nat}, rounds)
    T = {k: med(v) for k, v in times.items()}
    summ = c.summary()
    return {
        "T": T,
        "ratio": T["natural"] / T["continuation"],
        "natural_points": n_pts,
        "natural_F_last": F_last,
        "segments": [(s["kind"], s["points"], s["p_first"], s["p_last"]) for s in summ["segments"]],
        "folds": [f.get("F") for f in c.folds],
        "contacts": [x.get("F") for x in c.contacts],
        "releases": [x.get("F") for x in c.releases],
        "N": N,
        "rounds": rounds,
    }


def report(res: dict) -> str:
    T = res["T"]
    pts = sum(s[1] for s in res["segments"])
    segs = "; ".join(f"{k} {n} pts F {a:.4g}..{b:.4g}" for k, n, a, b in res["segments"])
    rows = [
        ["continue_model (labels on)", fmt_time(T["continuation"]), f"{pts} points: {segs}", "1"],
        [
            "natural stepping dF = 0.005, polish_only + label(warm)",
            fmt_time(T["natural"]),
            f"{res['natural_points']} points, F 0..{res['natural_F_last']:.4g} (stops at the fold)",
            f"{res['ratio']:.2f}",
        ],
    ]
    return (
        f"N = {res['N']}, {res['rounds']} interleaved rounds (medians); fold F = {res['folds']}, "
        f"contact F = {res['contacts']}, release F = {res['releases']}\n"
        + table(["case", "median", "work", "/ continuation"], rows)
        + f"\nnatural / continuation = {res['ratio']:.2f} (target >= 10: "
        f"{'met' if res['ratio'] >= 10 else 'NOT met'})"
    )


def main(argv: list[str] | None = None) -> int:
    return main_for(__doc__, measure, report, 3, argv)


if __name__ == "__main__":
    sys.exit(main())
