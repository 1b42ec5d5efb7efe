"""The computations a figure is made of, each returning an ``ExperimentResult``.

radius_vs_P      Fig. 1(b): circle radius against Eq. (3)
profiles         steady profiles at a few parameter values (Figs. 1a, 2a, 4b, 5b/c, 7a/c)
sweep_study      quasi-static sweeps up and back, with jumps (Figs. 2b, 4c, 5, 6a/c, 7b/d)
fixed_x_study    v(X) curves, stationary branches, exact fold and release (Figs. 3, 6a/b)
critical_study   exact critical values against a second parameter (Fig. 2c)
"""

from __future__ import annotations

from concurrent.futures import Executor

import numpy as np
from scipy.optimize import brentq

from ..model import geometry, theory
from ..model.base import Model
from ..model.problem import Constraints
from ..solvers.steady import SteadySolver, SteadyState
from .base import ExperimentAborted, ExperimentResult, Table, no_progress
from .fixed_x import FixedXScanner
from .states import start_state
from .sweep import LegAborted, critical_from_legs, grid, instability_onset, leg_table, run_leg


def _key(v: float) -> str:
    return f"{v:g}"


def _ramp(model: Model, parameter: str, target: float, solver: SteadySolver, symmetry: str,
          step: float) -> tuple[SteadyState, Constraints]:
    """The steady state at ``parameter = target``, reached quasi-statically from 0."""
    r0, c = start_state(model, solver, symmetry)
    m0 = model.with_(**{parameter: 0.0})
    st = solver.solve(m0, r0, c)
    if target != 0.0:
        values = grid(0.0, target, abs(step) * np.sign(target))
        if values[-1] != target:
            values = np.append(values, target)  # end exactly at the target
        st = run_leg(model, parameter, values, st, solver).last
    return st, c


def radius_vs_P(model: Model, Ps: list[float], solver: SteadySolver, symmetry: str) -> ExperimentResult:
    """Fig. 1(b): the relaxed circle radius R(P) against Eq. (3), from a circle of 0.7 R."""
    out = ExperimentResult()
    t = Table("radius", ["P", "R", "R_theory", "R_continuum", "relative_error"],
              ["force", "length", "length", "length", "1"])
    radius, theo, err = {}, {}, []
    for P in Ps:
        m = model.with_(P=P, F=0.0)
        R_th = theory.circle_radius(m.N, m.K, P)
        st = solver.solve(m, 0.7 * m.initial_state(), Constraints(symmetry=symmetry))
        R = geometry.mean_radius(st.r)
        e = abs(R - R_th) / R_th
        t.add(P, R, R_th, theory.circle_radius_continuum(m.N, m.K, P), e)
        radius[_key(P)], theo[_key(P)] = R, R_th
        err.append(e)
        out.plot_data.setdefault("radius_profiles", {})[_key(P)] = st.r[:, :2].tolist()
    out.results = {"radius": radius, "radius_theory": theo, "max_relative_error": max(err),
                   "radius_continuum": {_key(P): theory.circle_radius_continuum(model.N, model.K, P)
                                        for P in Ps}}
    out.tables.append(t)
    return out


def profiles(model: Model, parameter: str, values: list[float], solver: SteadySolver,
             symmetry: str, step: float = 0.05) -> ExperimentResult:
    """Steady profiles at the given values, each continued quasi-statically from the last."""
    out = ExperimentResult()
    st, _ = _ramp(model, parameter, 0.0, solver, symmetry, step)
    prev = 0.0
    t = Table("profiles", [parameter, "i", "x", "y", "z", "r_i"],
              [model.parameter_unit(parameter), "1", "length", "length", "length", "length"])
    summary = {}
    for v in values:
        if v != prev:
            sgn = 1.0 if v > prev else -1.0
            leg = run_leg(model, parameter, grid(prev, v, sgn * step)[1:], st, solver)
            st = leg.last if leg.points else st
        prev = v
        rr = st.r
        rho = np.hypot(rr[:, 0], rr[:, 2])
        idx = np.arange(1, rr.shape[0] + 1)
        t.extend(np.column_stack([np.full(rr.shape[0], float(v)), idx, rr, rho]))
        summary[_key(v)] = {"X": st.X, "r": st.half_distance, "held": st.held,
                            "area": geometry.profile_area(rr),
                            "aspect_ratio": float(np.ptp(rr[:, 1]) / (2.0 * rho.max()))}
        out.plot_data.setdefault("profiles", {})[_key(v)] = rr.tolist()
    out.results = {"profiles": summary}
    out.tables.append(t)
    return out


