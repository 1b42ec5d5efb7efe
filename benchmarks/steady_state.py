"""Benchmark 1 (issues 6, Performance II): one steady state from a nearby state, against the floor and the baselines.

The F = 1.0 steady state at N = 1000, K = 64, P = 0.01 (planar) is computed from the
F = 0.98 steady state and from the circle, on the symmetric unknowns (quarter) and,
for relaxation only, on the full ring (``symmetry='none'``; Newton is singular there
because of the zero modes).  Every relaxation stops at the same criterion,
max|dy/dt| <= 1e-7 x force_scale.  All cases are timed interleaved in one process;
the table shows medians.  The floor is one SUNDIALS band LU + solve of the n x n
Jacobian (SUNLinSol_Band, SUNLinSolSetup + SUNLinSolSolve) times Newton's iterations.
The relaxation's floor is CVODE alone (the same steps, no root functions: no contact
events, no per-step steady test) to the relaxation's end time.
Targets (Performance II): Newton <= 3 x the floor; CVODE relaxation >= 10 x scipy's BDF at the
same stopping criterion.

    python benchmarks/steady_state.py            # N = 1000, about 1.5 minutes
    python benchmarks/steady_state.py --quick    # tiny, for the test suite
    python benchmarks/steady_state.py --prototypes   # also model-code prototypes for relax
"""

from __future__ import annotations

import argparse
import math
import sys
import time
import warnings
from collections import defaultdict
from collections.abc import Callable

import _common  # noqa: F401 - first: single-thread BLAS and OpenMP before numpy loads
import numpy as np
import scipy.sparse.linalg as spla
from _common import Clock, fmt_time, interleaved, machine_line, med, nearby_states, table
from scipy.integrate import solve_ivp
from sksundae.cvode import CVODE
from sundials4py import core, kinsol

from ringchain_ida import Constraints, Problem, SteadySolver
from ringchain_ida.solvers.polish import NewtonPolisher, band_index
from ringchain_ida.solvers.relax import cvode_setup, relax

STEADY_TOL = 1e-7  # max|dy/dt| / force_scale, the relaxation criterion of every method
TARGETS: dict[str, tuple[float, float, float, bool]] = {}  # name -> (measured, baseline, ratio, met), for targets.py


# --- the floor: one band LU + solve ------------------------------------------------
class BandLU:
    """A SUNDIALS band matrix filled from the analytic Jacobian, with its band linear solver."""

    def __init__(self, problem: Problem, y: np.ndarray) -> None:
        n = problem.dofs.n
        ml, mu = problem.dofs.bandwidths()
        _, self.ctx = core.SUNContext_Create(core.SUN_COMM_NULL)
        self.x = core.N_VNew_Serial(n, self.ctx)
        self.b = core.N_VNew_Serial(n, self.ctx)
        self.A = core.SUNBandMatrix(n, mu, ml, self.ctx)
        self.LS = core.SUNLinSol_Band(self.x, self.A, self.ctx)
        core.SUNLinSolInitialize(self.LS)
        self.data = core.SUNBandMatrix_Data(self.A)
        self.jac_band = np.zeros_like(self.data)
        self.jac_band[band_index(problem.dofs.pattern, self.A)] = problem.jac(y)
        self.rhs = problem.rhs(y)
        self.J = problem.jac_matrix(y)

    def lu_solve(self) -> None:
        """Refill the band storage (a memcpy), factor, solve."""
        self.data[:] = self.jac_band
        if core.SUNLinSolSetup(self.LS, self.A):
            raise RuntimeError("SUNLinSolSetup failed")
        core.N_VGetArrayPointer(self.b)[:] = self.rhs
        if core.SUNLinSolSolve(self.LS, self.A, self.x, self.b, 0.0):
            raise RuntimeError("SUNLinSolSolve failed")

    def check(self) -> float:
        """Relative residual of the last solve."""
        x = core.N_VGetArrayPointer(self.x)
        return float(np.abs(self.J @ x - self.rhs).max() / max(np.abs(self.rhs).max(), 1e-300))


