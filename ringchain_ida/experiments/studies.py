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
from .base import ExperimentAborted, ExperimentResult, Table, memo, no_progress, remember, set_null
from .fixed_x import STATIONARY_TOL, FixedXScanner, FoldDisagreement, FoldSearch, bracket_fold, confirm_fold
from .states import start_state
from .sweep import (
    LegAborted,
    Perturbation,
    SweepLeg,
    critical_from_legs,
    grid,
    instability_onset,
    leg_table,
    run_leg,
)


def _key(v: float) -> str:
    return f"{v:g}"


def _ramp(
    model: Model, parameter: str, target: float, solver: SteadySolver, symmetry: str, step: float
) -> tuple[SteadyState, Constraints]:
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


def radius_vs_P(
    model: Model, Ps: list[float], solver: SteadySolver, symmetry: str, scale: float = 1.0
) -> ExperimentResult:
    """Fig. 1(b): the relaxed circle radius R(P) against Eq. (3), from a circle of 0.7 R.

    ``Ps`` are absolute; the results are keyed by P / ``scale`` (the panel's unit).
    """
    out = ExperimentResult()
    t = Table(
        "radius", ["P", "R", "R_theory", "R_continuum", "relative_error"], ["force", "length", "length", "length", "1"]
    )
    radius, theo, err = {}, {}, []
    for P in Ps:
        m = model.with_(P=P, F=0.0)
        R_th = theory.circle_radius(m.N, m.K, P)
        st = solver.solve(m, 0.7 * m.initial_state(), Constraints(symmetry=symmetry))
        R = geometry.mean_radius(st.r)
        e = abs(R - R_th) / R_th
        t.add(P, R, R_th, theory.circle_radius_continuum(m.N, m.K, P), e)
        radius[_key(P / scale)], theo[_key(P / scale)] = R, R_th
        err.append(e)
        out.plot_data.setdefault("radius_profiles", {})[_key(P / scale)] = st.r[:, :2].tolist()
    out.results = {
        "radius": radius,
        "radius_theory": theo,
        "max_relative_error": max(err),
        "radius_continuum": {_key(P / scale): theory.circle_radius_continuum(model.N, model.K, P) for P in Ps},
    }
    out.tables.append(t)
    return out


def profiles(
    model: Model,
    parameter: str,
    values: list[float],
    solver: SteadySolver,
    symmetry: str,
    step: float = 0.05,
    scale: float = 1.0,
) -> ExperimentResult:
    """Steady profiles at the given values, each continued quasi-statically from the last.

    ``values`` and ``step`` are absolute; the results are keyed by value / ``scale``.
    """
    out = ExperimentResult()
    st, _ = _ramp(model, parameter, 0.0, solver, symmetry, step)
    prev = 0.0
    t = Table(
        "profiles",
        [parameter, "i", "x", "y", "z", "r_i"],
        [model.parameter_unit(parameter), "1", "length", "length", "length", "length"],
    )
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
        summary[_key(v / scale)] = {
            "X": st.X,
            "r": st.half_distance,
            "held": st.held,
            "area": geometry.profile_area(rr),
            "aspect_ratio": float(np.ptp(rr[:, 1]) / (2.0 * rho.max())),
        }
        out.plot_data.setdefault("profiles", {})[_key(v / scale)] = rr.tolist()
    out.results = {"profiles": summary}
    out.tables.append(t)
    return out


def loop_legs(
    model: Model,
    parameter: str,
    st: SteadyState,
    loop: tuple[float, float, float, float | None],
    solver: SteadySolver,
    *,
    desc: str,
    **leg,
) -> dict[str, SweepLeg]:
    """The legs {"up", "down"} of the loop (start, stop, step, back_to) from the state ``st`` at start
    (``run_leg`` options in ``leg``).  A failing leg raises ``LegAborted`` with the legs so far in
    ``exc.legs``, the failed one as "aborted"."""
    start, stop, step, back_to = loop
    legs: dict[str, SweepLeg] = {}
    try:
        legs["up"] = run_leg(model, parameter, grid(start, stop, step), st, solver, desc=desc, **leg)
        if back_to is not None:
            down = grid(stop, back_to, -step)
            legs["down"] = run_leg(model, parameter, down, legs["up"].last, solver, desc=f"{desc} back", **leg)
    except LegAborted as exc:
        legs["aborted"] = exc.leg
        exc.legs = legs  # type: ignore[attr-defined]
        raise
    return legs