def sweep_study(model: Model, parameter: str, start: float, stop: float, step: float,
                back_to: float | None, solver: SteadySolver, symmetry: str, *,
                with_stability: bool = False, accelerate: bool = True, progress=no_progress,
                ramp_step: float | None = None) -> ExperimentResult:
    """Quasi-static sweep start -> stop (-> back_to): the branch, its jumps, grid critical values."""
    out = ExperimentResult()
    st, _ = _ramp(model, parameter, start, solver, symmetry, ramp_step or 5.0 * abs(step))
    legs: dict[str, object] = {}
    try:
        up = run_leg(model, parameter, grid(start, stop, step), st, solver, accelerate=accelerate,
                     with_stability=with_stability, progress=progress, desc=f"{parameter} sweep")
        legs["up"] = up
        down = None
        if back_to is not None:
            down = run_leg(model, parameter, grid(stop, back_to, -step), up.last, solver,
                           accelerate=accelerate, with_stability=with_stability, progress=progress,
                           desc=f"{parameter} sweep back")
            legs["down"] = down
    except LegAborted as exc:
        legs["aborted"] = exc.leg
        _sweep_tables(out, legs, parameter)
        raise ExperimentAborted(exc.reason, out) from exc
    _sweep_tables(out, legs, parameter)
    inc, dec = (up, down) if step > 0 else (down, up)
    res = critical_from_legs(inc, dec, parameter)
    held = [p.value for p in up.points if p.held]
    res[f"X_zero_{parameter}"] = held[0] if held else None
    res["jumps"] = [dict(j, leg=name) for name, leg in legs.items() for j in leg.jumps]
    for name, leg in legs.items():
        res[f"X_{name}"] = {_key(round(p.value, 12)): p.X for p in leg.points}
    res["newton_accepted"] = sum(p.method == "newton" for leg in legs.values() for p in leg.points)
    res["points"] = sum(len(leg.points) for leg in legs.values())
    if with_stability:
        res["full_space_instability"] = instability_onset(up)
    out.results = res
    return out


def _sweep_tables(out: ExperimentResult, legs: dict, parameter: str) -> None:
    for name, leg in legs.items():
        direction = "up" if name != "down" else "down"
        out.tables.append(leg_table(f"sweep_{name}", leg, direction))


