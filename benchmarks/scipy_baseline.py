"""An independent scipy implementation of the panels of configs/fig6.yaml (the baseline of the fig6 target).

    python benchmarks/scipy_baseline.py [--out results.json] [--quick]

Only the package's public model code is reused: the model (``ring_chain(twist=True, ...)``:
forces, Jacobian blocks, pins, observables), ``Problem(model, Constraints(...))`` for the
reduced unknowns (``rhs``, ``jac_matrix``, ``full``/``free``).  Every solver is scipy's:

* Newton: ``scipy.sparse.linalg.spsolve`` on the analytic sparse Jacobian, backtracking
  (Armijo) line search, stop at max|G| <= 1e-10 x force scale (the package's tolerance) plus one
  more step (as the package's polisher: states converged to round-off keep Brent's root finding
  on v(X, phi0) from seeing noise);
* relaxation where Newton is not enough (the first state, jumps): ``solve_ivp(method="BDF")``
  with the sparse Jacobian and terminal events for the contact rule (gap = 0 on an open state,
  outward force = 0 on a held one) and for max|dy/dt| <= 1e-4 x force scale, then Newton;
* stability labels: ARPACK ``scipy.sparse.linalg.eigs`` in shift-invert mode (scipy's own
  SuperLU factorisation) at every labelled point, the symmetric unknowns and, where the package
  labels the full space, every mirror sector;
* roots and folds: ``brentq`` and bounded Brent (``minimize_scalar``) on the fixed-X pair force.

The panels and their numbers of points are those of configs/fig6.yaml: (a/b) fixed-X v(X) at
phi0 = 1.51, 1.88 on 31 X values from 2.1 to 0.01, the stationary branch phi0*(X) with
full-space labels, release and fold; (c) the hysteresis loop, phi0 1.5 -> 2.3 -> 1.3 in steps
of 0.01 (after a ramp 0 -> 1.5 in 0.05), labels on; (continuation) natural-parameter stepping in
phi0 up the stable branch (step 0.1, halved at each Newton failure) to the fold, the fold by
the fixed-X scan, the unstable branch as phi0*(X) from the fold to contact, the held branch by
natural stepping up to pi, labels on every point (69 points in all, as the package's
continuation), and X at phi0 = 1.88, 1.98 on both branches.  The results are printed as JSON
(compared against the package's summary by ``benchmarks/fig6.py``).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import scipy.sparse.linalg as spla  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402
from scipy.optimize import brentq, minimize_scalar  # noqa: E402

from ringchain_ida.model import ring_chain  # noqa: E402
from ringchain_ida.model.problem import Constraints, Problem  # noqa: E402

TOL = 1e-10  # Newton: max|G| <= TOL x force scale
RELAX_TOL = 1e-4  # relaxation hands over to Newton here (as the package's relax_tol)
STABLE_TOL = 1e-9  # unstable: leading rate > STABLE_TOL x rate scale


class NoConvergence(Exception):
    pass


# --- solvers --------------------------------------------------------------------------------
def newton(problem: Problem, y0: np.ndarray, maxit: int = 25) -> tuple[np.ndarray, int]:
    """Newton with spsolve and a backtracking line search; (y, iterations)."""
    tol = TOL * problem.model.force_scale
    y = np.array(y0, float)
    g = problem.rhs(y)
    ng = float(np.max(np.abs(g)))
    for it in range(maxit + 1):
        if ng <= tol:
            if it > 0:  # one more step: converged to round-off, so that Brent on v(X, p) sees a smooth function
                y1 = y + spla.spsolve(problem.jac_matrix(y), -g)
                g1 = problem.rhs(y1)
                if np.all(np.isfinite(g1)) and np.max(np.abs(g1)) <= ng:
                    return y1, it + 1
            return y, it
        if it == maxit or not np.isfinite(ng):
            break
        dy = spla.spsolve(problem.jac_matrix(y), -g)
        if not np.all(np.isfinite(dy)):
            break
        n2 = float(np.linalg.norm(g))
        alpha = 1.0
        for _ in range(12):
            y1 = y + alpha * dy
            g1 = problem.rhs(y1)
            if np.linalg.norm(g1) <= (1.0 - 1e-4 * alpha) * n2:
                break
            alpha *= 0.5
        else:
            break
        y, g = y1, g1
        ng = float(np.max(np.abs(g)))
    raise NoConvergence(f"Newton: max|G| = {ng:.3g} after {it} iterations")


def gap_event(problem: Problem, y0: np.ndarray):
    """The contact rule's event on this problem: gap (open) or outward force (held); None at fixed X.

    Started on the axis (just released) the gap is 0: only a crossing below -1e-9 length scales is
    a new contact (round-off in the first steps is not).
    """
    c, m = problem.constraints, problem.model
    if c.fixed_X is not None:
        return None
    if c.hold:

        def ev(t, y):
            return m.release_force(problem.full(y))

        ev.direction = 1.0
    else:
        shift = 1e-9 * m.length_scale if m.contact_gap(problem.full(y0)) <= 0.0 else 0.0

        def ev(t, y):
            return m.contact_gap(problem.full(y)) + shift

        ev.direction = -1.0
    ev.terminal = True
    return ev


def relax_bdf(problem: Problem, y0: np.ndarray, tol: float) -> tuple[str, np.ndarray]:
    """solve_ivp BDF until max|dy/dt| <= tol x force scale ('steady') or a contact/release event."""
    thr = tol * problem.model.force_scale

    def steady(t, y):
        return float(np.max(np.abs(problem.rhs(y)))) - thr

    steady.terminal, steady.direction = True, -1.0
    if steady(0.0, y0) <= 0:
        return "steady", np.array(y0, float)
    events = [steady]
    ev = gap_event(problem, y0)
    if ev is not None:
        events.append(ev)
    sol = solve_ivp(
        lambda t, y: problem.rhs(y),
        (0.0, 1e9),
        y0,
        method="BDF",
        jac=lambda t, y: problem.jac_matrix(y),
        rtol=1e-8,
        atol=1e-8 * problem.model.length_scale,
        events=events,
    )
    if sol.status != 1:
        raise NoConvergence(f"BDF: {sol.message}")
    if ev is not None and sol.t_events[1].size:
        return ("release" if problem.constraints.hold else "contact"), sol.y_events[1][0]
    return "steady", sol.y_events[0][0]


def violation(problem: Problem, r: np.ndarray) -> str | None:
    c, m = problem.constraints, problem.model
    if c.fixed_X is not None:
        return None
    if not c.hold and m.contact_gap(r) < 0:
        return "contact"
    if c.hold and m.release_force(r) > 0:
        return "release"
    return None


def onto_hold(model, c: Constraints, r: np.ndarray) -> np.ndarray:
    """r with the coordinates the hold pins set to their held values."""
    open_mask, _ = model.pins(c.with_(hold=False))
    held_mask, held_vals = model.pins(c.with_(hold=True))
    new = held_mask & ~open_mask
    out = np.array(r, float)
    out[new] = held_vals[new]
    return out


def steady(model, r0: np.ndarray, c: Constraints) -> tuple[np.ndarray, Problem]:
    """The steady state the dynamics reach from r0: BDF through contacts and releases, then Newton."""
    r = np.asarray(r0, float)
    released = False  # just released by the event: the outward force crossed 0 there, no contact is due
    for _ in range(20):
        problem = Problem(model, c)
        if violation(problem, r) == "release" or (
            not released
            and not c.hold
            and c.fixed_X is None
            and model.contact_gap(r) <= 0
            and model.release_force(r) <= 0
        ):
            c = c.with_(hold=not c.hold)
            if c.hold:
                r = onto_hold(model, c, r)
            continue
        tol = RELAX_TOL
        while True:
            status, y = relax_bdf(problem, problem.free(r), tol)
            r = problem.full(y)
            if status != "steady":
                break
            try:
                yn, _ = newton(problem, y)
            except NoConvergence:
                yn = None
            if yn is not None:
                rn = problem.full(yn)
                if violation(problem, rn) is None and label(problem, rn).stable:
                    return rn, problem
            if tol <= 1e-11:
                raise NoConvergence("relaxation stalls")
            tol *= 1e-2
        c = c.with_(hold=(status == "contact"))
        released = status == "release"
        if c.hold:
            r = onto_hold(model, c, r)
    raise NoConvergence("too many contact switches")


# --- labels: ARPACK at every point ------------------------------------------------------------
class Lab:
    def __init__(self, leading: float, leading_full: float | None, scale: float) -> None:
        self.leading, self.leading_full = leading, leading_full
        self.stable = leading <= STABLE_TOL * scale
        self.stable_full = None if leading_full is None else leading_full <= STABLE_TOL * scale


def _leading(problem: Problem, r: np.ndarray, k: int = 6) -> float:
    J = problem.jac_matrix_at(r).tocsc()
    n = J.shape[0]
    scale = problem.model.rate_scale
    v0 = np.random.default_rng(20261216).standard_normal(n)
    vals = spla.eigs(
        J,
        k=min(k + 2, n - 2),
        sigma=0.0137 * scale,
        which="LM",
        tol=1e-10,
        maxiter=5000,
        v0=v0,
        return_eigenvectors=False,
    )
    jnorm = float(abs(J).sum(axis=0).max())
    vals = vals[np.abs(vals) > 1e-9 * jnorm]  # exact zero modes (rigid motions the constraints allow)
    return float(np.max(vals.real))


def label(problem: Problem, r: np.ndarray, full_space: bool = False, sym: Lab | None = None) -> Lab:
    """ARPACK in the problem's unknowns (``sym``: already computed there) and, with ``full_space``, per sector."""
    lead = sym.leading if sym is not None else _leading(problem, r)
    full = None
    if full_space:
        c = problem.constraints
        full = max(
            [lead]
            + [
                _leading(Problem(problem.model, c.with_(sector=s)), r)
                for s in problem.model.sectors(c.symmetry)
                if s != (1, 1)
            ]
        )
    return Lab(lead, full, problem.model.rate_scale)