def sweep_study(
    model: Model,
    parameter: str,
    start: float,
    stop: float,
    step: float,
    back_to: float | None,
    solver: SteadySolver,
    symmetry: str,
    *,
    with_stability: bool = False,
    accelerate: bool = True,
    progress=no_progress,
    ramp_step: float | None = None,
    scale: float = 1.0,
    perturb: Perturbation | None = None,
) -> ExperimentResult:
    """Quasi-static sweep start -> stop (-> back_to): the branch, its jumps, grid critical values.

    Values are absolute; ``X_up``/``X_down`` are keyed by value / ``scale`` (the panel's unit).
    ``perturb``: every relaxation of the legs starts from a reproducibly perturbed state (``sweep``).
    """
    out = ExperimentResult()
    st, _ = _ramp(model, parameter, start, solver, symmetry, ramp_step or 5.0 * abs(step))
    try:
        legs = loop_legs(
            model,
            parameter,
            st,
            (start, stop, step, back_to),
            solver,
            desc=f"{parameter} sweep",
            accelerate=accelerate,
            with_stability=with_stability,
            progress=progress,
            perturb=perturb,
        )
    except LegAborted as exc:
        _sweep_tables(out, exc.legs, parameter)
        raise ExperimentAborted(exc.reason, out) from exc
    up, down = legs["up"], legs.get("down")
    _sweep_tables(out, legs, parameter)
    inc, dec = (up, down) if step > 0 else (down, up)
    res = critical_from_legs(inc, dec, parameter)
    key = f"X_zero_{parameter}"
    held = [p.value for p in up.points if p.held]
    if up.points and up.points[0].held:
        set_null(
            res,
            key,
            f"the sweep starts beyond the fold: held at its first point ({parameter} = "
            f"{up.points[0].value:g}), so where X first reaches 0 is not on the sweep",
        )
    elif held:
        res[key] = held[0]
    else:
        set_null(res, key, f"X does not reach 0 on the up leg ({parameter} up to {stop:g})")
    res["jumps"] = [dict(j, leg=name) for name, leg in legs.items() for j in leg.jumps]
    for name, leg in legs.items():
        res[f"X_{name}"] = {_key(round(p.value / scale, 12)): p.X for p in leg.points}
    res["newton_accepted"] = sum(p.method == "newton" for leg in legs.values() for p in leg.points)
    res["points"] = sum(len(leg.points) for leg in legs.values())
    if with_stability:
        onset = instability_onset(up)
        if onset is None:
            set_null(
                res,
                "full_space_instability",
                "no positive full-space eigenvalue on the open branch "
                "of the up leg (stable in the full space throughout)",
            )
        else:
            res["full_space_instability"] = onset
    out.results = res
    return out


def fold_unit(model: Model, parameter: str, solver: SteadySolver, symmetry: str, X_points: int = 30) -> float:
    """The exact fold of ``parameter`` (a confirmed fixed-X fold): the unit of ``units: fold`` panels.

    Raises ``ExperimentAborted`` when there is no confirmed fold (its reason), so that no value is
    silently taken relative to something that does not exist.
    """
    sub = fixed_x_study(model, parameter, [], None, None, X_points, solver, symmetry, labels=False)
    fold = sub.results.get(f"fold_{parameter}")
    if fold is None:
        why = sub.results.get("nulls", {}).get(f"fold_{parameter}", "no fold")
        raise ExperimentAborted(f"units: fold needs the fold of {parameter}, which is null: {why}", ExperimentResult())
    return float(fold)


def _sweep_tables(out: ExperimentResult, legs: dict, parameter: str) -> None:
    for name, leg in legs.items():
        direction = "up" if name != "down" else "down"
        out.tables.append(leg_table(f"sweep_{name}", leg, direction))


