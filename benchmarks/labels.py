"""The cost of a stability label along a sweep, against one Newton solve from the previous state.

    python benchmarks/labels.py [--N 1000] [--rounds 5]
    python benchmarks/labels.py --quick         # N = 64 (test suite)

The states: the planar ``ring_chain(N, K=64, P=10/N)`` swept in F from 0.02 to 1.6
in steps of 0.02 by Newton from the previous state (the stable open branch below the fold).
Per state i, timed as whole passes over the sweep, interleaved in one process:

* ``newton``: ``NewtonPolisher(problem_i).solve(y_{i-1})`` (polishers built beforehand);
* ``label warm``: ``label(problem_i, r_i, warm=label_{i-1})`` (the chain of warm starts);
* ``label cold``: ``label(problem_i, r_i)`` (ARPACK from the fixed start vector);
* the same two with ``full_space=True`` (all four mirror sectors).

Along the warm chain most verdicts are carried over (no determinant changed sign, ``stability.label``):
the cost per state is then about one band LU per sector; the eigen-solver runs every ``REFRESH`` points.

Target: label warm <= 1 Newton solve (per state, medians of the passes).
"""

from __future__ import annotations

import sys

import _common  # noqa: F401 - first: single-thread BLAS and OpenMP before numpy loads
import numpy as np
from _common import fmt_time, interleaved, main_for, med, table


def states(N: int, F_max: float = 1.6, dF: float = 0.02):
    from ringchain_ida import SteadySolver, ring_chain

    m = ring_chain(N=N, K=64.0, P=10.0 / N, F=0.0)
    solver = SteadySolver()
    st = solver.solve(m, m.initial_state())
    out = [st]
    for F in np.arange(dF, F_max + 1e-9, dF):  # with P = 10/N the fold is near F = 1.7 at every N
        st = solver.polish_only(m.with_(F=float(F)), st.r, st.problem.constraints)
        out.append(st)
    return out


def measure(N: int = 1000, rounds: int = 5) -> dict:
    from ringchain_ida.model.problem import Problem
    from ringchain_ida.solvers.polish import NewtonPolisher
    from ringchain_ida.solvers.stability import label

    sts = states(N)
    probs = [Problem(s.model, s.problem.constraints) for s in sts]
    pols = [NewtonPolisher(p) for p in probs]
    ys = [p.free(s.r) for p, s in zip(probs, sts, strict=True)]
    n = len(sts) - 1
    methods: dict[str, list[str]] = {}

    def newton():
        for i in range(1, n + 1):
            pols[i].solve(ys[i - 1])

    def warm(full: bool):
        def run():
            lab = label(probs[0], sts[0].r, full_space=full)
            meth = []
            for i in range(1, n + 1):
                lab = label(probs[i], sts[i].r, full_space=full, warm=lab)
                meth.append("carried" if lab.inferred else lab.symmetric.method)
            methods["full" if full else "sym"] = meth

        return run

    def cold(full: bool):
        def run():
            for i in range(1, n + 1):
                label(probs[i], sts[i].r, full_space=full)

        return run

    cases = {
        "newton": newton,
        "label warm": warm(False),
        "label cold": cold(False),
        "label warm, full space": warm(True),
        "label cold, full space": cold(True),
    }
    for f in cases.values():
        f()  # warm-up
    times = interleaved(cases, rounds)
    T = {k: med(v) / n for k, v in times.items()}
    iters = [pols[i].solve(ys[i - 1]).stats["newton_iters"] for i in range(1, n + 1)]
    return {
        "T": T,
        "n_states": n,
        "N": N,
        "n": probs[0].dofs.n,
        "rounds": rounds,
        "newton_iters": float(np.mean(iters)),
        "warm_accepted": {
            k: sum(m == "warm" for m in v) / max(sum(m != "carried" for m in v), 1) for k, v in methods.items()
        },
        "carried": {k: sum(m == "carried" for m in v) / max(len(v), 1) for k, v in methods.items()},
        "ratio": T["label warm"] / T["newton"],
        "ratio_cold": T["label cold"] / T["newton"],
    }


def report(res: dict) -> str:
    T = res["T"]
    rows = []
    for k in T:
        extra = ""
        if k == "newton":
            extra = f"{res['newton_iters']:.1f} Newton it. on average"
        elif "warm" in k:
            key = "full" if "full" in k else "sym"
            frac, car = res["warm_accepted"].get(key, 0.0), res.get("carried", {}).get(key, 0.0)
            extra = (
                f"verdict carried over at {100 * car:.0f}% of states; warm-accepted at {100 * frac:.0f}% of the rest"
            )
        rows.append([k, fmt_time(T[k]), f"{T[k] / T['newton']:.2f}", extra])
    return (
        f"N = {res['N']} (n = {res['n']} unknowns), {res['n_states']} sweep states, {res['rounds']} "
        f"interleaved passes (medians, per state):\n"
        + table(["per state", "median", "/ Newton", ""], rows)
        + f"\nlabel warm / Newton = {res['ratio']:.2f} (target <= 1: {'met' if res['ratio'] <= 1 else 'NOT met'});"
        f" cold / Newton = {res['ratio_cold']:.2f}"
    )


def main(argv: list[str] | None = None) -> int:
    return main_for(__doc__, measure, report, 5, argv)


if __name__ == "__main__":
    sys.exit(main())
