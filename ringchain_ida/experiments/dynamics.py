"""Dynamics: the CVODE trajectory of one relaxation, recorded at chosen output times (movies).

A steady state is prepared at ``parameter = from_value`` (quasi-statically from 0, as the
sweeps do), the parameter is set to ``to_value``, and the state relaxes by the dynamics
(CVODE, BDF) until it is steady again.  Contact and release are followed as in
``SteadySolver.solve``: at a 'contact' event the forced pair is held on the axis
(``Constraints(hold=True)``) and the relaxation continues from the event state; at a
'release' event the hold ends.

The trajectory is integrated twice, identically: the first pass records every internal
step (time, X, r, hold) and so finds the end time and the path length; the second pass
interpolates the states linearly between internal steps at the frame times, so memory
stays O(frames x N) whatever the number of steps.  Frame times are

``linear``     0, T/(n-1), ..., T
``geometric``  0 and n-1 times geometrically spaced from the first step (or 1e-5 T) to T
``motion``     equal increments of the path length sum_k rms|r(t_k+1) - r(t_k)| (the frames
               crowd where the membrane moves, e.g. the pinch just before the contact)

with T the time the state is steady (or ``t_max``).

The trajectory may run in other unknowns than the steady state it starts from
(``trajectory_symmetry``, e.g. the full space from a mirror-symmetric state), from the state
displaced along its leading full-space eigenmode (``perturbation: mode``) or randomly
(``random``), by ``amplitude`` x the length scale.  The growth rate of the distance from the
start state is then measured from the trajectory (``growth_rate``) and set beside the
eigenvalue (``leading_rate``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ..model.base import Model
from ..model.problem import Constraints, Problem
from ..solvers import contacts
from ..solvers.errors import SolverError
from ..solvers.relax import relax
from ..solvers.steady import SteadySolver, SteadyState
from .base import ExperimentResult, Table, set_null
from .states import start_state
from .sweep import grid, run_leg

SPACINGS = ("linear", "geometric", "motion")
END_TOL = 1e-7
"""A trajectory ends at max|dr/dt| <= END_TOL x force scale (or the solver's relax_tol, if smaller)."""


@dataclass
class Trajectory:
    """Frames of one relaxation: ``times`` (n,), full ``states`` (n, N, 3), ``held`` (n,).

    ``trace`` has one row per internal CVODE step (and t = 0): t, X, r, held, path length.
    ``events`` lists the contact/release switches ({"kind", "t"}); ``status`` is 'steady'
    or 't_max'.
    """

    model: Model
    times: np.ndarray
    states: np.ndarray
    held: np.ndarray
    trace: np.ndarray
    events: list[dict] = field(default_factory=list)
    status: str = "steady"
    stats: dict = field(default_factory=dict)
    constraints: Constraints | None = None  # the holds at the end
    deviation: np.ndarray | None = None  # (steps + 1, 2): t, max |r(t) - reference| (``record(reference=)``)

    @property
    def t_end(self) -> float:
        return float(self.trace[-1, 0])

    @property
    def final(self) -> np.ndarray:
        return self.states[-1]


Observer = Callable[[float, np.ndarray, bool], None]


def _integrate(
    model: Model,
    r0: np.ndarray,
    constraints: Constraints,
    observer: Observer,
    *,
    tol: float,
    rtol: float,
    linsolver: str,
    t_max: float | None,
    max_switches: int = 20,
) -> tuple[str, list[dict], np.ndarray, int, Constraints]:
    """Relax from r0 through the contact rule (``contacts.follow``); observer(t, r, held) after every step.

    Returns (status, events, final state, internal steps).
    """
    clock = {"t0": 0.0, "steps": 0}
    events: list[dict] = []
    limit = math.inf if t_max is None else float(t_max)

    def run(problem: Problem, r: np.ndarray) -> tuple[str, np.ndarray]:
        held, t0 = problem.constraints.held, clock["t0"]

        def obs(t: float, y: np.ndarray) -> None:
            observer(t0 + t, problem.full(y), held)

        remaining = 1e9 if t_max is None else max(limit - t0, 0.0)
        rr = relax(problem, problem.free(r), tol=tol, rtol=rtol, linsolver=linsolver, t_max=remaining, observer=obs)
        clock["steps"] += rr.stats.get("steps", 0)
        clock["t0"] += rr.t
        if isinstance(rr.status, contacts.Switch):
            events.append({"kind": rr.status.kind, "t": clock["t0"], "what": contacts.describe(rr.status.what)})
        elif rr.status == "t_max" and t_max is None:
            raise SolverError(
                "relax (CVODE)", None, f"not steady by t = {clock['t0']:.3g} (residual {rr.residual:.2e})"
            )
        return rr.status, problem.full(rr.y)

    status, problem, r = contacts.follow(model, r0, constraints, run, max_switches=max_switches)
    return status, events, r, clock["steps"], problem.constraints


def frame_times(trace: np.ndarray, frames: int, spacing: str, t_max: float | None = None) -> np.ndarray:
    """The output times (see the module docstring) from a first-pass ``trace``."""
    if spacing not in SPACINGS:
        raise ValueError(f"spacing must be one of {SPACINGS}, got {spacing!r}")
    if frames < 2:
        raise ValueError(f"need at least 2 frames, got {frames}")
    t, s = trace[:, 0], trace[:, 4]
    T = float(t[-1]) if t_max is None else min(float(t_max), float(t[-1]))
    if T <= 0.0:
        return np.zeros(frames)
    if spacing == "linear":
        return np.linspace(0.0, T, frames)
    if spacing == "geometric":
        first = float(t[1]) if t.size > 1 else T
        t1 = min(max(first, 1e-5 * T), T)
        return np.concatenate([[0.0], np.geomspace(t1, T, frames - 1)])
    s_end = float(np.interp(T, t, s))
    if s_end <= 0.0:
        return np.linspace(0.0, T, frames)
    keep = np.concatenate([[True], np.diff(s) > 0])  # s(t) strictly increasing for the inverse
    out = np.interp(np.linspace(0.0, s_end, frames), s[keep], t[keep])
    out[0], out[-1] = 0.0, T
    return out


def record(
    model: Model,
    r0: np.ndarray,
    constraints: Constraints,
    *,
    frames: int = 60,
    spacing: str = "linear",
    t_max: float | None = None,
    tol: float = 1e-7,
    rtol: float = 1e-8,
    linsolver: str = "auto",
    reference: np.ndarray | None = None,
    max_switches: int = 20,
) -> Trajectory:
    """The relaxation of ``r0`` under ``model`` (contact/release followed), at ``frames`` output times.

    ``reference``: a state whose distance max_i |r_i(t) - reference_i| is recorded at every step.
    """
    wall0 = time.perf_counter()
    opts = dict(tol=tol, rtol=rtol, linsolver=linsolver, t_max=t_max, max_switches=max_switches)
    r0 = np.asarray(r0, float)
    rows: list[list[float]] = []
    dev: list[list[float]] = []
    last = {"r": r0, "s": 0.0}

    def first(t: float, r: np.ndarray, held: bool) -> None:
        d = float(np.sqrt(np.mean(np.sum((r - last["r"]) ** 2, axis=1))))
        last["r"], last["s"] = r, last["s"] + d
        rows.append([t, model.neck_radius(r), model.half_distance(r), float(held), last["s"]])
        if reference is not None:
            dev.append([t, float(np.abs(r - reference).max())])

    rows.append([0.0, model.neck_radius(r0), model.half_distance(r0), float(constraints.held), 0.0])
    if reference is not None:
        dev.append([0.0, float(np.abs(r0 - reference).max())])
    status, events, r_end, steps, c_end = _integrate(model, r0, constraints, first, **opts)
    trace = np.asarray(rows, float)
    times = frame_times(trace, frames, spacing, t_max)

    states = np.empty((frames, *r0.shape))
    held = np.zeros(frames, bool)
    prev = {"t": 0.0, "r": r0, "h": constraints.held, "k": 0}

    def fill(t: float, r: np.ndarray, h: bool) -> None:
        k = prev["k"]
        while k < frames and times[k] <= t:
            dt = t - prev["t"]
            w = 0.0 if dt <= 0 else (times[k] - prev["t"]) / dt
            states[k] = (1.0 - w) * prev["r"] + w * r
            held[k] = h if w > 0.5 else prev["h"]
            k += 1
        prev.update(t=t, r=r, h=h, k=k)

    fill(0.0, r0, constraints.held)
    _integrate(model, r0, constraints, fill, **opts)
    for k in range(prev["k"], frames):  # frames at or beyond the last step: the final state
        states[k], held[k] = prev["r"], prev["h"]
    stats = {"trajectory_steps": steps, "trajectory_wall": time.perf_counter() - wall0}
    return Trajectory(
        model,
        times,
        states,
        held,
        trace,
        events,
        status,
        stats,
        c_end,
        np.asarray(dev, float) if reference is not None else None,
    )


def prepare(
    model: Model, parameter: str, value: float, solver: SteadySolver, symmetry: str, step: float = 0.05
) -> SteadyState:
    """The steady state at ``parameter = value``, reached quasi-statically from 0 in ``step``s."""
    r0, c = start_state(model, solver, symmetry)
    st = solver.solve(model.with_(**{parameter: 0.0}), r0, c)
    if value == 0.0:
        return st
    values = [float(v) for v in grid(0.0, value, math.copysign(abs(step), value))[1:]]
    if not values or abs(values[-1] - value) > 1e-12:
        values.append(float(value))
    leg = run_leg(model, parameter, values, st, solver)
    assert leg.last is not None
    return leg.last


PERTURBATIONS = ("none", "mode", "random")


def leading_mode(
    model: Model, r: np.ndarray, constraints: Constraints, sector: tuple[int, int] | None = None
) -> tuple[np.ndarray, float, tuple[int, int]]:
    """The leading eigenmode of the full-space Jacobian at the symmetric state r: (displacement (n_sites, 3)
    with max |.| = 1, its eigenvalue, its sector).  By default the sector of the leading rate (the first
    of tied ones, ``stability.label``); the mode is computed in that sector's unknowns and mapped back."""
    import scipy.sparse.linalg as spla

    from ..solvers.stability import label

    if sector is None:
        lab = label(Problem(model, constraints), r, full_space=True)
        sector = tuple(lab.sectors[0]) if lab.sectors else (1, 1)
    prob = Problem(model, constraints.with_(sector=tuple(sector)))
    J = prob.jac_matrix_at(r).tocsc()
    n = J.shape[0]
    if n <= 400:
        vals, vecs = np.linalg.eig(J.toarray())
    else:
        v0 = np.random.default_rng(20261216).standard_normal(n)
        vals, vecs = spla.eigs(J, k=6, sigma=0.0137 * model.rate_scale, which="LM", tol=1e-10, maxiter=5000, v0=v0)
    k = int(np.argmax(vals.real))
    v = (prob.dofs.A @ np.real(vecs[:, k])).reshape(-1, 3)
    v /= np.abs(v).max()
    if v.flat[np.argmax(np.abs(v))] < 0:  # a fixed sign: reproducible
        v = -v
    return v, float(vals[k].real), tuple(int(x) for x in sector)


def _growth_rate(dev: np.ndarray, a0: float, scale: float) -> float | None:
    """The exponential rate of the distance from the start state while it grows from 3 a0 to 100 a0
    (and stays below 0.05 x the length scale): a least-squares slope of log(distance) in t."""
    t, d = dev[:, 0], dev[:, 1]
    ok = (d >= 3.0 * a0) & (d <= min(100.0 * a0, 0.05 * scale))
    first_big = np.flatnonzero(d > min(100.0 * a0, 0.05 * scale))
    if first_big.size:
        ok &= np.arange(d.size) < first_big[0]
    if ok.sum() < 4:
        return None
    return float(np.polyfit(t[ok], np.log(d[ok]), 1)[0])


def movie_study(
    model: Model,
    parameter: str,
    from_value: float,
    to_value: float,
    solver: SteadySolver,
    symmetry: str,
    *,
    frames: int = 60,
    spacing: str = "linear",
    t_max: float | None = None,
    ramp_step: float = 0.05,
    tol: float | None = None,
    trajectory_symmetry: str | None = None,
    perturbation: str = "none",
    amplitude: float = 1e-3,
    seed: int = 1,
    mode_sector: tuple[int, int] | None = None,
) -> ExperimentResult:
    """The steady state at ``from_value`` relaxing after the parameter is set to ``to_value``.

    The trajectory ends when max|dr/dt| <= ``tol`` x force scale (default ``END_TOL``, or the
    solver's ``relax_tol`` if smaller), unpolished: the end is where the dynamics are.  It runs in
    the unknowns ``trajectory_symmetry`` (default: those of the start state), from the start state
    perturbed (module docstring).
    """
    if perturbation not in PERTURBATIONS:
        raise ValueError(f"perturbation must be one of {PERTURBATIONS}, got {perturbation!r}")
    out = ExperimentResult()
    start = prepare(model, parameter, from_value, solver, symmetry, ramp_step)
    target = model.with_(**{parameter: float(to_value)})
    c0 = start.problem.constraints
    if trajectory_symmetry is not None and trajectory_symmetry != c0.symmetry:
        c0 = c0.with_(symmetry=trajectory_symmetry, sector=(1, 1))
    r0, extra = start.r, {}
    a0 = amplitude * model.length_scale
    if perturbation == "mode":
        v, rate, sector = leading_mode(target, start.r, start.problem.constraints, mode_sector)
        r0 = start.r + a0 * v
        extra.update(leading_rate=rate, mode_sector=list(sector), rate_scale=model.rate_scale)
    elif perturbation == "random":
        from .sweep import perturbed

        r0 = perturbed(Problem(target, c0), start.r, np.random.default_rng(seed), a0)
    if perturbation != "none":
        p0 = Problem(target, c0)
        r0 = p0.full(p0.free(r0))  # the perturbation in the trajectory's unknowns
    traj = record(
        target,
        r0,
        c0,
        frames=frames,
        spacing=spacing,
        t_max=t_max,
        tol=min(END_TOL, solver.options.relax_tol) if tol is None else tol,
        rtol=solver.options.rtol,
        linsolver=solver.options.linsolver,
        reference=start.r if perturbation != "none" else None,
        max_switches=solver.options.max_switches,
    )
    unit = model.parameter_unit(parameter)
    ft = Table("frames", ["frame", "t", "X", "r", "held", parameter], ["1", "time", "length", "length", "bool", unit])
    for k, (t, r, h) in enumerate(zip(traj.times, traj.states, traj.held, strict=True)):
        ft.add(k, t, model.neck_radius(r), model.half_distance(r), h, to_value)
    tt = Table("trace", ["t", "X", "r", "held", "path_length"], ["time", "length", "length", "bool", "length"])
    tt.rows = traj.trace.tolist()
    contact = next((e["t"] for e in traj.events if e["kind"] == "contact"), None)
    res = {
        "parameter": parameter,
        "from_value": from_value,
        "to_value": to_value,
        "X_start": start.X,
        "r_start": start.half_distance,
        "held_start": start.held,
        "X_end": model.neck_radius(traj.final),
        "r_end": model.half_distance(traj.final),
        "held_end": bool(traj.held[-1]),
        "t_contact": contact,
        "t_end": traj.t_end,
        "status": traj.status,
        "events": traj.events,
        "frames": frames,
        "spacing": spacing,
        "steps": traj.stats["trajectory_steps"],
    }
    if contact is None:
        set_null(res, "t_contact", f"no contact in the trajectory (t = 0 .. {traj.t_end:.6g}, status {traj.status})")
    c_end = traj.constraints if traj.constraints is not None else c0
    end = Problem(target, c_end)
    res["residual_end"] = end.residual(end.free(traj.final))
    if traj.held[-1]:
        res.update(model.split_checks(traj.final))
    if perturbation != "none":
        res.update(extra)
        res["perturbation"], res["amplitude"] = perturbation, amplitude
        res["growth_rate"] = _growth_rate(traj.deviation, a0, model.length_scale)
        res["necks_end"] = model.neck_positions(traj.final, c_end)
        res["holds_end"] = [contacts.describe(h) for h in contacts.holds(c_end)]
        w0, w1 = model.winding(r0, c0), model.winding(traj.final, c_end)
        if w0 is not None:
            res["winding_start"], res["winding_end"] = [float(x) for x in w0], [float(x) for x in w1]
        dt = Table("deviation", ["t", "distance"], ["time", "length"])
        dt.rows = traj.deviation.tolist()
        out.tables.append(dt)
    out.results = res
    out.tables += [ft, tt]
    out.stats.update(traj.stats)
    out.plot_data = {
        "times": traj.times,
        "states": traj.states,
        "held": traj.held,
        "trace": traj.trace,
        "events": traj.events,
        "parameter": parameter,
        "from_value": from_value,
        "to_value": to_value,
        "model": target,
    }
    return out
