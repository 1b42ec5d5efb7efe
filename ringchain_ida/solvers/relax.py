"""Relaxation: CVODE (scikit-sundae, BDF) on dy/dt = S f(A y + b) with the analytic Jacobian.

The linear solver is SUNDIALS' sparse direct solver ('sparse', SuperLU_MT) fed the
analytic Jacobian through scikit-sundae's 1D CSC template on the banded pattern of
``DofMap`` (memory O(N)).  ``linsolver='band'`` instead lets SUNDIALS build the band
Jacobian by difference quotients (no (3N)^2 template either).  scikit-sundae's band
path with a user jacfn allocates a dense (3N)^2 array, so it is never used here.

Contact, release and slide are CVODE root-finding events (the rule is ``contacts``: its
``Tracker`` gives the event functions and carries their memory from step to step, and
checks the chain's topology); the steady state is declared on the residual
max|dy/dt| / force_scale at the end of an internal step.  CVODE runs in C from one root to
the next: the work after each step (the steady test, the rule's memory, the observer) is
done in the root function (``_Steps``), so Python is not returned to once per step.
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
    n = problem.dofs.n
    y0 = np.asarray(y0, float)
    wall0 = time.perf_counter()
    rhsfn, opts = cvode_setup(problem, rtol=rtol, atol=atol, linsolver=linsolver, max_steps=max_steps)

    tracker = Tracker(problem, problem.full(y0)) if events else None
    if tracker is not None:
        tracker.check(problem.full(y0))
        due = tracker.switch(y0, due_only=True)
        if due is not None:
            return RelaxResult(y0.copy(), 0.0, problem.residual(y0), due, {"steps": 0})
    res0 = problem.residual(y0) if n else 0.0
    if res0 <= tol:
        return RelaxResult(y0.copy(), 0.0, res0, "steady", {"steps": 0})

    steps = _Steps(problem, tracker, observer, y0, tol, t_max, max_steps)

    def eventsfn(t, y, ev):
        steps.root_function(t, y, ev)

    eventsfn.terminal = [False] * steps.n_events  # every root returns to the loop below: the rule decides
    eventsfn.direction = [*(tracker.directions if tracker is not None else []), -1]
    opts.update(eventsfn=eventsfn, num_events=steps.n_events)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        solver = CVODE(rhsfn, **opts)
    solver.init_step(0.0, y0)
    # The first call takes one step toward t_max (CVODE's first step size depends on tout); after it CVODE
    # runs in C until a root: a contact/release/slide event or the stop function of ``_Steps``.
    out = solver.step(t_max, method="onestep")
    while True:
        if out.status < 0:
            raise SolverError("relax (CVODE)", int(out.status), str(out.message))
        if out.status == 2:
            fired = np.flatnonzero(out.i_events[-1][:-1])  # the rule's event functions
            if not fired.size:  # only the stop function: y is the step's end
                steps.commit()
                break
            t, y = float(out.t), np.array(out.y, float)
            if observer is not None:
                observer(t, y)
            sw = tracker.switch(y, fired=fired)
            if sw is not None:
                return _result(problem, y, t, sw, steps, out, wall0)
            if steps.passed(t, y):  # a pass: the root's state counts as a step, then the step's end again
                break
        out = solver.step(_AFTER, method="normal")
    if steps.reason == "max_steps":
        raise SolverError("relax (CVODE)", None, f"no steady state after {steps.steps} steps (t = {steps.t:.3g})")
    return _result(problem, steps.y, steps.t, steps.reason, steps, out, wall0)


def cvode_setup(
    problem: Problem, *, rtol: float, atol: float | None, linsolver: str, max_steps: int
) -> tuple[Callable, dict]:
    """CVODE's right-hand side and options (BDF, tolerances, linear solver) for ``relax``, without root functions.

    ``atol`` None: rtol times the model's length scale.
    """
    if atol is None:
        atol = rtol * problem.model.length_scale

    def rhsfn(t, y, yp):
        problem.rhs_into(y, yp)  # straight into CVODE's vector (no temporary)

    opts: dict = dict(method="BDF", rtol=rtol, atol=atol, max_num_steps=max_steps)
    if linsolver == "auto":  # SuperLU's fill and setup grow faster than the band LU's O(n b^2) at large n
        linsolver = "sparse" if problem.dofs.n <= AUTO_BAND_N else "band"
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
    return rhsfn, opts


_AFTER = float("inf")
"""tout of CVODE's normal-mode calls: never reached (the stop function ends the run)."""


def _result(
    problem: Problem, y: np.ndarray, t: float, status: str | Switch, steps: _Steps, out, wall0: float
) -> RelaxResult:
    stats = {
        "steps": steps.steps,
        "nfev": int(out.nfev),
        "njev": int(out.njev),
        "residual_checks": steps.checks,
        "t": t,
        "wall": time.perf_counter() - wall0,
    }
    residual = steps.checked[1] if steps.checked[0] is y else problem.residual(y)
    return RelaxResult(np.array(y, float), t, residual, status, stats)


