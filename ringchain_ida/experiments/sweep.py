"""Quasi-static sweeps of F or phi0, and the jumps they pass (Figs. 2b, 4c, 5, 6a/c, 7).

At each step the previous state evolves by the dynamics at the new parameter value
(CVODE relaxation with contact and release events) and is then polished (KINSOL).
With ``accelerate=True`` a Newton step from the previous state is tried first and
accepted only when it provably stays on the branch the dynamics follow at this
resolution: KINSOL converged from the previous state, the new state obeys the
contact rule, and it is linearly stable in the same unknowns (so the previous
state, a small step away, relaxes to it).  Anything else falls back to relaxation.

With ``perturb`` (a ``Perturbation``: a seed and an amplitude in units of the length scale)
every relaxation starts from the previous state plus a small random displacement of the
unknowns, reproducible from the seed: where the branch is stable it decays (the steady state
is the same), where it is unstable (e.g. a symmetry-breaking instability in the full space)
the state leaves it as the dynamics would, at the linear rate, instead of from round-off.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..model.base import Model
from ..solvers import contacts
from ..solvers.errors import SolverError
from ..solvers.stability import Label, label
from ..solvers.steady import SteadySolver, SteadyState
from .base import Table, no_progress


@dataclass(frozen=True)
class Perturbation:
    """A reproducible small displacement of the unknowns before each relaxation of a sweep."""

    seed: int
    amplitude: float  # in units of the model's length scale

    def rng(self) -> np.random.Generator:
        return np.random.default_rng(self.seed)


@dataclass
class SweepPoint:
    value: float
    X: float
    r: float
    held: bool
    residual: float
    method: str
    leading: float | None = None
    leading_full: float | None = None
    stable: bool | None = None
    stable_full: bool | None = None
    sector: tuple[int, int] | None = None  # symmetry sector of the leading full-space eigenvalue
    sectors: list[tuple[int, int]] = field(default_factory=list)  # all sectors tied for it
    necks: list[float] = field(default_factory=list)  # where the holds are (``Model.neck_positions``)
    holds: list[str] = field(default_factory=list)  # the holds in words


@dataclass
class SweepLeg:
    """One monotone leg of a sweep: its points, the final state, the jumps seen."""

    parameter: str
    points: list[SweepPoint] = field(default_factory=list)
    states: list[np.ndarray] = field(default_factory=list)
    jumps: list[dict] = field(default_factory=list)
    last: SteadyState | None = None


class LegAborted(Exception):
    """A sweep leg stopped by a solver failure or Ctrl-C; ``leg`` holds the points so far."""

    def __init__(self, reason: str, leg: SweepLeg) -> None:
        super().__init__(reason)
        self.reason, self.leg = reason, leg


def _newton_step(
    solver: SteadySolver,
    model: Model,
    prev: SteadyState,
    warm: Label | None = None,
    full_space: bool = False,
    track: bool = True,
) -> tuple[SteadyState, Label] | None:
    """Newton from the previous state; None unless the result is a stable, rule-abiding state.

    ``warm``: the previous point's label (its spectrum warm-starts this one's, ``stability.label``);
    ``full_space``: label an open state in the full space too (held states in the symmetric unknowns only),
    so that a sweep's label is the one the next point tracks from; ``track``: see ``stability.label``.
    """
    c = prev.problem.constraints
    try:
        st = solver.polish_only(model, prev.r, c)
    except SolverError:
        return None
    if st.stages[-1].get("newton_iters", 99) > 6:
        return None
    if contacts.violation(st.problem, st.r, ref=prev.r) is not None:
        return None
    lab = label(st.problem, st.r, full_space=full_space and not st.held, warm=warm, track=track)
    return (st, lab) if lab.stable else None


def _flipped(a: Label, b: Label) -> bool:
    """The verdict changed between two labels (symmetric or full space)."""
    return a.stable != b.stable or (
        a.stable_full is not None and b.stable_full is not None and a.stable_full != b.stable_full
    )


def _backfill(pt: SweepPoint, lab: Label) -> None:
    """The computed rates of a point whose verdict was carried over (the last one before a change of verdict:
    the onset of an instability is interpolated between computed rates on both sides)."""
    pt.leading, pt.stable, pt.stable_full = lab.leading, lab.stable, lab.stable_full
    if lab.leading_full is not None:
        pt.leading_full, pt.sector = lab.leading_full, lab.sectors[0] if lab.sectors else None
        pt.sectors = list(lab.sectors)


def _classify(prev: SweepPoint, cur: SweepPoint) -> str | None:
    if prev.held != cur.held:
        return "contact" if cur.held else "release"
    if len(prev.holds) != len(cur.holds):
        return "contact" if len(cur.holds) > len(prev.holds) else "release"
    scale = max(abs(prev.X), abs(cur.X), 1e-12)
    if abs(cur.X - prev.X) > 0.5 * scale:
        return "jump"
    return None


def run_leg(
    model: Model,
    parameter: str,
    values: Sequence[float],
    start: SteadyState,
    solver: SteadySolver,
    *,
    accelerate: bool = True,
    with_stability: bool = False,
    keep_states: bool = False,
    progress=no_progress,
    desc: str = "sweep",
    perturb: Perturbation | None = None,
) -> SweepLeg:
    """Step ``parameter`` through ``values`` from the steady state ``start``.

    ``perturb``: start every relaxation from a reproducibly perturbed state (module docstring).
    A solver failure or Ctrl-C raises ``LegAborted`` carrying the points done so far.
    """
    leg = SweepLeg(parameter, last=start)
    try:
        _steps(leg, model, parameter, values, solver, accelerate, with_stability, keep_states, progress, desc, perturb)
    except SolverError as exc:
        raise LegAborted(str(exc), leg) from exc
    except KeyboardInterrupt as exc:
        at = leg.points[-1].value if leg.points else values[0]
        raise LegAborted(f"interrupted (Ctrl-C) after {parameter} = {at:g}", leg) from exc
    return leg


def _steps(
    leg: SweepLeg,
    model: Model,
    parameter: str,
    values: Sequence[float],
    solver: SteadySolver,
    accelerate: bool,
    with_stability: bool,
    keep_states: bool,
    progress,
    desc: str,
    perturb: Perturbation | None = None,
) -> None:
    prev = leg.last
    prev_pt: SweepPoint | None = None
    warm: Label | None = None  # the previous point's label: a warm start for this one's spectrum
    rng = perturb.rng() if perturb is not None else None
    for v in progress(values, total=len(values), desc=desc):
        m = model.with_(**{parameter: float(v)})
        # a verdict unstable in the full space is not carried over: its rates are reported (the loop figures mark
        # the unstable points by leading_full > 0); stable ones are, their rates null
        track = warm is None or warm.stable_full is not False
        accepted = _newton_step(solver, m, prev, warm, with_stability, track) if accelerate else None
        method = "newton"
        st, stab = accepted if accepted is not None else (None, None)
        if stab is not None and not with_stability:
            warm = stab
        if st is None:
            method = "relax"
            r0 = prev.r
            if rng is not None:
                r0 = perturbed(prev.problem, prev.r, rng, perturb.amplitude * m.length_scale)
            try:
                st = solver.solve(m, r0, prev.problem.constraints)
            except SolverError as exc:
                raise SolverError(exc.stage, exc.flag, f"{exc.meaning} (at {parameter} = {v:g})") from exc
        pt = SweepPoint(
            float(v),
            st.X,
            st.half_distance,
            st.held,
            st.residual,
            method,
            necks=m.neck_positions(st.r, st.problem.constraints),
            holds=[contacts.describe(h) for h in contacts.holds(st.problem.constraints)],
        )
        if with_stability:
            # the full space on the open branch only (the held one is a rigid rotation of the untwisted cells)
            if stab is not None and (stab.stable_full is not None) == (not st.held):
                lab = stab  # the Newton step's label, in the space asked for
            else:
                lab = label(
                    st.problem,
                    st.r,
                    full_space=not st.held,
                    symmetric=stab.symmetric if stab else None,
                    warm=warm,
                    track=track,
                )
            if prev_pt is not None and warm is not None and warm.inferred and _flipped(warm, lab):
                _backfill(
                    prev_pt,
                    label(prev.problem, prev.r, full_space=warm.stable_full is not None, warm=warm, track=False),
                )
            warm = lab
            pt.leading, pt.stable, pt.stable_full = lab.leading, lab.stable, lab.stable_full
            if lab.leading_full is not None:
                pt.leading_full, pt.sector = lab.leading_full, lab.sectors[0] if lab.sectors else None
                pt.sectors = list(lab.sectors)
        if prev_pt is not None:
            kind = _classify(prev_pt, pt)
            if kind:
                leg.jumps.append(
                    {
                        "kind": kind,
                        "from": prev_pt.value,
                        "to": pt.value,
                        "X_before": prev_pt.X,
                        "X_after": pt.X,
                        "r_before": prev_pt.r,
                        "r_after": pt.r,
                        "necks_after": list(pt.necks),
                        "holds_after": list(pt.holds),
                    }
                )
        leg.points.append(pt)
        if keep_states:
            leg.states.append(st.r.copy())
        prev, prev_pt = st, pt
        leg.last = prev


def perturbed(problem, r: np.ndarray, rng: np.random.Generator, size: float) -> np.ndarray:
    """r plus ``size`` x a standard normal displacement of the unknowns (the constraints kept)."""
    y = problem.free(r)
    return problem.full(y + size * rng.standard_normal(y.size))


def grid(start: float, stop: float, step: float) -> np.ndarray:
    """start, start + step, ... up to stop (inclusive within 1e-9 of a step), signed step."""
    n = int(np.floor((stop - start) / step + 1e-9))
    return np.round(start + step * np.arange(n + 1), 12)


def leg_table(name: str, leg: SweepLeg, direction: str) -> Table:
    """The leg as a table; stability columns NaN where not labelled, rates NaN where carried over."""
    unit = {"phi0": "rad"}.get(leg.parameter, "force")
    t = Table(
        name,
        [
            leg.parameter,
            "X",
            "r",
            "held",
            "residual",
            "newton",
            "stable",
            "stable_full",
            "leading",
            "leading_full",
            "direction",
        ],
        [unit, "length", "length", "bool", "force_scale", "bool", "bool", "bool", "1/time", "1/time", "+1 up/-1 down"],
    )
    sgn = 1.0 if direction == "up" else -1.0

    def num(v) -> float:
        return np.nan if v is None else float(v)

    for p in leg.points:
        t.add(
            p.value,
            p.X,
            p.r,
            p.held,
            p.residual,
            p.method == "newton",
            num(p.stable),
            num(p.stable_full),
            num(p.leading),
            num(p.leading_full),
            sgn,
        )
    return t


def critical_from_legs(up: SweepLeg | None, down: SweepLeg | None, parameter: str) -> dict:
    """Grid critical values, reported on the open side of the jump as the paper does.

    Upper: the last value of the up leg before the contact (the paper's "becomes
    unstable at F = 1.685 and r jumps from r = 0.503"); lower: the first value of the
    down leg after the release ("becomes unstable at F = 1.595 and r jumps from 0 to
    r = 0.978").  Both are grid values, within one step of the exact thresholds.
    A value the legs do not show is null, with its reason in ``nulls``.
    """
    out: dict = {}
    nulls: dict[str, str] = {}
    if up is not None:
        j = next((j for j in up.jumps if j["kind"] == "contact"), None)
        out[f"upper_critical_{parameter}"] = j["from"] if j else None
        out["r_before_split"] = j["r_before"] if j else None
        out["X_before_split"] = j["X_before"] if j else None
        if j is None:
            why = _no_jump(up, "contact", held_first=True)
            nulls.update({f"upper_critical_{parameter}": why, "r_before_split": why, "X_before_split": why})
    if down is not None:
        j = next((j for j in down.jumps if j["kind"] == "release"), None)
        out[f"lower_critical_{parameter}"] = j["to"] if j else None
        out["r_after_merge"] = j["r_after"] if j else None
        out["X_after_merge"] = j["X_after"] if j else None
        if j is None:
            why = _no_jump(down, "release", held_first=False)
            nulls.update({f"lower_critical_{parameter}": why, "r_after_merge": why, "X_after_merge": why})
    if nulls:
        out["nulls"] = nulls
    return out


def _no_jump(leg: SweepLeg, kind: str, held_first: bool) -> str:
    """Why a leg shows no contact (or release): where it started and what it stayed on."""
    if not leg.points:
        return f"the leg has no points (no {kind})"
    a, b = leg.points[0], leg.points[-1]
    span = f"{leg.parameter} from {a.value:g} to {b.value:g}"
    if held_first and a.held:
        return f"the sweep starts beyond the fold: held at its first point ({leg.parameter} = {a.value:g}), no {kind}"
    if not held_first and not a.held:
        return f"the leg starts open ({leg.parameter} = {a.value:g}): nothing to release"
    state = "held" if a.held else "open"
    return f"no {kind} on the leg ({span}): it stays {state}"


def instability_onset(leg: SweepLeg, tol: float = 0.0) -> dict | None:
    """The first point of a leg whose full-space leading eigenvalue is above ``tol`` (open branch)."""
    for p in leg.points:
        if p.leading_full is not None and not p.held and p.leading_full > tol:
            return {
                "value": p.value,
                "X": p.X,
                "leading_full": p.leading_full,
                "sector": list(p.sector) if p.sector else None,
                "sectors": [list(s) for s in p.sectors],
            }
    return None