def fixed_x_study(
    model: Model,
    parameter: str,
    curves: list[float],
    X_min: float | None,
    X_max: float | None,
    X_points: int,
    solver: SteadySolver,
    symmetry: str,
    *,
    fold: bool = True,
    release: bool = True,
    labels: bool = True,
    p_max: float | None = None,
    progress=no_progress,
    X_unit: str = "absolute",
    scale: float = 1.0,
    confirm: bool = True,
) -> ExperimentResult:
    """v(X) curves, their zeros, the stationary branch p*(X) with stability, fold and release.

    ``X_min``, ``X_max``: the scan's range, in the model's length unit (``X_unit="absolute"``)
    or as fractions of X0, the neck radius of the unforced reference state (``"X0"``); None:
    0.005 X0 and 0.98 X0.  The scan is extended or refined until the fold is bracketed
    (``fixed_x.bracket_fold``) and the fold is confirmed by a continuation (``confirm``,
    ``fixed_x.confirm_fold``).  ``curves`` are absolute values, keyed in the results by
    value / ``scale`` (the panel's unit).  A quantity that cannot be computed is null with
    its reason (``results["nulls"]``); a fold that the continuation contradicts raises
    ``ExperimentAborted`` (``FoldDisagreement``).
    """
    out = ExperimentResult()
    try:
        return _fixed_x(
            out,
            model,
            parameter,
            curves,
            X_min,
            X_max,
            X_points,
            solver,
            symmetry,
            fold=fold,
            release=release,
            labels=labels,
            p_max=p_max,
            progress=progress,
            X_unit=X_unit,
            scale=scale,
            confirm=confirm,
        )
    except FoldDisagreement as exc:
        raise ExperimentAborted(str(exc), out) from exc


def _fixed_x(
    out: ExperimentResult,
    model: Model,
    parameter: str,
    curves: list[float],
    X_min: float | None,
    X_max: float | None,
    X_points: int,
    solver: SteadySolver,
    symmetry: str,
    *,
    fold: bool,
    release: bool,
    labels: bool,
    p_max: float | None,
    progress,
    X_unit: str,
    scale: float,
    confirm: bool,
) -> ExperimentResult:
    r0, c = start_state(model, solver, symmetry)
    sc = FixedXScanner(model, parameter, c, solver, r0)
    X0 = model.neck_radius(r0)  # the neck radius of the untwisted, unforced state
    unit_X = X0 if X_unit == "X0" else 1.0
    X_max = 0.98 * X0 if X_max is None else X_max * unit_X
    X_min = 0.005 * X0 if X_min is None else X_min * unit_X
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
        zeros[_key(p / scale)] = sc.zeros(float(p), Xs, vs)
        out.plot_data.setdefault("v_curves", {})[_key(p / scale)] = [Xs.tolist(), vs.tolist()]
    out.tables.append(vt)
    ps = sc.branch(Xs, bracket, progress)
    ps[ps < 0] = np.nan  # stationary only under a pulling force (F < 0), outside the model
    res: dict = {"zeros": zeros, "X0": X0}
    out.results = res
    rp = None
    if release or fold:
        last = ps[np.isfinite(ps)]
        rp = sc.release(bracket, float(last[-1]) if last.size else None)
        rp = float(rp) if np.isfinite(rp) else None
    found = FoldSearch(Xs, ps)
    if fold:
        found = bracket_fold(sc, Xs, ps, rp, bracket, 0.999 * X0)
    if release:
        if rp is None:
            set_null(
                res,
                f"release_{parameter}",
                f"v(0, {parameter}) has no zero for {parameter} in [{bracket[0]:g}, {bracket[1]:g}]",
            )
            set_null(res, "contact_slope", f"no release threshold (release_{parameter} is null)")
        elif (stat := sc.free_residual(0.0, rp)) > STATIONARY_TOL:
            why = (
                f"the fixed-X state at X = 0, {parameter} = {rp:.10g} is not a steady state of the held problem: "
                f"residual {stat:.3g} x force scale (> {STATIONARY_TOL:g}; broken symmetry)"
            )
            set_null(res, f"release_{parameter}", why)
            set_null(res, "contact_slope", why)
        else:
            res[f"release_{parameter}"] = rp
            res["contact_slope"] = sc.contact_slope(X0, bracket, rp)
        res.update(model.closed_forms(parameter, sc.state(0.0, 0.0).r if parameter == "phi0" else None))
    if fold:
        _fold_results(res, sc, found, rp, bracket, parameter, release, confirm)
    bt = Table(
        "stationary_branch",
        ["X", parameter, "stable", "leading", "stable_full", "leading_full"],
        ["length", unit, "bool", "1/time", "bool", "1/time"],
    )
    for X, p in zip(found.X, found.p, strict=True):
        if not np.isfinite(p):
            continue
        lab = (
            sc.label(float(X), float(p))
            if labels
            else {"stable": np.nan, "leading": np.nan, "stable_full": np.nan, "leading_full": np.nan}
        )
        bt.add(X, p, lab["stable"], lab["leading"], lab["stable_full"], lab["leading_full"])
    unconverged = [float(X) for X, p in zip(found.X, found.p, strict=True) if not np.isfinite(p)]
    if unconverged:
        res["branch_unconverged_X"] = unconverged
    res.update(_bending(model))
    out.tables.append(bt)
    out.stats["fixed_x_solves"] = sc.evaluations
    return out