def fixed_x_study(model: Model, parameter: str, curves: list[float], X_min: float | None, X_max: float | None,
                  X_points: int, solver: SteadySolver, symmetry: str, *,
                  fold: bool = True, release: bool = True, labels: bool = True,
                  p_max: float | None = None, progress=no_progress) -> ExperimentResult:
    """v(X) curves, their zeros, the stationary branch p*(X) with stability, fold and release."""
    out = ExperimentResult()
    r0, c = start_state(model, solver, symmetry)
    sc = FixedXScanner(model, parameter, c, solver, r0)
    X0 = model.neck_radius(r0)  # the neck radius of the untwisted, unforced state
    X_max = 0.98 * X0 if X_max is None else X_max
    X_min = 0.005 * X0 if X_min is None else X_min
    Xs = np.linspace(X_max, X_min, X_points)
    hi = p_max or model.parameter_range(parameter)[1]
    bracket = (0.0, float(hi))
    # Warm the cache along the branch from the untwisted / unforced state.
    if parameter == "phi0":
        for p in np.linspace(0.0, max([*curves, 1.0]), 8):
            sc.v(X_max, float(p))
    unit = model.parameter_unit(parameter)
    vt = Table("v_of_X", [parameter, "X", "v"], [unit, "length", "length/time"])
    zeros = {}
    for p in progress(curves, total=len(curves), desc="v(X) curves"):
        vs = np.array([sc.v(float(X), float(p)) for X in Xs])
        for X, v in zip(Xs, vs, strict=True):
            vt.add(p, X, v)
        zeros[_key(p)] = sc.zeros(float(p), Xs, vs)
        out.plot_data.setdefault("v_curves", {})[_key(p)] = [Xs.tolist(), vs.tolist()]
    bt = Table("stationary_branch", ["X", parameter, "stable", "leading", "stable_full", "leading_full"],
               ["length", unit, "bool", "1/time", "bool", "1/time"])
    ps = sc.branch(Xs, bracket, progress)
    ps[ps < 0] = np.nan  # stationary only under a pulling force (F < 0), outside the model
    for X, p in zip(Xs, ps, strict=True):
        if not np.isfinite(p):
            continue
        lab = sc.label(float(X), float(p)) if labels else {"stable": np.nan, "leading": np.nan,
                                                            "stable_full": np.nan, "leading_full": np.nan}
        bt.add(X, p, lab["stable"], lab["leading"], lab["stable_full"], lab["leading_full"])
    res: dict = {"zeros": zeros}
    if release or fold:
        last = ps[np.isfinite(ps)]
        rp = sc.release(bracket, float(last[-1]) if last.size else None)
        slope = sc.contact_slope(X0, bracket, rp)
    if release:
        res[f"release_{parameter}"] = rp
        res.update(model.closed_forms(parameter, sc.state(0.0, 0.0).r if parameter == "phi0" else None))
        res["contact_slope"] = slope
    if fold:
        finite = np.where(np.isfinite(ps), ps, -np.inf)
        i = int(np.argmax(finite))
        if 0 < i < Xs.size - 1:
            fX, fp = sc.fold(Xs, ps, bracket)
        elif i == Xs.size - 1 and slope > 0:
            # The fold lies between X = 0 and the smallest scanned X: refine there.
            Xf = np.array([Xs[-2], Xs[-1], 0.0])
            pf = np.array([ps[-2], ps[-1], rp])
            fX, fp = sc.fold(Xf, pf, bracket)
        else:
            fX = fp = None
        res[f"fold_{parameter}"], res["fold_X"], res["subcritical"] = fp, fX, fp is not None
        if fp is not None and release:
            res["hysteresis_width"] = fp - rp
    res.update(_bending(model))
    out.results = res
    out.tables += [vt, bt]
    out.stats["fixed_x_solves"] = sc.evaluations
    return out


def critical_point(model: Model, parameter: str, v: float, driven: str, solver: SteadySolver,
                   symmetry: str, X_points: int = 40, p_max: float | None = None) -> dict:
    """Exact fold and release of ``driven`` at ``parameter = v`` (one row of ``critical_study``)."""
    m = model.with_(**{parameter: int(round(v)) if parameter == "N" else float(v)})
    sub = fixed_x_study(m, driven, [], None, None, X_points, solver, symmetry, labels=False, p_max=p_max)
    r = sub.results
    up, lo = r.get(f"fold_{driven}"), r.get(f"release_{driven}")
    return {parameter: float(v), "upper": up, "lower": lo, "fold_X": r.get("fold_X"),
            "width": (up - lo) if (up is not None and lo is not None) else 0.0,
            "contact_slope": r.get("contact_slope"),
            "theory_NP_2pi": m.closed_forms(driven).get("theory_NP_2pi"),
            "release_theory": r.get("release_theory"), **_bending(m)}


# Parameters that change a model's bending modulus: critical_study locates the closing in them and
# reports the critical values keyed by kappa_eff (``critical_vs_kappa``) and the cusp's kappa_eff.
BENDING_PARAMETERS = ("h", "K_h", "kappa")


