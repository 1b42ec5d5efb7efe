"""The exact critical forces of the splitting instability via the fixed-X condition (Fig. 3).

    python examples/fold.py              # N = 1000: fold 1.689186, release 1.601528
    python examples/fold.py --N 128

Under x_1 = -x_{N/2+1} = X the stationary states are the zeros of v = dx_1/dt; for F the
branch is F*(X) = v(X, F = 0).  Its maximum is the fold (the one-cell state's upper critical
F, where it splits), and v(0, F) = 0 is where the held two-cell state is released (the lower
critical F), which equals the closed form P (cot(2 pi/N) + 1).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

import numpy as np

from ringchain_ida import SteadySolver, ring_chain
from ringchain_ida.experiments.fixed_x import FixedXScanner
from ringchain_ida.experiments.states import start_state
from ringchain_ida.model import theory


def main(argv: Sequence[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--N", type=int, default=1000, help="number of particles (divisible by 4)")
    ap.add_argument("--P", type=float, default=0.01)
    ap.add_argument("--points", type=int, default=30, help="X points of the branch scan")
    args = ap.parse_args(argv)
    model = ring_chain(N=args.N, K=64.0, P=args.P)
    solver = SteadySolver()
    r0, constraints = start_state(model, solver, "quarter")  # the circle and its constraints
    scanner = FixedXScanner(model, "F", constraints, solver, r0)
    R = model.circle_radius
    Xs = np.linspace(0.95 * R, 0.01 * R, args.points)
    bracket = (0.0, 4.0 * model.force_scale)
    Fs = scanner.branch(Xs, bracket)  # F*(X): stationary F at each neck radius
    X_fold, F_fold = scanner.fold(Xs, Fs, bracket)
    F_release = scanner.release(bracket)
    closed = theory.release_force_estimate(model.N, model.P)
    print(f"N = {model.N}, P = {model.P}: circle R = {R:.6f}, N P / (2 pi) = {model.N * model.P / (2 * np.pi):.6f}")
    print(f"fold (upper critical F):      F = {F_fold:.6f} at X = {X_fold:.6f}")
    print(f"release (lower critical F):   F = {F_release:.6f}  (closed form P (cot(2 pi/N) + 1) = {closed:.6f})")
    print(f"hysteresis width:             {F_fold - F_release:.6f}")
    return {
        "F_fold": F_fold,
        "X_fold": X_fold,
        "F_release": F_release,
        "release_theory": closed,
        "branch": np.column_stack([Xs, Fs]),
    }


if __name__ == "__main__":
    main()