# --- Newton with timed callbacks ------------------------------------------------------
class TimedProblem:
    """A Problem proxy that accumulates the time spent in rhs, jac and residual."""

    def __init__(self, problem: Problem) -> None:
        self._p = problem
        self.t: dict[str, float] = defaultdict(float)

    def __getattr__(self, name: str):
        return getattr(self._p, name)

    def _timed(self, key: str, fn: Callable[[np.ndarray], object], y: np.ndarray):
        t0 = time.perf_counter()
        out = fn(y)
        self.t[key] += time.perf_counter() - t0
        return out

    def rhs(self, y: np.ndarray) -> np.ndarray:
        return self._timed("rhs", self._p.rhs, y)

    def rhs_into(self, y: np.ndarray, out: np.ndarray) -> None:
        self._timed("rhs", lambda v: self._p.rhs_into(v, out), y)

    def jac(self, y: np.ndarray) -> np.ndarray:
        return self._timed("jac", self._p.jac, y)

    def jac_into(self, y: np.ndarray, out: np.ndarray, dest: np.ndarray) -> None:
        self._timed("jac", lambda v: self._p.jac_into(v, out, dest), y)

    def residual(self, y: np.ndarray) -> float:
        return self._timed("residual", self._p.residual, y)


def timed_polisher(problem: Problem) -> tuple[NewtonPolisher, TimedProblem]:
    """A NewtonPolisher whose rhs/jac calls and whole Jacobian callback are timed."""
    pol = NewtonPolisher(problem)
    tp = TimedProblem(problem)
    pol.problem = tp  # the callbacks look up self.problem at call time
    inner = pol._jacfn

    def jacfn(*args):
        t0, j0 = time.perf_counter(), tp.t["jac"]
        out = inner(*args)
        tp.t["jac_callback"] += time.perf_counter() - t0
        tp.t["jac_in_callback"] += tp.t["jac"] - j0
        return out

    pol._timed_jacfn = jacfn  # keep alive
    if kinsol.KINSetJacFn(pol.mem, jacfn) < 0:
        raise RuntimeError("KINSetJacFn failed")
    return pol, tp


def newton_split(problem: Problem, y0: np.ndarray, rounds: int) -> dict[str, float]:
    """Medians of Newton's wall time split into Python callbacks and the rest (SUNDIALS)."""
    pol, tp = timed_polisher(problem)
    parts: dict[str, list[float]] = defaultdict(list)
    for _ in range(rounds):
        tp.t.clear()
        t0 = time.perf_counter()
        pol.solve(y0)
        total = time.perf_counter() - t0
        fill = tp.t["jac_callback"] - tp.t["jac_in_callback"]
        parts["total"].append(total)
        parts["rhs (sysfn and the extra step)"].append(tp.t["rhs"])
        parts["jac (Problem.jac_into, straight into the band)"].append(tp.t["jac"])
        parts["glue of jacfn"].append(fill)
        parts["residual checks (outside KINSOL)"].append(tp.t["residual"])
        parts["SUNDIALS (KINSOL, band LU) + other glue"].append(
            total - tp.t["rhs"] - tp.t["jac"] - fill - tp.t["residual"]
        )
    return {k: med(v) for k, v in parts.items()}


# --- baselines -------------------------------------------------------------------------
def scipy_bdf(problem: Problem, y0: np.ndarray, rtol: float = 1e-8):
    """scipy solve_ivp BDF with the sparse analytic Jacobian, stopped by a terminal event."""
    thr = STEADY_TOL * problem.model.force_scale

    def steady(t: float, y: np.ndarray) -> float:
        return float(np.max(np.abs(problem.rhs(y)))) - thr

    steady.terminal = True
    steady.direction = -1
    return solve_ivp(
        lambda t, y: problem.rhs(y),
        (0.0, 1e12),
        y0,
        method="BDF",
        jac=lambda t, y: problem.jac_matrix(y),
        rtol=rtol,
        atol=rtol * problem.model.circle_radius,
        events=steady,
    )


def cvode_alone(
    problem: Problem, y0: np.ndarray, linsolver: str, t_end: float, t_max: float = 1e9, jacfn: Callable | None = None
):
    """CVODE with relax's settings but no root functions, to relax's end time: relax's floor (C + rhs + jac).

    The same internal steps as ``relax(..., t_max=t_max)``: its first call is one step toward t_max.
    ``jacfn``: a scikit-sundae Jacobian function to use instead of relax's (e.g. with the band solver).
    """
    rhsfn, opts = cvode_setup(problem, rtol=1e-8, atol=None, linsolver=linsolver, max_steps=200_000)
    if jacfn is not None:
        opts["jacfn"] = jacfn
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        solver = CVODE(rhsfn, **opts)
    solver.init_step(0.0, y0)
    solver.step(t_max, method="onestep")
    return solver.step(t_end, method="normal")