def _fold_results(
    res: dict,
    sc: FixedXScanner,
    found: FoldSearch,
    rp: float | None,
    bracket: tuple[float, float],
    parameter: str,
    release: bool,
    confirm: bool,
) -> None:
    """fold_<p>, fold_X, subcritical, hysteresis_width and the fold's confirmation, or nulls with reasons."""
    key = f"fold_{parameter}"
    res["fold_scan"] = {
        "X_range": [float(np.min(found.X)), float(np.max(found.X))],
        "points": int(found.X.size),
        "extended": found.extended,
        "refined": found.refined,
    }
    reason = found.reason
    if found.fold_p is not None:
        stat = max(sc.free_residual(X, p) for X, p in found.neighbours)
        res["fold_stationarity_residual"] = stat
        if stat > STATIONARY_TOL:
            reason = (
                f"the fixed-X states next to the maximum {found.fold_p:.10g} (X = {found.fold_X:.6g}) are not "
                f"steady states of the model: residual {stat:.3g} x force scale without the fixed-X pins "
                f"(> {STATIONARY_TOL:g}): the pins hold the forced sites against a force (broken symmetry)"
            )
            found.subcritical = None
    if found.fold_p is not None and confirm and reason is None:
        conf = confirm_fold(sc, found, bracket, ftol=sc.solver.options.tol)
        res["fold_confirmation"] = {k: v for k, v in conf.items() if k != "reason"}
        if conf["p"] is None:
            reason = f"fold {found.fold_p:.10g} at X = {found.fold_X:.6g} not confirmed: {conf['reason']}"
            found.subcritical = None
        else:
            res["fold_confirmed_by"] = "continuation"
    if found.fold_p is not None and reason is None:
        res[key], res["fold_X"], res["subcritical"] = found.fold_p, found.fold_X, True
        (Xa, pa), (Xb, pb) = found.neighbours
        res["fold_bracket"] = {"X": [Xb, Xa], parameter: [pb, pa]}
        if release and rp is not None:
            res["hysteresis_width"] = found.fold_p - rp
        elif release:
            set_null(res, "hysteresis_width", f"no release threshold (release_{parameter} is null)")
        if not confirm:
            res["fold_confirmed_by"] = "none (confirm=False)"
        return
    set_null(res, key, reason)
    set_null(res, "fold_X", reason)
    if found.subcritical is False:
        res["subcritical"] = False
        if release:
            set_null(res, "hysteresis_width", f"supercritical: {reason}")
    else:
        set_null(res, "subcritical", f"undecided: {reason}")
        if release:
            set_null(res, "hysteresis_width", reason)


def critical_point(
    model: Model,
    parameter: str,
    v: float,
    driven: str,
    solver: SteadySolver,
    symmetry: str,
    X_points: int = 40,
    p_max: float | None = None,
    p_max_natural: bool = False,
) -> dict:
    """Exact fold and release of ``driven`` at ``parameter = v`` (one row of ``critical_study``).

    ``p_max`` is absolute, or with ``p_max_natural`` in the natural unit of ``driven`` of this
    row's model.  The row's ``nulls`` holds the reason of each null entry; a fold that its
    confirming continuation contradicts raises ``FoldDisagreement`` (picklable, for process pools).
    """
    m, p_abs, key = _critical_key(model, parameter, v, driven, symmetry, X_points, p_max, p_max_natural)
    return memo(solver, key, lambda: _critical_row(m, parameter, v, driven, solver, symmetry, X_points, p_abs))


