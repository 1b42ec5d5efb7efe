"""A quasi-static hysteresis loop of the ring constriction (Fig. 2b): F up past the split, and back.

    python examples/sweep.py            # N = 1000: splits after F = 1.685, re-merges at F = 1.600
    python examples/sweep.py --N 128

F is stepped by 0.005 x (N P / 10) (the paper's 0.005 at N = 1000, P = 0.01) from 0 to
1.2 F_c and back to 0.9 F_c, F_c = N P / (2 pi) of Eq. (5); at each step the
previous state relaxes by the dynamics (contact and release included) and is polished.  The
grid values of the jumps lie within one step of the exact critical forces of ``fold.py``.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence

from ringchain_ida import SteadySolver, ring_chain
from ringchain_ida.experiments.studies import sweep_study


def main(argv: Sequence[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--N", type=int, default=1000, help="number of particles (divisible by 4)")
    ap.add_argument("--P", type=float, default=0.01)
    ap.add_argument("--step", type=float, default=None, help="F step (default 0.0005 N P)")
    args = ap.parse_args(argv)
    model = ring_chain(N=args.N, K=64.0, P=args.P)
    Fc = model.N * model.P / (2 * math.pi)
    step = args.step if args.step is not None else 0.0005 * model.N * model.P
    stop, back = math.ceil(1.2 * Fc / step) * step, math.floor(0.9 * Fc / step) * step
    stop, back = round(stop, 12), round(back, 12)
    res = sweep_study(model, "F", 0.0, stop, step, back, SteadySolver(), "quarter").results
    print(
        f"N = {model.N}: F from 0 to {stop:.4g} and back to {back:.4g} in steps of {step:.4g} ({res['points']} "
        f"points, {res['newton_accepted']} by a verified Newton step)"
    )
    for j in res["jumps"]:
        print(
            f"  {j['kind']:8s} between F = {j['from']:.5g} and {j['to']:.5g}: X {j['X_before']:.4f} -> "
            f"{j['X_after']:.4f} ({j['leg']})"
        )
    print(f"upper critical F (last open point up): {res['upper_critical_F']}")
    print(f"lower critical F (first open point down): {res['lower_critical_F']}")
    return {"step": step, **res}


if __name__ == "__main__":
    main()
