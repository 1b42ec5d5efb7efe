"""Prototype (round 6, measured, not adopted): CVODE through sundials4py with the analytic band Jacobian.

``relax`` runs CVODE through scikit-sundae with SuperLU on the analytic sparse Jacobian (its band
solver with a user Jacobian would allocate a dense n x n array), or with SUNDIALS' band LU on a
difference-quotient Jacobian at large n.  This prototype drives the same CVODE (BDF, relax's
tolerances) through sundials4py, as ``solvers/polish.py`` drives KINSOL: a SUNBandMatrix, the band
LU, and ``Problem.jac_into`` writing the analytic Jacobian straight into band storage.  Cases, each
from F = 0.98 and from the circle (N = 1000, quarter unknowns), medians of interleaved rounds:

* CVODE alone (no root functions) to relax's end time: scikit-sundae sparse, scikit-sundae band DQ,
  scikit-sundae band with the analytic Jacobian through its dense ``jacfn`` array (O(n^2): small n only),
  the prototype; against scipy's BDF at the same criterion (``steady_state.scipy_bdf``);
* the prototype with one steady-state root function (max|dy/dt| / force_scale - tol, one
  right-hand side per call), beside ``relax`` itself.

Printed with each start: the steps of relax and of the prototype and how far apart their end states are.

    python benchmarks/cvode_band.py            # N = 1000, 7 rounds, ~10 s
    python benchmarks/cvode_band.py --quick    # N = 64 (test suite)
"""

from __future__ import annotations

import argparse
import sys

import _common  # noqa: F401 - first: single-thread BLAS and OpenMP before numpy loads
import numpy as np
from _common import fmt_time, interleaved, machine_line, med, nearby_states, table
from steady_state import STEADY_TOL, cvode_alone, scipy_bdf
from sundials4py import core, cvodes

from ringchain_ida import Problem
from ringchain_ida.solvers.polish import band_index
from ringchain_ida.solvers.relax import relax


class BandCVODE:
    """CVODE (BDF) through sundials4py on ``problem`` with the analytic Jacobian in SUNDIALS band storage."""

    def __init__(self, problem: Problem, rtol: float = 1e-8, max_steps: int = 200_000, steady: bool = False) -> None:
        self.problem, self.rtol, self.max_steps, self.steady = problem, rtol, max_steps, steady
        self.atol = rtol * problem.model.length_scale  # relax's default
        n = problem.dofs.n
        flag, self.ctx = core.SUNContext_Create(core.SUN_COMM_NULL)
        if flag:
            raise RuntimeError("SUNContext_Create failed")
        core.SUNContext_ClearErrHandlers(self.ctx)
        self.y = core.N_VNew_Serial(n, self.ctx)
        ml, mu = problem.bandwidths()
        self.A = core.SUNBandMatrix(n, mu, ml, self.ctx)
        self.LS = core.SUNLinSol_Band(self.y, self.A, self.ctx)
        self.band_index = band_index(problem.pattern, self.A)  # as NewtonPolisher's
        self.scratch = np.empty(n)
        self.threshold = STEADY_TOL * problem.model.force_scale
        self.nfev = self.njev = 0

        def rhs(t, yv, ydv, _):
            self.nfev += 1
            problem.rhs_into(core.N_VGetArrayPointer(yv), core.N_VGetArrayPointer(ydv))
            return 0

        def jac(t, yv, fyv, J, _ud, _t1, _t2, _t3):
            self.njev += 1
            problem.jac_into(core.N_VGetArrayPointer(yv), core.SUNBandMatrix_Data(J), self.band_index)
            return 0

        def root(t, yv, gout, _):
            problem.rhs_into(core.N_VGetArrayPointer(yv), self.scratch)
            gout[0] = np.max(np.abs(self.scratch)) - self.threshold
            return 0

        self._fns = (rhs, jac, root)
        self.view = cvodes.CVodeCreate(cvodes.CV_BDF, self.ctx)
        self.mem = self.view.get()

    def run(self, y0: np.ndarray, t_end: float = 1e9, t_max: float = 1e9) -> tuple[int, np.ndarray, float]:
        """(steps, y, t): one step toward t_max (as relax starts), then normal mode to t_end or the root."""
        rhs, jac, root = self._fns
        core.N_VGetArrayPointer(self.y)[:] = y0
        m = self.mem
        for name, flag in (
            ("CVodeInit", cvodes.CVodeInit(m, rhs, 0.0, self.y)),
            ("CVodeSStolerances", cvodes.CVodeSStolerances(m, self.rtol, self.atol)),
            ("CVodeSetLinearSolver", cvodes.CVodeSetLinearSolver(m, self.LS, self.A)),
            ("CVodeSetJacFn", cvodes.CVodeSetJacFn(m, jac)),
            ("CVodeSetMaxNumSteps", cvodes.CVodeSetMaxNumSteps(m, self.max_steps)),
            ("CVodeRootInit", cvodes.CVodeRootInit(m, 1, root) if self.steady else 0),
        ):
            if flag < 0:
                raise RuntimeError(f"{name} failed: {flag}")
        t = 0.0
        for tout, task in ((t_max, cvodes.CV_ONE_STEP), (t_end, cvodes.CV_NORMAL)):
            flag, t = cvodes.CVode(m, tout, self.y, task)
            if flag < 0:
                raise RuntimeError(f"CVode failed: {flag}")
            if flag == cvodes.CV_ROOT_RETURN:
                break
        _, steps = cvodes.CVodeGetNumSteps(m)
        return int(steps), core.N_VGetArrayPointer(self.y).copy(), float(t)


