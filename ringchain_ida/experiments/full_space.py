"""The membrane without imposed symmetry: the paper's loop beside the same loop in the full space.

``full_space_study`` runs the quasi-static loop start -> stop -> back_to twice:

symmetric   in the config's unknowns (by default the mirror-symmetric quarter, as the paper's
            figures), each point labelled by its leading eigenvalue in the symmetric unknowns
            and in the full space (sector by sector), so the symmetry-breaking onset shows;
full space  in all 3N unknowns, every relaxation started from a reproducibly perturbed state
            (``sweep.Perturbation``: ``seed``, ``amplitude`` in units of the length scale), so an
            instability is followed as the dynamics would follow it.  The contact rule is the
            geometric one (``solvers.contacts``): for the twist the whole chain is held off the
            y axis, so a neck can form anywhere.

It also gives the leading full-space eigenvalue of the symmetric open branch at the values
``rates_at`` (``full_space_rate``), where the full-space up leg first leaves the symmetric
branch (``full_space_upper_critical_parameter``), each jump of the full-space loop with the
positions of the necks of the state it lands in (``full_space_jumps``), and the states it
lands in (plot data ``landing``: profiles in 2D and 3D).

Results are named with the parameter: for phi0 ``full_space_upper_critical_phi0``.
"""

from __future__ import annotations

import math

import numpy as np

from ..model.base import Model
from ..model.problem import Constraints
from ..solvers.stability import label
from ..solvers.steady import SteadySolver
from .base import ExperimentAborted, ExperimentResult, Table, no_progress, set_null
from .dynamics import prepare
from .studies import loop_legs
from .sweep import LegAborted, Perturbation, SweepLeg, critical_from_legs, instability_onset, leg_table, run_leg

FULL = "none"


def _key(v: float) -> str:
    return f"{v:g}"


def _loop(
    model: Model,
    parameter: str,
    start: float,
    stop: float,
    step: float,
    back_to: float | None,
    solver: SteadySolver,
    symmetry: str,
    *,
    with_stability: bool,
    perturb: Perturbation | None,
    progress,
    tag: str,
) -> dict[str, SweepLeg]:
    """The loop's legs {"up", "down"} (states kept); a failure raises LegAborted with the legs so far."""
    st = prepare(model, parameter, start, solver, symmetry, step=max(5.0 * abs(step), 0.05))
    return loop_legs(
        model,
        parameter,
        st,
        (start, stop, step, back_to),
        solver,
        desc=f"{tag} {parameter}",
        with_stability=with_stability,
        keep_states=True,
        progress=progress,
        perturb=perturb,
    )


def rates(model: Model, parameter: str, values: list[float], solver: SteadySolver, symmetry: str) -> dict:
    """The leading full-space eigenvalue of the symmetric open branch at each value (and its sectors)."""
    out, sectors, X = {}, {}, {}
    st = None
    for v in sorted(values):
        st = (
            prepare(model, parameter, v, solver, symmetry, step=0.05)
            if st is None
            else run_leg(model, parameter, [float(v)], st, solver).last
        )
        lab = label(st.problem, st.r, full_space=True)
        out[_key(v)] = lab.leading_full
        sectors[_key(v)] = [list(s) for s in lab.sectors]
        X[_key(v)] = st.X
    return {"rate": out, "sectors": sectors, "X": X, "rate_scale": model.rate_scale}


def full_space_study(
    model: Model,
    parameter: str,
    start: float,
    stop: float,
    step: float,
    back_to: float | None,
    solver: SteadySolver,
    symmetry: str,
    *,
    seed: int = 1,
    amplitude: float = 1e-4,
    rates_at: list[float] | None = None,
    with_stability: bool = True,
    progress=no_progress,
) -> ExperimentResult:
    """The symmetric and the full-space loops, the full-space rates and jumps (module docstring)."""
    out = ExperimentResult()
    perturb = Perturbation(seed, amplitude)
    full_solver = SteadySolver(solver.options.with_(symmetry=FULL))
    loops: dict[str, dict[str, SweepLeg]] = {}
    try:
        loops["symmetric"] = _loop(
            model,
            parameter,
            start,
            stop,
            step,
            back_to,
            solver,
            symmetry,
            with_stability=with_stability,
            perturb=None,
            progress=progress,
            tag="symmetric",
        )
        loops["full"] = _loop(
            model,
            parameter,
            start,
            stop,
            step,
            back_to,
            full_solver,
            FULL,
            with_stability=with_stability,
            perturb=perturb,
            progress=progress,
            tag="full space",
        )
    except LegAborted as exc:
        which = "symmetric" if "symmetric" not in loops else "full"
        loops[which] = getattr(exc, "legs", {"aborted": exc.leg})
        _tables(out, loops, parameter)
        raise ExperimentAborted(exc.reason, out) from exc
    _tables(out, loops, parameter)
    res: dict = {}
    inc = lambda legs: (legs.get("up"), legs.get("down")) if step > 0 else (legs.get("down"), legs.get("up"))  # noqa: E731
    res["symmetric_loop"] = critical_from_legs(*inc(loops["symmetric"]), parameter)
    res["symmetric_loop"]["jumps"] = _jumps(loops["symmetric"])
    if with_stability and "up" in loops["symmetric"]:
        onset = instability_onset(loops["symmetric"]["up"], tol=1e-9 * model.rate_scale)  # as ``Stability.stable``
        res["full_space_onset"] = onset
        res[f"full_space_onset_{parameter}"] = _interpolated_onset(loops["symmetric"]["up"], 1e-9 * model.rate_scale)
    full = loops["full"]
    jumps = _jumps(full)
    dep = _departure(loops["symmetric"].get("up"), full.get("up"), model.length_scale)
    if dep is not None and not any(j["leg"] == "up" and j["from"] <= dep["from"] for j in jumps):
        jumps.insert(0, dep)  # left the symmetric branch without a jump in X or holds (e.g. the planar ring turning)
    res["full_space_jumps"] = jumps
    first = next((j for j in jumps if j["leg"] == "up"), None)
    res[f"full_space_upper_critical_{parameter}"] = first["from"] if first else None
    res["full_space_loop"] = critical_from_legs(*inc(full), parameter)
    for name, leg in full.items():
        res["full_space_loop"][f"X_{name}"] = {_key(round(p.value, 12)): p.X for p in leg.points}
    if full.get("up") is not None and full["up"].last is not None:
        last = full["up"].last
        _winding(res, "full_space_winding_top", model, last.r, last.problem.constraints)
    if full.get("down") is not None and full["down"].last is not None:
        last = full["down"].last
        _winding(res, "full_space_winding_end", model, last.r, last.problem.constraints)
    if rates_at:
        rr = rates(model, parameter, list(rates_at), solver, symmetry)
        res["full_space_rate"] = rr["rate"]
        res["full_space_rate_sectors"] = rr["sectors"]
        res["full_space_rate_over_rate_scale"] = {k: v / rr["rate_scale"] for k, v in rr["rate"].items()}
    out.results = res
    out.plot_data["landing"] = _landing(model, full, parameter, [j for j in jumps if j["kind"] == "departure"])
    out.plot_data["start_state"] = loops["symmetric"]["up"].states[0] if loops["symmetric"].get("up") else None
    return out