def _critical_key(
    model: Model,
    parameter: str,
    v: float,
    driven: str,
    symmetry: str,
    X_points: int,
    p_max: float | None,
    p_max_natural: bool,
) -> tuple[Model, float | None, tuple]:
    """The row's model, its absolute ``p_max`` and the key of its result (the same row in any panel)."""
    m = model.with_(**{parameter: int(round(v)) if parameter == "N" else float(v)})
    if p_max is not None and p_max_natural:
        p_max = p_max * m.parameter_scale(driven)
    p_abs = None if p_max is None else float(p_max)
    return m, p_abs, ("critical_point", m, parameter, float(v), driven, symmetry, int(X_points), p_abs)


def _critical_row(
    m: Model, parameter: str, v: float, driven: str, solver: SteadySolver, symmetry: str, X_points: int, p_max
) -> dict:
    r = _fixed_x(
        ExperimentResult(),
        m,
        driven,
        [],
        None,
        None,
        X_points,
        solver,
        symmetry,
        fold=True,
        release=True,
        labels=False,
        p_max=p_max,
        progress=no_progress,
        X_unit="absolute",
        scale=1.0,
        confirm=True,
    ).results
    why = r.get("nulls", {})
    up, lo = r.get(f"fold_{driven}"), r.get(f"release_{driven}")
    if up is not None and lo is not None:
        width = up - lo
    elif r.get("subcritical") is False:
        width = 0.0  # supercritical: the hysteresis is closed
    else:
        width = None
    row = {
        parameter: float(v),
        "upper": up,
        "lower": lo,
        "fold_X": r.get("fold_X"),
        "width": width,
        "contact_slope": r.get("contact_slope"),
        "theory_NP_2pi": m.closed_forms(driven).get("theory_NP_2pi"),
        "release_theory": r.get("release_theory"),
        **_bending(m),
    }
    nulls = {}
    for k, src in (
        ("upper", f"fold_{driven}"),
        ("lower", f"release_{driven}"),
        ("fold_X", "fold_X"),
        ("width", "hysteresis_width"),
        ("contact_slope", "contact_slope"),
    ):
        if row[k] is None:
            nulls[k] = why.get(src, f"{src} is null")
    for k in ("release_theory", "theory_NP_2pi"):  # closed forms: absent where the model has none
        if row[k] is None:
            del row[k]
    row["nulls"] = nulls
    return row


def _row_keys(parameter: str) -> list[str]:
    """The columns of a ``critical_study`` row, in table order."""
    return [parameter, "upper", "lower", "fold_X", "width", "contact_slope", "theory_NP_2pi", "release_theory"]


# Parameters that change a model's bending modulus: critical_study locates the closing in them and
# reports the critical values keyed by kappa_eff (``critical_vs_kappa``) and the cusp's kappa_eff.
BENDING_PARAMETERS = ("h", "K_h", "kappa")


def _bending(m: Model) -> dict:
    """kappa_eff (``Model.bending_modulus``) and kappa_eff / (T R^2) (``parameter_scale("kappa")``), if any."""
    kb = m.bending_modulus
    return {} if kb is None else {"kappa_eff": kb, "kappa_eff_over_TR2": kb / m.parameter_scale("kappa")}


