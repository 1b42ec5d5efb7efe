"""Relaxation: CVODE (scikit-sundae, BDF) on dy/dt = S f(A y + b) with the analytic Jacobian.

The linear solver is SUNDIALS' sparse direct solver ('sparse', SuperLU_MT) fed the
analytic Jacobian through scikit-sundae's 1D CSC template on the banded pattern of
``DofMap`` (memory O(N)).  ``linsolver='band'`` instead lets SUNDIALS build the band
Jacobian by difference quotients (no (3N)^2 template either).  scikit-sundae's band
path with a user jacfn allocates a dense (3N)^2 array, so it is never used here.

Contact and release are CVODE root-finding events (see ``contact_gap`` and
``release_force``); the steady state is declared on the residual max|dy/dt| /
force_scale after each internal step.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from sksundae.cvode import CVODE

from ..model.forces import forces
from ..model.problem import Problem
from .errors import SolverError


@dataclass
class RelaxResult:
    """Outcome of one CVODE run: ``status`` is 'steady', 'contact', 'release' or 't_max'."""

    y: np.ndarray
    t: float
    residual: float
    status: str
    stats: dict = field(default_factory=dict)


def contact_gap(problem: Problem, r: np.ndarray) -> float:
    """(x_1 - x_{N/2+1}) / 2: the event that starts the contact hold when it falls to 0.

    In the symmetric states this is x_1 (= X, the neck radius, as z_1 = 0).
    """
    return 0.5 * float(r[0, 0] - r[problem.model.N // 2, 0])


def release_force(problem: Problem, r: np.ndarray) -> float:
    """(f_x(1) - f_x(N/2+1)) / 2 on the held pair: the hold ends when it rises above 0.

    That is the net force on the held particles pointing outward (away from the
    partner); in the symmetric states it is f_x on i = 1 (``Problem.pair_force``).
    """
    f = forces(problem.model, r)
    return 0.5 * float(f[0, 0] - f[problem.model.N // 2, 0])


def event_function(problem: Problem) -> Callable[[np.ndarray], float] | None:
    """The scalar event of this problem (None under the fixed-X condition)."""
    c = problem.constraints
    if c.fixed_X is not None:
        return None
    if c.hold:
        return lambda y: release_force(problem, problem.full(y))
    return lambda y: contact_gap(problem, problem.full(y))


def relax(
    problem: Problem,
    y0: np.ndarray,
    *,
    tol: float = 1e-7,
    t_max: float = 1e8,
    rtol: float = 1e-8,
    atol: float | None = None,
    linsolver: str = "sparse",
    max_steps: int = 200_000,
    events: bool = True,
    observer: Callable[[float, np.ndarray], None] | None = None,
) -> RelaxResult:
    """Integrate from y0 until the residual falls below ``tol`` or an event fires.

    ``atol`` defaults to rtol times the circle radius (the length scale).
    ``observer(t, y)`` is called after every internal step (for movies).
    """
    model = problem.model
    n = problem.dofs.n
    y0 = np.asarray(y0, float)
    if atol is None:
        atol = rtol * max(model.circle_radius, 1e-12)
    wall0 = time.perf_counter()

    def rhsfn(t, y, yp):
        yp[:] = problem.rhs(y)

    opts: dict = dict(method="BDF", rtol=rtol, atol=atol, max_num_steps=max_steps)
    if linsolver == "sparse":
        opts.update(linsolver="sparse", sparsity=problem.dofs.pattern)

        def jacfn(t, y, yp, JJ):
            JJ[:] = problem.jac(y)

        opts["jacfn"] = jacfn
    elif linsolver == "band":
        ml, mu = problem.dofs.bandwidths()
        opts.update(linsolver="band", lband=ml, uband=mu)
    else:
        raise ValueError(f"linsolver must be 'sparse' or 'band', got {linsolver!r}")

    g = event_function(problem) if events else None
    if g is not None:
        g0 = g(y0)
        held = problem.constraints.hold
        # On the axis with no hold (just released), contact only if pushed inward.
        inward = (not held and g0 == 0.0
                  and release_force(problem, problem.full(y0)) <= 0.0)
        if (held and g0 > 0) or (not held and g0 < 0) or inward:
            return RelaxResult(y0.copy(), 0.0, problem.residual(y0),
                               "release" if held else "contact", {"steps": 0})

        def eventsfn(t, y, ev):
            ev[0] = g(y)

        eventsfn.terminal = [True]
        eventsfn.direction = [1 if held else -1]
        opts.update(eventsfn=eventsfn, num_events=1)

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
    while True:
        out = solver.step(t_max, method="onestep")
        if out.status < 0:
            raise SolverError("relax (CVODE)", int(out.status), str(out.message))
        steps += 1
        t, y = float(out.t), out.y
        if observer is not None:
            observer(t, y)
        if out.status == 2:
            status = "release" if problem.constraints.hold else "contact"
            break
        if problem.residual(y) <= tol:
            status = "steady"
            break
        if t >= t_max:
            break
        if steps >= max_steps:
            raise SolverError("relax (CVODE)", None, f"no steady state after {steps} steps (t = {t:.3g})")
    stats = {"steps": steps, "nfev": int(out.nfev), "njev": int(out.njev),
             "t": t, "wall": time.perf_counter() - wall0}
    return RelaxResult(np.array(y, float), t, problem.residual(y), status, stats)