# --- fixed X ------------------------------------------------------------------------------------
class FixedX:
    """Fixed-X states by Newton from the nearest state solved so far; v(X, phi0) the pair force."""

    def __init__(self, model, base: Constraints, seed: np.ndarray) -> None:
        self.model, self.base, self.seed = model, base, seed
        self.cache: list[tuple[float, float, np.ndarray]] = []
        self.solves = 0

    def state(self, X: float, p: float) -> tuple[np.ndarray, Problem]:
        for X_, p_, r_, pr_ in reversed(self.cache):
            if X_ == X and p_ == p:  # solved already (a root, then labelled)
                return r_, pr_
        m = self.model.with_(phi0=p)
        pr = Problem(m, self.base.with_(fixed_X=float(X), hold=False))
        guess = min(self.cache, key=lambda e: abs(e[0] - X) + abs(e[1] - p))[2] if self.cache else self.seed
        self.solves += 1
        try:
            y, _ = newton(pr, pr.free(guess))
            r = pr.full(y)
        except NoConvergence:
            r, pr = steady(m, guess, pr.constraints)
        self.cache.append((X, p, r, pr))
        if len(self.cache) > 64:
            self.cache.pop(0)
        return r, pr

    def v(self, X: float, p: float) -> float:
        r, _ = self.state(X, p)
        return self.model.pair_force(r)

    def p_star(self, X: float, lo: float, hi: float, guess: float | None) -> float:
        f = lambda p: self.v(X, p)  # noqa: E731
        if guess is not None and lo <= guess <= hi:
            h = 0.02 * (hi - lo)
            a, fa = guess, f(guess)
            for _ in range(12):
                for b in (min(a + h, hi), max(a - h, lo)):
                    if fa * f(b) <= 0:
                        return float(brentq(f, min(a, b), max(a, b), xtol=1e-12, rtol=1e-13))
                h *= 2.0
        if f(lo) * f(hi) > 0:
            return math.nan
        return float(brentq(f, lo, hi, xtol=1e-12, rtol=1e-13))

    def fold(self, Xs, ps, lo, hi) -> tuple[float, float]:
        ok = np.isfinite(ps)
        Xs, ps = np.asarray(Xs)[ok], np.asarray(ps)[ok]
        i = int(np.argmax(ps))
        a, b = Xs[max(i - 1, 0)], Xs[min(i + 1, Xs.size - 1)]
        res = minimize_scalar(
            lambda X: -self.p_star(X, lo, hi, float(ps[i])),
            bounds=(min(a, b), max(a, b)),
            method="bounded",
            options={"xatol": 1e-8},
        )
        return float(res.x), float(-res.fun)


