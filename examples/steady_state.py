"""A constricted one-cell state and its linear stability (Fig. 2: K'' = 0, P = 0.01).

    python examples/steady_state.py            # the paper's N = 1000, F = 1
    python examples/steady_state.py --N 128      # F = N P / 10 = 0.128

The steady state is relaxed from the circle of Eq. (3) by CVODE and polished by KINSOL.
In the mirror-symmetric unknowns (the paper's states) it is stable; in the full space the
two fixed-direction forces make a torque and the state is unstable to rigid rotation.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

from ringchain_ida import Constraints, Problem, ring_chain, steady_state
from ringchain_ida.solvers.stability import stability


def main(argv: Sequence[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--N", type=int, default=1000, help="number of particles (divisible by 4)")
    ap.add_argument(
        "--F",
        type=float,
        default=None,
        help="constriction force (default N P / 10: F = 1 at the paper's N = 1000, P = 0.01)",
    )
    ap.add_argument("--P", type=float, default=0.01)
    args = ap.parse_args(argv)
    F = args.F if args.F is not None else args.N * args.P / 10
    model = ring_chain(N=args.N, K=64.0, P=args.P, F=F)
    s = steady_state(model)
    sym = stability(s.problem, s.r).summary()
    full = stability(Problem(model, Constraints(symmetry="none")), s.r).summary()
    print(f"N = {model.N}, F = {F:.6g}: neck radius X = {s.X:.6f} (circle R = {model.circle_radius:.6f})")
    print(
        f"residual {s.residual:.2e} x force scale, {s.stats()['relax_steps']} CVODE steps, "
        f"{s.stats()['newton_iters']} Newton iterations"
    )
    print(f"symmetric unknowns: stable = {sym['stable']}, leading eigenvalue {sym['leading_eigenvalue']:.3e}")
    print(f"full space:         stable = {full['stable']}, leading eigenvalue {full['leading_eigenvalue']:.3e}")
    return {"X": s.X, "R": model.circle_radius, "residual": s.residual, "symmetric": sym, "full": full}


if __name__ == "__main__":
    main()