def _winding(res: dict, key: str, model: Model, r: np.ndarray, c: Constraints) -> None:
    """``res[key]``: the model's winding numbers of r, or null where the model defines none."""
    w = model.winding(r, c)
    if w is None:
        set_null(res, key, "the model defines no winding number (no axis the chain winds about)")
    else:
        res[key] = [float(x) for x in w]


def _jumps(legs: dict[str, SweepLeg]) -> list[dict]:
    keep = ("kind", "from", "to", "X_before", "X_after", "necks_after", "holds_after")
    return [{"leg": name, **{k: j[k] for k in keep if k in j}} for name, leg in legs.items() for j in leg.jumps]


DEPARTURE = 1e-3
"""The full-space state has left the symmetric branch when its half distance r (Fig. 2b) differs by
more than DEPARTURE x the length scale (r is blind to rigid translations and rotations)."""


def _departure(sym: SweepLeg | None, full: SweepLeg | None, scale: float) -> dict | None:
    """The first step of the full-space up leg whose state is no longer the symmetric leg's state."""
    if sym is None or full is None:
        return None
    ref = {round(p.value, 12): p for p in sym.points}
    prev = None
    for p in full.points:
        q = ref.get(round(p.value, 12))
        if q is not None and (abs(p.r - q.r) > DEPARTURE * scale or p.held != q.held):
            if prev is None:
                return None
            return {
                "leg": "up",
                "kind": "departure",
                "from": prev.value,
                "to": p.value,
                "X_before": prev.X,
                "X_after": p.X,
                "necks_after": list(p.necks),
                "holds_after": list(p.holds),
            }
        prev = p
    return None


def _interpolated_onset(leg: SweepLeg, tol: float = 0.0) -> float | None:
    """Where the full-space leading rate of the open branch crosses 0 (linear between grid points)."""
    pts = [p for p in leg.points if p.leading_full is not None and not p.held]
    for a, b in zip(pts[:-1], pts[1:], strict=False):
        if a.leading_full <= tol < b.leading_full:
            return float(a.value + (b.value - a.value) * (-a.leading_full) / (b.leading_full - a.leading_full))
    return None


def _landing(model: Model, legs: dict[str, SweepLeg], parameter: str, extra: list[dict] = ()) -> list[dict]:
    """The states each jump of the full-space loop lands in (and each leg's last state)."""
    out = []
    for name, leg in legs.items():
        vals = [p.value for p in leg.points]
        for j in [*[e for e in extra if e["leg"] == name], *leg.jumps]:
            k = vals.index(j["to"])
            out.append(
                {
                    "leg": name,
                    parameter: j["to"],
                    "kind": j["kind"],
                    "r": leg.states[k],
                    "necks": j.get("necks_after", []),
                }
            )
        if leg.points:
            out.append(
                {
                    "leg": name,
                    parameter: leg.points[-1].value,
                    "kind": "end",
                    "r": leg.states[-1],
                    "necks": leg.points[-1].necks,
                }
            )
    return out


def _tables(out: ExperimentResult, loops: dict, parameter: str) -> None:
    for loop, legs in loops.items():
        for name, leg in legs.items():
            t = leg_table(f"{loop}_{name}", leg, "down" if name == "down" else "up")
            t.columns.append("n_holds")
            t.units.append("1")
            t.columns.append("neck_y")
            t.units.append("length")
            for row, p in zip(t.rows, leg.points, strict=True):
                row.append(float(len(p.holds)))
                row.append(float(p.necks[0]) if p.necks else math.nan)
            out.tables.append(t)
    land = Table(
        "landing_profiles",
        [parameter, "i", "x", "y", "z", "r_i"],
        ["rad" if parameter == "phi0" else "force", "1", "length", "length", "length", "length"],
    )
    for legs in loops.get("full", {}).values():
        vals = [p.value for p in legs.points]
        for j in legs.jumps:
            r = legs.states[vals.index(j["to"])]
            n = r.shape[0]
            land.extend(np.column_stack([np.full(n, j["to"]), np.arange(1, n + 1), r, np.hypot(r[:, 0], r[:, 2])]))
    out.tables.append(land)