# --- prototypes of changes in the model code (measured here, not adopted) --------------------
def fused_rhs(problem: Problem) -> Callable[[np.ndarray], np.ndarray]:
    """Problem.rhs as one compiled call (gather r = A y + b, chain forces, reduction to the unknowns).

    A prototype of a leaner right-hand side (the model's kernels, called from one numba function
    instead of three Python-level steps); only for a chain without links, shares or bending.
    """
    from numba import njit

    from ringchain_ida.model import kernels

    @njit(cache=False)
    def run(b, sign_of, gather, y, rows, K, P, K2, F, twist, sign, pick, out):
        r = kernels.gather_state(b, sign_of, gather, y).reshape(-1, 3)
        f = kernels.chain_forces(r, rows, K, P, K2, F, twist, sign).reshape(-1)
        for k in range(pick.shape[0]):
            out[k] = f[pick[k]]

    d, m = problem.dofs, problem.model
    assert problem.links is None and d.share_k.size == 0 and not m.kappa
    rows, sign = m._kernel_args(d.particles)
    pick = np.asarray(d.rows if d.particles.size == d.N else d.local, np.int64)
    consts = (float(m.K), float(m.P), float(m.K2), float(m.F), bool(m.TWISTED_PRESSURE), sign, pick)

    def rhs(y: np.ndarray) -> np.ndarray:
        out = np.empty(d.n)
        run(d.b, d.sign_of, d._st["gather"], np.asarray(y, float), rows, *consts, out)
        return out

    return rhs


def prototypes(problems: dict[str, Problem], starts: dict[str, np.ndarray], rounds: int) -> str:
    """relax with (a) the fused rhs, (b) no per-step topology check (full ring): medians, same process."""
    from ringchain_ida.model import planar

    cases: dict[str, Callable[[], object]] = {}
    for sym, p in problems.items():
        fast = Problem(p.model, p.constraints)
        fast.rhs = fused_rhs(fast)
        for s, r in starts.items():
            y0 = p.free(r)
            a, b = relax(p, y0, tol=STEADY_TOL), relax(fast, y0, tol=STEADY_TOL)
            assert a.t == b.t and np.array_equal(a.y, b.y), "the fused rhs changes the trajectory"
            cases[f"{sym}|{s}|relax"] = lambda p=p, y0=y0: relax(p, y0, tol=STEADY_TOL)
            cases[f"{sym}|{s}|fused rhs"] = lambda p=fast, y0=y0: relax(p, y0, tol=STEADY_TOL)
            if sym == "none":

                def unchecked(p=p, y0=y0):
                    check = planar.PairMeeting.topology_error
                    planar.PairMeeting.topology_error = lambda self, r: None
                    try:
                        return relax(p, y0, tol=STEADY_TOL)
                    finally:
                        planar.PairMeeting.topology_error = check

                cases[f"{sym}|{s}|no topology check"] = unchecked
    times = interleaved(cases, rounds)
    rows = []
    for k, v in times.items():
        sym, s, what = k.split("|")
        if what != "relax":
            base = times[f"{sym}|{s}|relax"]
            ratio = med([x / y for x, y in zip(base, v, strict=True)])
            rows.append([sym, s, what, fmt_time(med(base)), fmt_time(med(v)), f"{ratio:.2f}"])
    return table(["unknowns", "start", "prototype", "relax", "with it", "relax / with it"], rows)


def lambda_max(problem: Problem, ys: list[np.ndarray]) -> float:
    """|most negative eigenvalue| of the Jacobian (ARPACK), max over the given states."""
    out = 0.0
    for y in ys:
        J = problem.jac_matrix(y)
        if J.shape[0] <= 200:
            lam = np.linalg.eigvals(J.toarray())
        else:
            lam = spla.eigs(J, k=1, which="LM", ncv=min(40, J.shape[0] - 1), tol=1e-8, return_eigenvectors=False)
        out = max(out, float(np.max(np.abs(lam))))
    return out