def critical_study(
    model: Model,
    parameter: str,
    values: list[float],
    driven: str,
    solver: SteadySolver,
    symmetry: str,
    progress=no_progress,
    *,
    X_points: int = 40,
    p_max: float | None = None,
    p_max_natural: bool = False,
    refine_closing: bool = False,
    executor: Executor | None = None,
) -> ExperimentResult:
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
    ``p_max``: absolute, or with ``p_max_natural`` in the natural unit of ``driven`` of each row's model.
    A null entry of a row has its reason in ``nulls`` (``critical_vs_<parameter>.<row>.<key>``).
    """
    out = ExperimentResult()
    t = Table(
        f"critical_vs_{parameter}",
        [
            parameter,
            f"upper_{driven}",
            f"lower_{driven}",
            "fold_X",
            "width",
            "contact_slope",
            "theory_NP_2pi",
            "release_theory",
        ],
        [
            model.parameter_unit(parameter),
            *[model.parameter_unit(driven)] * 2,
            "length",
            model.parameter_unit(driven),
            f"{model.parameter_unit(driven)}/length",
            *[model.parameter_unit(driven)] * 2,
        ],
    )

    def one(v: float) -> dict:
        return critical_point(model, parameter, v, driven, solver, symmetry, X_points, p_max, p_max_natural)

    rows: list[dict] = []
    try:
        if executor is None:
            for v in progress(values, total=len(values), desc=f"critical vs {parameter}"):
                rows.append(one(v))
        else:
            # One solver per task: its Newton polishers hold SUNDIALS state (threads must not share it).
            futures = [
                executor.submit(
                    critical_point,
                    model,
                    parameter,
                    float(v),
                    driven,
                    SteadySolver(solver.options),
                    symmetry,
                    X_points,
                    p_max,
                    p_max_natural,
                )
                for v in values
            ]
            done = progress(futures, total=len(futures), desc=f"critical vs {parameter}")
            for v, f in zip(values, done, strict=True):
                key = _critical_key(model, parameter, v, driven, symmetry, X_points, p_max, p_max_natural)[2]
                rows.append(remember(solver, key, f.result()))
    except FoldDisagreement as exc:
        at = values[len(rows)] if len(rows) < len(values) else values[-1]
        out.results = {f"critical_vs_{parameter}": [{k: v for k, v in r.items() if k != "nulls"} for r in rows]}
        raise ExperimentAborted(f"{parameter} = {at:g}: {exc}", out) from exc
    extra = [k for k in ("kappa_eff", "kappa_eff_over_TR2") if any(k in row for row in rows)]
    t.columns += extra
    t.units += ["force length^2", "1"][: len(extra)]
    res: dict = {}
    for i, row in enumerate(rows):
        for k, why in row.pop("nulls").items():
            set_null(res, f"critical_vs_{parameter}.{i}.{k}", why)
        t.add(*[np.nan if row.get(k) is None else row[k] for k in _row_keys(parameter) + extra])
    res[f"critical_vs_{parameter}"] = rows
    if parameter == "P":
        for k in ("upper", "lower"):
            q = [None if row[k] is None else row[k] / row["P"] for row in rows]
            res[f"{k}_over_P"] = q
            missing = [i for i, x in enumerate(q) if x is None]
            for i in missing:
                set_null(res, f"{k}_over_P.{i}", f"critical_vs_P.{i}.{k} is null")
            if missing:
                set_null(res, f"{k}_scaling_spread", f"null {k} critical values at rows {missing}")
            else:
                res[f"{k}_scaling_spread"] = float(np.ptp(q) / np.mean(q))
    if parameter == "K_prime":
        _absorb(res, _closing(rows, one if refine_closing else None, model.K))
    if parameter in BENDING_PARAMETERS:
        _absorb(res, _closing(rows, one if refine_closing else None, model.parameter_scale(parameter), parameter))
        _absorb(res, _cusp(model, parameter, res, rows))
    if parameter == "N":
        _absorb(res, _n_limit(rows, driven))
    out.results = res
    out.tables.append(t)
    out.plot_data[f"critical_vs_{parameter}"] = rows
    return out


def _absorb(res: dict, part: dict) -> None:
    """``res.update(part)``, merging the two ``nulls`` dicts."""
    nulls = {**res.get("nulls", {}), **part.pop("nulls", {})}
    res.update(part)
    if nulls:
        res["nulls"] = nulls


def _closing(rows: list[dict], evaluate, K: float, parameter: str = "K_prime") -> dict:
    """Where the hysteresis closes along ``parameter``: the zero of dp*/dX at X = 0 (``contact_slope``).

    Bracketed on the grid, then located by Brent on the slope (``evaluate`` given) or by
    linear interpolation of the slope between the bracketing grid points.  ``K``: the
    parameter's scale (Brent's xtol is 1e-6 K); for K' also reported as K'/K.  Null with its reason
    when the slope does not change sign on the grid.
    """
    keys = [f"closing_{parameter}"] + (["closing_K_prime_over_K"] if parameter == "K_prime" else [])
    s = sorted((r[parameter], r["contact_slope"]) for r in rows if r.get("contact_slope") is not None)
    for (ka, sa), (kb, sb) in zip(s[:-1], s[1:], strict=False):
        if sa > 0 >= sb:
            if evaluate is None:
                kc = ka + sa * (kb - ka) / (sa - sb)
            else:
                kc = float(brentq(lambda k: evaluate(k)["contact_slope"], ka, kb, xtol=1e-6 * K, rtol=1e-10))
            return {**dict(zip(keys, (float(kc), float(kc) / K), strict=False)), "closing_bracket": [ka, kb]}
    why = (
        f"the contact slope dp*/dX at X = 0 does not change sign from + to - over {parameter} in "
        f"[{s[0][0]:g}, {s[-1][0]:g}]"
        if s
        else "no contact slope computed"
    )
    return {**dict.fromkeys(keys), "nulls": dict.fromkeys(keys, why)}


def _cusp(model: Model, parameter: str, res: dict, rows: list[dict]) -> dict:
    """The cusp (where the hysteresis closes) as a bending modulus, and the rows keyed by kappa_eff."""
    out: dict = {}
    nulls: dict[str, str] = {}
    if parameter != "kappa" and any("kappa_eff" in r for r in rows):  # (in kappa the rows are that table)
        out["critical_vs_kappa"] = {}
        for i, r in enumerate(rows):
            key = f"{r.get('kappa_eff', 0.0):.6g}"
            out["critical_vs_kappa"][key] = {
                parameter: r[parameter],
                "upper": r["upper"],
                "lower": r["lower"],
                "width": r["width"],
                "kappa_eff_over_TR2": r.get("kappa_eff_over_TR2", 0.0),
            }
            for k in ("upper", "lower", "width"):
                if r[k] is None:
                    nulls[f"critical_vs_kappa.{key}.{k}"] = res.get("nulls", {}).get(
                        f"critical_vs_{parameter}.{i}.{k}", f"critical_vs_{parameter}.{i}.{k} is null"
                    )
    out["nulls"] = nulls
    c = res.get(f"closing_{parameter}")
    if c is None:
        slopes = [r["contact_slope"] for r in rows if r.get("contact_slope") is not None]
        state = (
            "subcritical (contact slope > 0) throughout"
            if slopes and min(slopes) > 0
            else "supercritical (contact slope <= 0) throughout"
            if slopes and max(slopes) <= 0
            else "no sign change from > 0 to <= 0 of the contact slope"
        )
        vals = [r[parameter] for r in rows]
        why = f"the hysteresis does not close for {parameter} in [{min(vals):g}, {max(vals):g}]: {state}"
        nulls.update({"cusp_kappa": why, "cusp_kappa_over_TR2": why})
        return {**out, "cusp_kappa": None, "cusp_kappa_over_TR2": None, "cusp_kappa_reason": why}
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
        out[f"{name}_vs_N"] = [float(x) if np.isfinite(x) else None for x in q]
        for i in np.flatnonzero(~ok):
            set_null(out, f"{name}_vs_N.{i}", f"critical_vs_N.{i}.{k} is null")
        if ok.sum() >= 3:
            V = np.stack([np.ones(ok.sum()), 1 / N[ok], 1 / N[ok] ** 2], axis=1)
            coef, *_ = np.linalg.lstsq(V, q[ok], rcond=None)
            out[f"{name}_limit"] = float(coef[0])
            out[f"{name}_fit"] = coef.tolist()
        else:
            why = f"fewer than 3 finite {k} critical values to fit a + b/N + c/N^2"
            set_null(out, f"{name}_limit", why)
            set_null(out, f"{name}_fit", why)
    return out


def continuation_study(
    model: Model,
    parameter: str,
    solver: SteadySolver,
    symmetry: str,
    *,
    p_max: float | None = None,
    ds_max: float = 0.05,
    full_space: bool = False,
    compare_at: list[float] | None = None,
    scale: float = 1.0,
) -> ExperimentResult:
    """Pseudo-arclength continuation of the branch from ``parameter`` = 0 (``continuation``).

    ``p_max`` and ``compare_at`` are absolute; ``X_at`` is keyed by value / ``scale``.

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
    cont = continue_model(
        m0, parameter, st, p_range=(0.0, float(hi)), ds_max=ds_max, full_space=full_space, ftol=solver.options.tol
    )
    t = Table(
        "branch",
        ["segment", parameter, "X", "stable"],
        ["0 free/1 held", model.parameter_unit(parameter), "length", "bool"],
    )
    rows = []  # one per branch point
    for seg in cont.segments:
        st_ = seg.branch.stable
        for i, p in enumerate(seg.branch.p):
            X = model.neck_radius(seg.r(i))
            t.add(seg.kind == "held", p, X, st_[i])
            rows.append([p, X, float(st_[i]), seg.kind == "held"])
    res: dict = {"summary": {k: v for k, v in cont.summary().items() if k != "stats"}}
    ends = "; ".join(
        f"{s.kind} segment ended: {s.branch.status} at {parameter} = {s.branch.p[-1]:.6g}" for s in cont.segments
    )
    span = f"{parameter} in [0, {hi:g}] ({ends})"
    if cont.folds:
        f = max(cont.folds, key=lambda d: d[parameter])
        res[f"fold_{parameter}"], res["fold_X"] = f[parameter], f["X"]
    else:
        set_null(res, f"fold_{parameter}", f"no fold on the continued branch, {span}")
        set_null(res, "fold_X", f"no fold on the continued branch, {span}")
    if cont.contacts:
        res[f"contact_{parameter}"] = cont.contacts[0][parameter]
    else:
        set_null(res, f"contact_{parameter}", f"no contact on the continued branch, {span}")
    if cont.releases:
        res[f"release_{parameter}"] = cont.releases[0][parameter]
    else:
        set_null(res, f"release_{parameter}", f"no release on the continued branch, {span}")
    if cont.disagreements:
        res["symmetry_breaking"] = cont.disagreements
    if compare_at and cont.segments:
        seg = cont.segments[0]
        corr = seg.family.corrector()
        pb = np.asarray(seg.branch.p)
        tp = np.asarray(seg.branch.tangent_p)
        rising = np.flatnonzero(np.cumprod(tp > 0))  # the stable branch from p = 0 up to the first fold
        returning = np.flatnonzero((tp < 0) & (np.arange(tp.size) > (rising[-1] if rising.size else -1)))

        def X_on(part: np.ndarray, name: str) -> dict:
            out = {}
            for pc in compare_at:
                k = _key(pc / scale)
                if not part.size or not (pb[part].min() <= pc <= pb[part].max()):
                    lo, hi_ = (pb[part].min(), pb[part].max()) if part.size else (np.nan, np.nan)
                    out[k] = None
                    set_null(
                        res,
                        f"{name}.{k}",
                        f"{parameter} = {pc:.6g} is not on the {name} part of the open "
                        f"branch ({parameter} from {lo:.6g} to {hi_:.6g})",
                    )
                    continue
                i = int(part[np.argmin(np.abs(pb[part] - pc))])
                n = seg.branch.states[i].size
                sol = corr.solve(np.asarray(seg.branch.states[i]), float(pc), np.zeros(n), 1.0, polish=2)
                out[k] = model.neck_radius(seg.family.full(sol.y, float(pc)))
            return out

        res["X_at"] = X_on(rising, "X_at")
        res["X_unstable_at"] = X_on(returning, "X_unstable_at")  # beyond the fold, back towards the contact
    out.results = res
    out.tables.append(t)
    out.stats["continuation_points"] = len(rows)
    out.stats["continuation_newton_iters"] = sum(
        seg.branch.stats.get("corrector_newton_iters", 0) for seg in cont.segments
    )
    out.stats["continuation_max_residual"] = max(
        float(np.max(np.abs(seg.family.G(y, p)))) / model.force_scale
        for seg in cont.segments
        for y, p in zip(seg.branch.states, seg.branch.p, strict=True)
        if y is not None
    )
    return out