# --- the panels -------------------------------------------------------------------------------
def reference(model) -> tuple[np.ndarray, Constraints]:
    base = model.reference_model()
    r, _ = steady(base, base.initial_state(), Constraints())
    return r, Constraints(symmetry="quarter", clamp_ref=r)


def fixed_x_panel(model, curves, X_min, X_max, X_points, out: dict, counts: dict) -> None:
    r0, c = reference(model)
    sc = FixedX(model, c, r0)
    X0 = model.neck_radius(r0)
    Xs = np.linspace(X_max, X_min, X_points)
    lo, hi = 0.0, float(model.parameter_range("phi0")[1])
    for p in np.linspace(0.0, max([*curves, 1.0]), 8):
        sc.v(X_max, float(p))
    zeros = {}
    for p in curves:
        vs = np.array([sc.v(float(X), p) for X in Xs])
        zs = []
        for a, b, va, vb in zip(Xs[:-1], Xs[1:], vs[:-1], vs[1:], strict=True):
            if va * vb < 0:
                zs.append(float(brentq(lambda X, p=p: sc.v(X, p), a, b, xtol=1e-12, rtol=1e-13)))
        zeros[f"{p:g}"] = sorted(zs)
    ps = np.full(Xs.size, np.nan)
    guess = lo
    for k, X in enumerate(Xs):
        ps[k] = sc.p_star(float(X), lo, hi, guess)
        if np.isfinite(ps[k]):
            guess = ps[k]
    ps[ps < 0] = np.nan
    stable = []
    for X, p in zip(Xs, ps, strict=True):
        if np.isfinite(p):
            r, _ = sc.state(float(X), float(p))
            stable.append(label(Problem(model.with_(phi0=float(p)), c), r, full_space=True).stable_full)
    last = ps[np.isfinite(ps)]
    rp = sc.p_star(0.0, lo, hi, float(last[-1]) if last.size else None)
    d = 1e-4 * X0
    s1 = (sc.p_star(d, lo, hi, rp) - rp) / d
    s2 = (sc.p_star(2 * d, lo, hi, rp) - rp) / (2 * d)
    fX, fp = sc.fold(Xs, ps, lo, hi)
    out.update(zeros=zeros, release_phi0=rp, contact_slope=2 * s1 - s2, fold_phi0=fp, fold_X=fX)
    counts.update(
        fixed_x_points=int(np.isfinite(ps).sum()),
        v_points=len(curves) * Xs.size,
        fixed_x_solves=sc.solves,
        fixed_x_stable_full=int(sum(bool(s) for s in stable)),
    )