class _Steps:
    """What relax does after every CVODE step, run inside CVODE's root function (no return to Python per step).

    CVODE calls the root function once at each accepted step's end t_n (y = y(t_n)) and at interior points
    while it locates a root.  A call beyond the last step end is a new step: the previous step is committed
    (``observer``, ``Tracker.accept``: only now is it known that no event lies before it), then the steady
    criterion (residual, behind the prefilter), ``t_max`` and ``max_steps`` are tested at t_n.  The last
    root function ``stop`` is -1 at a step end that ends the run, +1 elsewhere: the root CVODE then finds
    is t_n itself (every interior point is +1), so the run ends on the step's end, not on an interpolant.
    """

    def __init__(
        self,
        problem: Problem,
        tracker: Tracker | None,
        observer: Callable[[float, np.ndarray], None] | None,
        y0: np.ndarray,
        tol: float,
        t_max: float,
        max_steps: int,
    ) -> None:
        self.problem, self.tracker, self.observer = problem, tracker, observer
        self.tol, self.t_max, self.max_steps = tol, t_max, max_steps
        self.n_events = (tracker.n if tracker is not None else 0) + 1
        self.force_scale = problem.model.force_scale
        self.fprefilter = PREFILTER * tol * self.force_scale
        d = problem.dofs
        self._rows = d.rows if problem.links is None else None  # dy_k/dt is force row rows[k] (3 m + c)
        self._shared = np.zeros(d.n, bool)
        self._shared[d.share_k] = True
        self._d = np.empty_like(y0)
        self.t, self.y = 0.0, y0  # the last step end (or root state after a pass): the prefilter's reference
        self.before = (self.t, self.y)  # the one before (a pass's root lies between the two)
        self.pending: tuple[float, np.ndarray, np.ndarray] | None = None  # (t, y, r) not yet committed
        self.stop = 1.0  # the stop function's value at self.t
        self.checked: tuple[np.ndarray | None, float] = (None, 0.0)  # the last residual evaluated, and where
        self.reason: str = "t_max"
        self.steps = 0
        self.checks = 0

    def root_function(self, t: float, y: np.ndarray, ev: np.ndarray) -> None:
        """CVODE's root function: the rule's event functions, then ``stop``; the step's work at a step end."""
        tracker = self.tracker
        if t > self.t:  # a new step end
            self.commit()
            y = y.copy()  # CVODE's buffer
            r = self.problem.full(y) if tracker is not None else None
            if tracker is not None:
                ev[:-1] = tracker.values(y, r)
            self.steps += 1
            self.stop = -1.0 if self._ends(t, y, r) else 1.0
            self.before = (self.t, self.y)
            self.t, self.y, self.pending = t, y, (t, y, r)
        elif tracker is not None:
            ev[:-1] = tracker.values(y)
        ev[-1] = self.stop if t == self.t else 1.0

    def _ends(self, t: float, y: np.ndarray, r: np.ndarray | None) -> bool:
        """The steady test (behind the prefilter), t_max or max_steps at the step end (t, y); r: full(y) or None."""
        # The step's mean velocity |y - y_prev| / h bounds the residual within a factor PREFILTER as the
        # state settles; only then is the residual itself evaluated (one right-hand side per check), unless
        # the unknown that moved most already has |dy/dt| above tol (a lower bound of the residual).
        d = self._d
        if np.abs(np.subtract(y, self.y, out=d), out=d).max() <= self.fprefilter * (t - self.t) and not self._above(
            y, r, d
        ):
            self.checks += 1
            self.checked = (y, self.problem.residual(y))
            if self.checked[1] <= self.tol:
                self.reason = "steady"
                return True
        if t >= self.t_max:
            self.reason = "t_max"
            return True
        if self.steps >= self.max_steps:
            self.reason = "max_steps"
            return True
        return False

    def _above(self, y: np.ndarray, r: np.ndarray | None, d: np.ndarray) -> bool:
        """|dy/dt| / force_scale > tol at the unknown k of largest |y - y_prev| (d), from the model's forces at
        its particle alone: then the residual is above tol too.  Only where dy/dt is the force row of each
        unknown (no links; a glued pair's shared unknown is never k)."""
        if self._rows is None:
            return False
        k = int(np.argmax(d))
        if self._shared[k]:
            return False
        row = int(self._rows[k])
        f = self.problem.model.forces(self.problem.full(y) if r is None else r, np.array([row // 3]))
        return abs(float(f[0, row % 3])) / self.force_scale > self.tol

    def commit(self) -> None:
        """The pending step end is a step of the trajectory: observer, the rule's memory."""
        if self.pending is None:
            return
        t, y, r = self.pending
        self.pending = None
        if self.observer is not None:
            self.observer(t, y)
        if self.tracker is not None:
            self.tracker.accept(r)

    def passed(self, t: float, y: np.ndarray) -> bool:
        """After a pass at the root (t, y): it is a step (memory, steady test); True if the run ends there.

        The root counts as the step (its end was counted when CVODE first reached it); that end, pending,
        is dropped: CVODE's next root-function call there is a new step.
        """
        self.pending = None
        r = self.problem.full(y)
        self.tracker.accept(r)
        self.t, self.y = self.before  # the prefilter's reference: the step's start
        ends = self._ends(t, y, r)
        self.t, self.y, self.stop = t, y, (-1.0 if ends else 1.0)
        return ends