def euler(problem: Problem, y0: np.ndarray, dt: float, max_steps: int) -> tuple[int, float]:
    """Explicit Euler until max|dy/dt| <= STEADY_TOL x force_scale; (steps, final residual)."""
    thr = STEADY_TOL * problem.model.force_scale
    y = np.array(y0, float)
    rhs = problem.rhs
    for k in range(max_steps):
        f = rhs(y)
        if np.max(np.abs(f)) <= thr:
            return k, problem.residual(y)
        y += dt * f
    return max_steps, problem.residual(y)


def euler_block(problem: Problem, y0: np.ndarray, dt: float, steps: int) -> Callable[[], None]:
    """A fixed number of Euler steps (with the same per-step criterion check), for timing."""
    thr = STEADY_TOL * problem.model.force_scale

    def run() -> None:
        y = np.array(y0, float)
        for _ in range(steps):
            f = problem.rhs(y)
            if np.max(np.abs(f)) <= thr:
                break
            y += dt * f

    return run


# --- main ------------------------------------------------------------------------------
def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--N", type=int, default=1000)
    ap.add_argument("--P", type=float, default=None, help="default 10/N (= 0.01 at N = 1000)")
    ap.add_argument("--rounds", type=int, default=11, help="interleaved repeats")
    ap.add_argument("--euler-block", type=int, default=2000, help="Euler steps per timed block")
    ap.add_argument(
        "--no-euler-full",
        action="store_true",
        help="do not run the headline Euler baseline to the end (extrapolate only)",
    )
    ap.add_argument("--no-euler", action="store_true", help="Euler: 50-step blocks, extrapolated only")
    ap.add_argument("--no-split", action="store_true", help="skip Newton's time split")
    ap.add_argument(
        "--prototypes", action="store_true", help="also time relax with model-code prototypes (fused rhs, no check)"
    )
    ap.add_argument("--quick", action="store_true", help="tiny size for the test suite")
    a = ap.parse_args(argv)
    if a.quick:
        a.N, a.rounds, a.euler_block = 64, 2, 200
    if a.no_euler:
        a.euler_block, a.no_euler_full = 50, True
    N = a.N
    P = a.P if a.P is not None else 10.0 / N
    clock = Clock()
    print(machine_line())
    m1, _, r098, rcirc = nearby_states(N, P)
    print(
        f"N = {N}, K = {m1.K}, P = {P:g}, F: 0.98 -> {m1.F}; criterion max|dy/dt| <= "
        f"{STEADY_TOL:g} x force_scale ({m1.force_scale:.4g}); {a.rounds} interleaved rounds\n"
    )

    problems = {"quarter": Problem(m1), "none": Problem(m1, Constraints(symmetry="none"))}
    starts = {"F=0.98": r098, "circle": rcirc}
    polisher = NewtonPolisher(problems["quarter"])
    cases: dict[str, Callable[[], object]] = {}
    info: dict[str, dict] = {}
    lus: dict[str, BandLU] = {}
    dts: dict[str, float] = {}
    for sym, p in problems.items():
        ys = {s: p.free(r) for s, r in starts.items()}
        y_end = p.free(SteadySolver().solve(m1, r098).r)
        dts[sym] = 0.9 * 2.0 / lambda_max(p, [*ys.values(), y_end])
        for s, y0 in ys.items():
            key = f"{sym}|{s}"
            if sym == "quarter":
                nr = polisher.solve(y0)
                info[key + "|newton"] = {"iters": nr.stats["newton_iters"], "res": nr.residual}
                cases[key + "|newton"] = lambda y0=y0: polisher.solve(y0)
                cases[key + "|newton+setup"] = lambda p=p, y0=y0: NewtonPolisher(p).solve(y0)
                cases[key + "|pipeline"] = lambda r=starts[s]: SteadySolver().solve(m1, r)
                st = SteadySolver().solve(m1, starts[s]).stats()
                info[key + "|pipeline"] = {"steps": st["relax_steps"], "iters": st["newton_iters"]}
                lus[key] = BandLU(p, y0)
                cases[key + "|floor"] = lus[key].lu_solve
            for ls in ("sparse", "band"):
                rr = relax(p, y0, tol=STEADY_TOL, linsolver=ls, t_max=1e9)
                assert rr.status == "steady", rr.status
                info[f"{key}|cvode {ls}"] = {"steps": rr.stats["steps"], "t": rr.t}
                cases[f"{key}|cvode {ls}"] = lambda p=p, y0=y0, ls=ls: relax(
                    p, y0, tol=STEADY_TOL, linsolver=ls, t_max=1e9
                )
                alone = cvode_alone(p, y0, ls, rr.t)
                assert alone.nfev == rr.stats["nfev"], (alone.nfev, rr.stats)  # the same steps
                info[f"{key}|cvode {ls} alone"] = {"steps": rr.stats["steps"], "t": rr.t}
                cases[f"{key}|cvode {ls} alone"] = lambda p=p, y0=y0, ls=ls, t=rr.t: cvode_alone(p, y0, ls, t)
            sol = scipy_bdf(p, y0)
            assert sol.status == 1, sol.message
            t_ev = float(sol.t_events[0][0])
            info[f"{key}|scipy BDF"] = {"steps": len(sol.t) - 1, "t": t_ev}
            cases[f"{key}|scipy BDF"] = lambda p=p, y0=y0: scipy_bdf(p, y0)
            est = math.ceil(t_ev / dts[sym])
            info[f"{key}|euler"] = {"steps_est": est}
            cases[f"{key}|euler block"] = euler_block(p, y0, dts[sym], min(a.euler_block, est))
    number = {k: 200 for k in cases if k.endswith("|floor")}
    number.update({k: 5 for k in cases if k.rsplit("|", 1)[1] in ("newton", "newton+setup")})
    times = interleaved(cases, a.rounds, number)
    T = {k: med(v) for k, v in times.items()}
    for k, lu in lus.items():
        info[k + "|floor"] = {"relres": lu.check()}

    # Euler: per-step median x step count; the headline case also run once to the end.
    euler_once: dict[str, tuple[float, int, float]] = {}
    for key in ("quarter|F=0.98",):
        if a.no_euler_full:
            break
        t0 = time.perf_counter()
        steps, res = euler(
            problems["quarter"], problems["quarter"].free(r098), dts["quarter"], 10 * info[key + "|euler"]["steps_est"]
        )
        euler_once[key] = (time.perf_counter() - t0, steps, res)
    for key in [f"{s}|{t}" for s in problems for t in starts]:
        blk = min(a.euler_block, info[key + "|euler"]["steps_est"])
        per_step = T[key + "|euler block"] / max(blk, 1)
        info[key + "|euler"]["per_step"] = per_step
        T[key + "|euler"] = per_step * info[key + "|euler"]["steps_est"]

    # --- table --------------------------------------------------------------------
    rows = []
    for sym in problems:
        n = problems[sym].dofs.n
        for s in starts:
            key = f"{sym}|{s}"
            ref_new = T.get(f"quarter|{s}|newton")
            methods = (["newton", "newton+setup", "pipeline"] if sym == "quarter" else []) + [
                "cvode sparse",
                "cvode sparse alone",
                "cvode band",
                "cvode band alone",
                "scipy BDF",
                "euler",
            ]
            for m in methods:
                k = f"{key}|{m}"
                d = info.get(k, {})
                work = (
                    f"{d['iters']} Newton it."
                    if "iters" in d and "steps" not in d
                    else f"{d['steps']} steps + {d['iters']} Newton it."
                    if "iters" in d
                    else f"{d['steps']} steps"
                    if "steps" in d
                    else ""
                )
                label = {
                    "newton": "KINSOL Newton (reused polisher)",
                    "newton+setup": "KINSOL Newton incl. NewtonPolisher()",
                    "pipeline": "SteadySolver().solve (CVODE + KINSOL)",
                    "cvode sparse": "CVODE relax, sparse (analytic J)",
                    "cvode sparse alone": "  CVODE alone, no root fns (floor)",
                    "cvode band": "CVODE relax, band (DQ J)",
                    "cvode band alone": "  CVODE alone, no root fns (floor)",
                    "scipy BDF": "scipy solve_ivp BDF, sparse J, event",
                    "euler": "explicit Euler, dt = 0.9 x 2/abs(lam_max)",
                }[m]
                if m == "euler":
                    e = info[k]
                    work = f"{e['steps_est']} steps (est.), {e['per_step'] * 1e6:.0f} us/step"
                    label += " (extrapolated)"
                rows.append(
                    [f"{sym} (n={n})", s, label, fmt_time(T[k]), work, f"{T[k] / ref_new:.3g}" if ref_new else ""]
                )
            if sym == "quarter":
                it = info[key + "|newton"]["iters"]
                rows.append(
                    [
                        f"{sym} (n={n})",
                        s,
                        f"floor: band LU+solve x {it} Newton it.",
                        fmt_time(T[key + "|floor"] * it),
                        f"{T[key + '|floor'] * 1e6:.1f} us per LU+solve",
                        f"{T[key + '|floor'] * it / ref_new:.3g}",
                    ]
                )
    print(table(["unknowns", "start", "method", "median", "work", "/ Newton"], rows))
    for key, (tw, steps, res) in euler_once.items():
        est = info[key + "|euler"]["steps_est"]
        print(
            f"\nEuler {key.replace('|', ', ')} run once to the end: {tw:.1f} s, {steps} steps "
            f"(estimate t_event/dt = {est}, ratio {steps / est:.3f}), final residual {res:.2e}; "
            f"extrapolated {T[key + '|euler']:.1f} s"
        )

    # --- ratios and targets ---------------------------------------------------------
    print("\nRatios (same run):")
    tr: list[list[object]] = []
    for s in starts:
        q = f"quarter|{s}"
        it = info[q + "|newton"]["iters"]
        fl = T[q + "|floor"] * it
        e_key = q + "|euler"
        e_time = euler_once[q][0] if q in euler_once else T[e_key]
        r = T[q + "|newton"] / fl
        TARGETS[f"newton/floor {s}"] = (T[q + "|newton"], fl, r, r <= 3)
        tr.append([s, "Newton / floor", f"{r:.1f}", "<= 3", "met" if r <= 3 else "NOT met"])
        for ls in ("sparse", "band"):
            r = T[q + "|scipy BDF"] / T[q + f"|cvode {ls}"]
            if ls == "sparse":
                TARGETS[f"BDF/CVODE {s}"] = (T[q + "|cvode sparse"], T[q + "|scipy BDF"], r, r >= 10)
            tr.append([s, f"scipy BDF / CVODE relax ({ls})", f"{r:.3g}", ">= 10", "met" if r >= 10 else "NOT met"])
            r = T[q + "|scipy BDF"] / T[q + f"|cvode {ls} alone"]
            tr.append([s, f"  scipy BDF / CVODE alone ({ls}): the floor", f"{r:.3g}", "", ""])
        for ours, name in ((q + "|newton", "Newton"), (q + "|pipeline", "pipeline")):
            r = T[q + "|scipy BDF"] / T[ours]
            tr.append([s, f"scipy BDF / {name}", f"{r:.3g}", "", ""])
        for ours, name in ((q + "|newton", "Newton"), (q + "|pipeline", "pipeline")):
            r = e_time / T[ours]
            tr.append([s, f"Euler / {name}", f"{r:.3g}", "", ""])
        f_ = f"none|{s}"
        tr.append(
            [s, "full ring: scipy BDF / CVODE sparse", f"{T[f_ + '|scipy BDF'] / T[f_ + '|cvode sparse']:.3g}", "", ""]
        )
        tr.append([s, "full ring: Euler / CVODE sparse", f"{T[f_ + '|euler'] / T[f_ + '|cvode sparse']:.3g}", "", ""])
    print(table(["start", "ratio", "value", "target", ""], tr))

    print("\nNewton time split (quarter, medians; Python callbacks timed inside KINSOL):")
    for s in [] if a.no_split else starts:
        y0 = problems["quarter"].free(starts[s])
        sp_ = newton_split(problems["quarter"], y0, max(a.rounds, 5) * 3)
        tot = sp_["total"]
        rows = [[k, fmt_time(v), f"{100 * v / tot:.0f}%"] for k, v in sp_.items()]
        py = sum(v for k, v in sp_.items() if k not in ("total", "SUNDIALS (KINSOL, band LU) + other glue"))
        rows.append(["Python callbacks + checks (sum)", fmt_time(py), f"{100 * py / tot:.0f}%"])
        print(f"start {s} ({info['quarter|' + s + '|newton']['iters']} Newton it.):")
        print(table(["part", "median", "share"], rows))
    if a.prototypes:
        print("\nPrototypes of model-code changes (relax, sparse; ratios of interleaved runs, medians):")
        print(prototypes(problems, starts, a.rounds))
    print("\n" + clock.line())
    return 0


if __name__ == "__main__":
    sys.exit(main())