def _bending(m: Model) -> dict:
    """kappa_eff (``Model.bending_modulus``) and kappa_eff / (T R^2) (``parameter_scale("kappa")``), if any."""
    kb = m.bending_modulus
    return {} if kb is None else {"kappa_eff": kb, "kappa_eff_over_TR2": kb / m.parameter_scale("kappa")}


def critical_study(model: Model, parameter: str, values: list[float], driven: str,
                   solver: SteadySolver, symmetry: str, progress=no_progress, *, X_points: int = 40,
                   p_max: float | None = None, refine_closing: bool = False,
                   executor: Executor | None = None) -> ExperimentResult:
    """Exact fold (upper) and release (lower) critical values of ``driven`` against ``parameter``.

    parameter P:        Fig. 2(c) done exactly; r -> (P/K) r makes F_c / P independent of P,
                        reported as ``scaling_spread`` (relative spread of F_c / P).
    parameter K_prime:  the hysteresis width fold - release; where it closes (subcritical
                        turns supercritical) is ``closing_K_prime`` (cusp scaling w ~ d^(3/2)
                        between the last two open grid points, or bisection if ``refine_closing``).
    parameter h, K_h, kappa (bending, ``BENDING_PARAMETERS``): the closing likewise (``closing_<parameter>``),
                        the cusp's bending modulus ``cusp_kappa`` (null with ``cusp_kappa_reason``), and
                        the rows keyed by kappa_eff (``critical_vs_kappa``).
    parameter N:        convergence in N: a fit a + b/N + c/N^2 of the critical values (of
                        F_c / (N P / 2 pi) for F) gives their N -> infinity limit.
    ``executor``: any ``concurrent.futures.Executor`` (a process pool, a dask client's
    executor) runs the values in parallel; the rows are the same as in the serial run.
    """
    out = ExperimentResult()

    def one(v: float) -> dict:
        return critical_point(model, parameter, v, driven, solver, symmetry, X_points, p_max)

    if executor is None:
        rows = [one(v) for v in progress(values, total=len(values), desc=f"critical vs {parameter}")]
    else:
        # One solver per task: its Newton polishers hold SUNDIALS state (threads must not share it).
        futures = [executor.submit(critical_point, model, parameter, float(v), driven,
                                   SteadySolver(solver.options), symmetry, X_points, p_max) for v in values]
        rows = [f.result() for f in progress(futures, total=len(futures), desc=f"critical vs {parameter}")]
    extra = [k for k in ("kappa_eff", "kappa_eff_over_TR2") if any(k in row for row in rows)]
    t = Table(f"critical_vs_{parameter}", [parameter, f"upper_{driven}", f"lower_{driven}", "fold_X", "width",
                                           "contact_slope", "theory_NP_2pi", "release_theory", *extra],
              [model.parameter_unit(parameter), *[model.parameter_unit(driven)] * 2, "length",
               model.parameter_unit(driven), f"{model.parameter_unit(driven)}/length",
               *[model.parameter_unit(driven)] * 2, *["force length^2", "1"][: len(extra)]])
    keys = [parameter, "upper", "lower", "fold_X", "width", "contact_slope", "theory_NP_2pi", "release_theory", *extra]
    for row in rows:
        t.add(*[np.nan if row.get(k) is None else row[k] for k in keys])
    res: dict = {f"critical_vs_{parameter}": rows}
    if parameter == "P":
        for k in ("upper", "lower"):
            q = np.array([row[k] / row["P"] for row in rows if row[k] is not None])
            res[f"{k}_over_P"] = q.tolist()
            res[f"{k}_scaling_spread"] = float(np.ptp(q) / np.mean(q)) if q.size else None
    if parameter == "K_prime":
        res.update(_closing(rows, one if refine_closing else None, model.K))
    if parameter in BENDING_PARAMETERS:
        res.update(_closing(rows, one if refine_closing else None, model.parameter_scale(parameter), parameter))
        res.update(_cusp(model, parameter, res, rows))
    if parameter == "N":
        res.update(_n_limit(rows, driven))
    out.results = res
    out.tables.append(t)
    out.plot_data[f"critical_vs_{parameter}"] = rows
    return out