def sweep_leg(model, values, r, c, with_stability: bool, counts: dict) -> list[dict]:
    pts = []
    for v in values:
        m = model.with_(phi0=float(v))
        pr = Problem(m, c)
        st = None
        try:
            y, it = newton(pr, pr.free(r))
            rn = pr.full(y)
            if it <= 6 and violation(pr, rn) is None:
                lab = label(pr, rn)
                if lab.stable:
                    st = (rn, pr, lab)
        except NoConvergence:
            pass
        if st is None:
            counts["sweep_relaxations"] = counts.get("sweep_relaxations", 0) + 1
            rn, pr = steady(m, r, c)
            st = (rn, pr, None)
        r, pr, lab = st
        c = pr.constraints
        pt = {"phi0": float(v), "X": m.neck_radius(r), "held": c.hold}
        if with_stability:
            full = label(pr, r, full_space=not c.hold, sym=lab)
            pt.update(leading=full.leading, leading_full=full.leading_full)
        pts.append(pt)
    counts["sweep_points"] = counts.get("sweep_points", 0) + len(values)
    return pts, r, c


def grid(a: float, b: float, h: float) -> np.ndarray:
    n = int(np.floor((b - a) / h + 1e-9))
    return np.round(a + h * np.arange(n + 1), 12)


def sweep_panel(model, start, stop, step, back_to, out: dict, counts: dict) -> None:
    r0, c = reference(model)
    r, pr = steady(model.with_(phi0=0.0), r0, c)
    _, r, c = sweep_leg(model, grid(0.0, start, 5 * step), r, pr.constraints, False, counts)
    up, r, c = sweep_leg(model, grid(start, stop, step), r, c, True, counts)
    down, r, c = sweep_leg(model, grid(stop, back_to, -step), r, c, True, counts)
    j_up = next((a for a, b in zip(up[:-1], up[1:], strict=True) if b["held"] and not a["held"]), None)
    j_dn = next((b for a, b in zip(down[:-1], down[1:], strict=True) if a["held"] and not b["held"]), None)
    out.update(
        upper_critical_phi0=j_up and j_up["phi0"],
        lower_critical_phi0=j_dn and j_dn["phi0"],
        X_up={f"{p['phi0']:g}": p["X"] for p in up},
    )