def sksundae_band_analytic(problem: Problem, y0: np.ndarray, t_end: float):
    """scikit-sundae's band solver with the analytic Jacobian: its ``jacfn`` gets the dense n x n array of
    the trap (O(n^2) memory), filled here on the pattern; otherwise ``cvode_alone`` (relax's settings)."""
    pat, n = problem.pattern, problem.dofs.n
    rows, cols = pat.indices, np.repeat(np.arange(n), np.diff(pat.indptr))

    def jacfn(t, y, yp, JJ):
        JJ[rows, cols] = problem.jac(y)

    return cvode_alone(problem, y0, "band", t_end, jacfn=jacfn)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--N", type=int, default=1000)
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--quick", action="store_true", help="N = 64, 2 rounds (test suite)")
    a = ap.parse_args(argv)
    if a.quick:
        a.N, a.rounds = 64, 2
    print(machine_line())
    m1, _, r098, rcirc = nearby_states(a.N, 10.0 / a.N)
    p = Problem(m1)
    print(f"N = {a.N}, n = {p.dofs.n} (quarter), bandwidths {p.bandwidths()}, criterion {STEADY_TOL:g} x force_scale\n")
    cases, facts = {}, []
    for s, r in (("F=0.98", r098), ("circle", rcirc)):
        y0 = p.free(r)
        rr = relax(p, y0, tol=STEADY_TOL, linsolver="sparse", t_max=1e9)
        alone, stop = BandCVODE(p), BandCVODE(p, steady=True)
        n_alone, y_alone, _ = alone.run(y0, rr.t)
        n_stop, y_stop, t_stop = stop.run(y0)
        facts.append(
            [
                s,
                f"{rr.stats['steps']} / {n_alone} / {n_stop}",
                f"{np.max(np.abs(y_alone - rr.y)):.1e}",
                f"{t_stop:.6g} / {rr.t:.6g}",
                f"{np.max(np.abs(y_stop - rr.y)):.1e}",
            ]
        )
        cases[f"{s}|scikit-sundae sparse (SuperLU), alone"] = lambda y0=y0, t=rr.t: cvode_alone(p, y0, "sparse", t)
        cases[f"{s}|scikit-sundae band DQ, alone"] = lambda y0=y0, t=rr.t: cvode_alone(p, y0, "band", t)
        cases[f"{s}|scikit-sundae band analytic (dense jacfn array), alone"] = lambda y0=y0, t=rr.t: (
            sksundae_band_analytic(p, y0, t)
        )
        cases[f"{s}|sundials4py band analytic, alone"] = lambda y0=y0, t=rr.t, c=alone: c.run(y0, t)
        cases[f"{s}|sundials4py band analytic + steady root fn"] = lambda y0=y0, c=stop: c.run(y0)
        cases[f"{s}|relax (as shipped: sparse, its root functions)"] = lambda y0=y0: relax(
            p, y0, tol=STEADY_TOL, linsolver="sparse", t_max=1e9
        )
        cases[f"{s}|scipy BDF (baseline)"] = lambda y0=y0: scipy_bdf(p, y0)
    print(
        table(
            [
                "start",
                "steps: relax / prototype alone / with root fn",
                "max|y - relax y| (alone)",
                "t: root fn / relax",
                "max|y - relax y| (root fn)",
            ],
            facts,
        )
    )
    times = interleaved(cases, a.rounds)
    rows = []
    for k, v in times.items():
        s, what = k.split("|")
        bdf = med(times[f"{s}|scipy BDF (baseline)"])
        rows.append([s, what, fmt_time(med(v)), f"{bdf / med(v):.2f}"])
    print()
    print(table(["start", "CVODE", "median", "scipy BDF / this"], rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