def _closing(rows: list[dict], evaluate, K: float, parameter: str = "K_prime") -> dict:
    """Where the hysteresis closes along ``parameter``: the zero of dp*/dX at X = 0 (``contact_slope``).

    Bracketed on the grid, then located by Brent on the slope (``evaluate`` given) or by
    linear interpolation of the slope between the bracketing grid points.  ``K``: the
    parameter's scale (Brent's xtol is 1e-6 K); for K' also reported as K'/K.
    """
    if parameter != "K_prime":
        out = _closing([{**r, "K_prime": r[parameter]} for r in rows], evaluate, K)
        return {f"closing_{parameter}": out["closing_K_prime"],
                **({"closing_bracket": out["closing_bracket"]} if "closing_bracket" in out else {})}
    s = [(r["K_prime"], r["contact_slope"]) for r in rows if r.get("contact_slope") is not None]
    s.sort()
    for (ka, sa), (kb, sb) in zip(s[:-1], s[1:], strict=False):
        if sa > 0 >= sb:
            if evaluate is None:
                kc = ka + sa * (kb - ka) / (sa - sb)
            else:
                kc = float(brentq(lambda k: evaluate(k)["contact_slope"], ka, kb, xtol=1e-6 * K, rtol=1e-10))
            return {"closing_K_prime": float(kc), "closing_K_prime_over_K": float(kc) / K,
                    "closing_bracket": [ka, kb]}
    return {"closing_K_prime": None, "closing_K_prime_over_K": None}


def _cusp(model: Model, parameter: str, res: dict, rows: list[dict]) -> dict:
    """The cusp (where the hysteresis closes) as a bending modulus, and the rows keyed by kappa_eff."""
    out: dict = {}
    if parameter != "kappa" and any("kappa_eff" in r for r in rows):  # (in kappa the rows are that table)
        out["critical_vs_kappa"] = {f"{r.get('kappa_eff', 0.0):.6g}": {
            parameter: r[parameter], "upper": r["upper"], "lower": r["lower"], "width": r["width"],
            "kappa_eff_over_TR2": r.get("kappa_eff_over_TR2", 0.0)} for r in rows}
    c = res.get(f"closing_{parameter}")
    if c is None:
        slopes = [r["contact_slope"] for r in rows if r.get("contact_slope") is not None]
        state = ("subcritical (contact slope > 0) throughout" if slopes and min(slopes) > 0 else
                 "supercritical (contact slope <= 0) throughout" if slopes and max(slopes) <= 0 else
                 "no sign change from > 0 to <= 0 of the contact slope")
        vals = [r[parameter] for r in rows]
        return {**out, "cusp_kappa": None, "cusp_kappa_over_TR2": None,
                "cusp_kappa_reason": f"the hysteresis does not close for {parameter} in "
                                     f"[{min(vals):g}, {max(vals):g}]: {state}"}
    b = _bending(model.with_(**{parameter: c}))
    return {**out, "cusp_kappa": b.get("kappa_eff"), "cusp_kappa_over_TR2": b.get("kappa_eff_over_TR2")}


def _n_limit(rows: list[dict], driven: str) -> dict:
    """Least-squares fit a + b/N + c/N^2 of the critical values; a is the N -> infinity limit."""
    N = np.array([r["N"] for r in rows])
    out = {}
    for k in ("upper", "lower"):
        q = np.array([np.nan if r[k] is None else r[k] for r in rows], float)
        if driven == "F":
            q = q / np.array([r["theory_NP_2pi"] for r in rows])
        ok = np.isfinite(q)
        name = f"{k}_{'F_over_NP_2pi' if driven == 'F' else driven}"
        out[f"{name}_vs_N"] = q.tolist()
        if ok.sum() >= 3:
            V = np.stack([np.ones(ok.sum()), 1 / N[ok], 1 / N[ok] ** 2], axis=1)
            coef, *_ = np.linalg.lstsq(V, q[ok], rcond=None)
            out[f"{name}_limit"] = float(coef[0])
            out[f"{name}_fit"] = coef.tolist()
    return out