def continuation_panel(model, ds_max, compare_at, n_unstable, n_held, n_stable_max, out: dict, counts: dict) -> None:
    """Natural stepping up the stable branch, fold and unstable branch by fixed X, held branch to pi."""
    r0, c = reference(model)
    r, pr = steady(model.with_(phi0=0.0), r0, c)
    stable_pts = [(0.0, r)]
    label(pr, r)
    p, h = 0.0, ds_max
    while len(stable_pts) < n_stable_max and h > 1e-6:
        m = model.with_(phi0=p + h)
        q = Problem(m, c)
        try:
            y, it = newton(q, q.free(r))
            rn = q.full(y)
            if violation(q, rn) is not None or it > 8:
                raise NoConvergence("rule")
            lab = label(q, rn)
            if not lab.stable:
                raise NoConvergence("past the fold")
        except NoConvergence:
            h *= 0.5
            continue
        p, r = p + h, rn
        stable_pts.append((p, r))
    # the fold and the unstable branch: phi0*(X) by fixed X, from the last stable point's X down to 0
    sc = FixedX(model, c, r)
    lo, hi = 0.0, float(model.parameter_range("phi0")[1])
    X_last = model.neck_radius(r)
    Xs = np.linspace(X_last * 1.05, X_last * 0.9, 5)
    ps = np.array([sc.p_star(float(X), lo, hi, p) for X in Xs])
    fX, fp = sc.fold(Xs, ps, lo, hi)
    Xu = np.linspace(fX, 0.0, n_unstable)
    guess, unst = fp, []
    for X in Xu:
        pu = sc.p_star(float(X), lo, hi, guess)
        ru, _ = sc.state(float(X), pu)
        label(Problem(model.with_(phi0=pu), c), ru)
        unst.append((pu, ru))
        guess = pu
    release = unst[-1][0]
    # the held branch, natural stepping from the release to pi
    ch = c.with_(hold=True)
    rh = onto_hold(model, ch, unst[-1][1])
    for ph in np.linspace(release, math.pi, n_held):
        q = Problem(model.with_(phi0=float(ph)), ch)
        y, _ = newton(q, q.free(rh))
        rh = q.full(y)
        label(q, rh)
    X_at, X_unstable_at = {}, {}
    for pc in compare_at:
        for pts, dest in ((stable_pts, X_at), (unst, X_unstable_at)):
            ps_ = np.array([a for a, _ in pts])
            if not (ps_.min() <= pc <= ps_.max()):
                continue
            i = int(np.argmin(np.abs(ps_ - pc)))
            q = Problem(model.with_(phi0=float(pc)), c)
            y, _ = newton(q, q.free(pts[i][1]))
            dest[f"{pc:g}"] = model.neck_radius(q.full(y))
    out.update(
        continuation_fold_phi0=fp,
        continuation_fold_X=fX,
        continuation_release_phi0=release,
        continuation_X_at=X_at,
        continuation_X_unstable_at=X_unstable_at,
    )
    counts.update(continuation_points=len(stable_pts) + len(unst) + n_held, continuation_stable=len(stable_pts))


def run(N: int = 1000, quick: bool = False) -> tuple[dict, dict, dict]:
    """All panels; (results, point counts, wall time per panel)."""
    model = ring_chain(twist=True, N=N, K=64.0, P=10.0 / N, K_prime=64.0)
    out: dict = {}
    counts: dict = {}
    walls: dict = {}
    t = time.perf_counter()
    if quick:
        fixed_x_panel(model, [1.51], 0.01 * model.circle_radius, 0.97 * model.circle_radius, 5, out, counts)
    else:
        fixed_x_panel(model, [1.51, 1.88], 0.01, 2.1, 31, out, counts)
    walls["ab_fixed_x"] = time.perf_counter() - t
    t = time.perf_counter()
    if quick:
        sweep_panel(model, 1.5, 1.7, 0.1, 1.5, out, counts)
    else:
        sweep_panel(model, 1.5, 2.3, 0.01, 1.3, out, counts)
    walls["c_loop"] = time.perf_counter() - t
    t = time.perf_counter()
    if quick:
        continuation_panel(model, 0.5, [], 3, 3, 6, out, counts)
    else:
        continuation_panel(model, 0.1, [1.88, 1.98], 25, 19, 25, out, counts)
    walls["continuation"] = time.perf_counter() - t
    return out, counts, walls


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="N = 64, a few points per panel (test suite)")
    ap.add_argument("--out", help="write the results as JSON here")
    a = ap.parse_args(argv)
    t0, c0 = time.perf_counter(), time.process_time()
    res, counts, walls = run(64 if a.quick else 1000, a.quick)
    doc = {
        "results": res,
        "counts": counts,
        "walls": walls,
        "wall": time.perf_counter() - t0,
        "cpu": time.process_time() - c0,
    }
    text = json.dumps(doc, indent=1, default=float)
    if a.out:
        with open(a.out, "w") as fh:
            fh.write(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
