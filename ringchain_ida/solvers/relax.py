"""Relaxation: CVODE (scikit-sundae, BDF) on dy/dt = S f(A y + b) with the analytic Jacobian.

The linear solver is SUNDIALS' sparse direct solver ('sparse', SuperLU_MT) fed the
analytic Jacobian through scikit-sundae's 1D CSC template on the banded pattern of
``DofMap`` (memory O(N)).  ``linsolver='band'`` instead lets SUNDIALS build the band
Jacobian by difference quotients (no (3N)^2 template either).  scikit-sundae's band
path with a user jacfn allocates a dense (3N)^2 array, so it is never used here.

Contact, release and slide are CVODE root-finding events (the rule is ``contacts``: its
``Tracker`` gives the event functions and carries their memory from step to step, and
checks the chain's topology); the steady state is declared on the residual
max|dy/dt| / force_scale after each internal step.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from sksundae.cvode import CVODE

from ..model.problem import Problem
from .contacts import Switch, Tracker
from .errors import SolverError

AUTO_BAND_N = 20_000
"""linsolver 'auto': above this many unknowns CVODE uses SUNDIALS' band LU (difference-quotient Jacobian:
ml + mu + 1 right-hand sides per Jacobian, a few Jacobians per relaxation) instead of SuperLU_MT; at
N = 10^6 (750 000 unknowns) a relaxation from the circle takes 6.6 s instead of 14.8 s."""

PREFILTER = 100.0
"""The residual is evaluated after a CVODE step only when the step's mean velocity is below PREFILTER x tol
(near a steady state the velocity decays smoothly and the step mean exceeds the end value; a factor of 100
keeps the first check before the residual crosses tol on every trajectory measured here)."""


@dataclass
class RelaxResult:
    """Outcome of one CVODE run: ``status`` is 'steady', 't_max' or the rule's ``Switch``
    (str(status) is its kind: 'contact', 'release', 'slide'; ``y`` the state before it)."""

    y: np.ndarray
    t: float
    residual: float
    status: str | Switch
    stats: dict = field(default_factory=dict)


def relax(
    problem: Problem,
    y0: np.ndarray,
    *,
    tol: float = 1e-7,
    t_max: float = 1e8,
    rtol: float = 1e-8,
    atol: float | None = None,
    linsolver: str = "auto",
    max_steps: int = 200_000,
    events: bool = True,
    observer: Callable[[float, np.ndarray], None] | None = None,
) -> RelaxResult:
    """Integrate from y0 until the residual falls below ``tol`` or an event fires.

    ``atol`` defaults to rtol times the model's length scale.
    ``observer(t, y)`` is called after every internal step (for movies).
    """
    model = problem.model
    n = problem.dofs.n
    y0 = np.asarray(y0, float)
    if atol is None:
        atol = rtol * model.length_scale
    wall0 = time.perf_counter()

    def rhsfn(t, y, yp):
        yp[:] = problem.rhs(y)

    opts: dict = dict(method="BDF", rtol=rtol, atol=atol, max_num_steps=max_steps)
    if linsolver == "auto":  # SuperLU's fill and setup grow faster than the band LU's O(n b^2) at large n
        linsolver = "sparse" if n <= AUTO_BAND_N else "band"
    if linsolver == "sparse":
        opts.update(linsolver="sparse", sparsity=problem.pattern)

        def jacfn(t, y, yp, JJ):
            JJ[:] = problem.jac(y)

        opts["jacfn"] = jacfn
    elif linsolver == "band":
        ml, mu = problem.bandwidths()
        opts.update(linsolver="band", lband=ml, uband=mu)
    else:
        raise ValueError(f"linsolver must be 'sparse' or 'band', got {linsolver!r}")

    tracker = Tracker(problem, problem.full(y0)) if events else None
    if tracker is not None:
        tracker.check(problem.full(y0))
        due = tracker.switch(y0, due_only=True)
        if due is not None:
            return RelaxResult(y0.copy(), 0.0, problem.residual(y0), due, {"steps": 0})
    if tracker is not None and tracker.n:

        def eventsfn(t, y, ev):
            ev[:] = tracker.values(y)

        eventsfn.terminal = [False] * tracker.n  # the rule decides (a pass goes on)
        eventsfn.direction = list(tracker.directions)
        opts.update(eventsfn=eventsfn, num_events=tracker.n)

    res0 = problem.residual(y0) if n else 0.0
    if res0 <= tol:
        return RelaxResult(y0.copy(), 0.0, res0, "steady", {"steps": 0})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        solver = CVODE(rhsfn, **opts)
    solver.init_step(0.0, y0)
    steps = 0
    status = "t_max"
    t, y = 0.0, y0
    fscale = model.force_scale
    checks = 0
    while True:
        t_prev, y_prev = t, y
        out = solver.step(t_max, method="onestep")
        if out.status < 0:
            raise SolverError("relax (CVODE)", int(out.status), str(out.message))
        steps += 1
        t, y = float(out.t), out.y
        if observer is not None:
            observer(t, y)
        if out.status == 2:
            sw = tracker.switch(y, fired=np.flatnonzero(out.i_events[-1]))
            if sw is not None:
                status = sw
                break
        if tracker is not None:
            tracker.accept(y)
        # The step's mean velocity |y - y_prev| / h bounds the residual within a factor PREFILTER as the
        # state settles; only then is the residual itself evaluated (one right-hand side per check).
        if np.max(np.abs(y - y_prev)) <= PREFILTER * tol * fscale * (t - t_prev):
            checks += 1
            if problem.residual(y) <= tol:
                status = "steady"
                break
        if t >= t_max:
            break
        if steps >= max_steps:
            raise SolverError("relax (CVODE)", None, f"no steady state after {steps} steps (t = {t:.3g})")
    stats = {
        "steps": steps,
        "nfev": int(out.nfev),
        "njev": int(out.njev),
        "residual_checks": checks,
        "t": t,
        "wall": time.perf_counter() - wall0,
    }
    return RelaxResult(np.array(y, float), t, problem.residual(y), status, stats)