def continuation_study(model: Model, parameter: str, solver: SteadySolver, symmetry: str, *,
                       p_max: float | None = None, ds_max: float = 0.05, full_space: bool = False,
                       compare_at: list[float] | None = None) -> ExperimentResult:
    """Pseudo-arclength continuation of the branch from ``parameter`` = 0 (``continuation``).

    Reports the folds, the contact and release points, the symmetry-breaking intervals,
    and X on the first (open) segment at the values ``compare_at`` (Newton at fixed p
    from the nearest branch point) for cross-checks against sweeps and fixed-X scans.
    """
    from .continuation import continue_model

    out = ExperimentResult()
    r0, c = start_state(model, solver, symmetry)
    m0 = model.with_(**{parameter: 0.0})
    st = solver.solve(m0, r0, c)
    hi = p_max or model.parameter_range(parameter)[1]
    cont = continue_model(m0, parameter, st, p_range=(0.0, float(hi)), ds_max=ds_max, full_space=full_space,
                          ftol=solver.options.tol)
    t = Table("branch", ["segment", parameter, "X", "stable"],
              ["0 free/1 held", model.parameter_unit(parameter), "length", "bool"])
    rows = []  # one per branch point
    for seg in cont.segments:
        st_ = seg.branch.stable
        for i, p in enumerate(seg.branch.p):
            X = model.neck_radius(seg.r(i))
            t.add(seg.kind == "held", p, X, st_[i])
            rows.append([p, X, float(st_[i]), seg.kind == "held"])
    res: dict = {"summary": {k: v for k, v in cont.summary().items() if k != "stats"}}
    if cont.folds:
        f = max(cont.folds, key=lambda d: d[parameter])
        res[f"fold_{parameter}"], res["fold_X"] = f[parameter], f["X"]
    if cont.contacts:
        res[f"contact_{parameter}"] = cont.contacts[0][parameter]
    if cont.releases:
        res[f"release_{parameter}"] = cont.releases[0][parameter]
    if cont.disagreements:
        res["symmetry_breaking"] = cont.disagreements
    if compare_at and cont.segments:
        seg = cont.segments[0]
        corr = seg.family.corrector()
        pb = np.asarray(seg.branch.p)
        tp = np.asarray(seg.branch.tangent_p)
        rising = np.flatnonzero(np.cumprod(tp > 0))  # the stable branch from p = 0 up to the first fold
        returning = np.flatnonzero((tp < 0) & (np.arange(tp.size) > (rising[-1] if rising.size else -1)))

        def X_on(part: np.ndarray) -> dict:
            out = {}
            for pc in compare_at:
                if not part.size or not (pb[part].min() <= pc <= pb[part].max()):
                    continue
                i = int(part[np.argmin(np.abs(pb[part] - pc))])
                n = seg.branch.states[i].size
                sol = corr.solve(np.asarray(seg.branch.states[i]), float(pc), np.zeros(n), 1.0, polish=2)
                out[_key(pc)] = model.neck_radius(seg.family.full(sol.y, float(pc)))
            return out

        res["X_at"] = X_on(rising)
        res["X_unstable_at"] = X_on(returning)  # the branch beyond the fold, back towards the contact
    out.results = res
    out.tables.append(t)
    out.stats["continuation_points"] = len(rows)
    out.stats["continuation_newton_iters"] = sum(seg.branch.stats.get("corrector_newton_iters", 0)
                                                 for seg in cont.segments)
    out.stats["continuation_max_residual"] = max(
        float(np.max(np.abs(seg.family.G(y, p)))) / model.force_scale
        for seg in cont.segments for y, p in zip(seg.branch.states, seg.branch.p, strict=True) if y is not None)
    return out
