"""The contact rule, in one place: when a hold starts and ends, and the relax-through-holds loop.

The paper's stand-in for a short-range repulsion without reconnection: when the model's
contact gap (``Model.contact_gap``; for the ring chain half the x-distance of the forced
pair) falls to 0, the contact sites are held on the axis (``Constraints(hold=True)``);
the hold ends when the net force on them points outward (``Model.release_force`` > 0).
The fixed-X condition pins the pair and has no contact rule.

``violation`` tests a state against the rule; ``event_function`` gives CVODE the scalar
whose zero is the next switch; ``follow`` relaxes through any number of switches and
is what the steady solver and the movies use.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..model.problem import Constraints, Problem
from .errors import SolverError

CONTACT, RELEASE = "contact", "release"


def violation(problem: Problem, r: np.ndarray) -> str | None:
    """'contact' if an open state has crossed the axis, 'release' if a held state is pushed out."""
    c = problem.constraints
    if c.fixed_X is not None:
        return None
    if not c.hold and problem.model.contact_gap(r) < 0:
        return CONTACT
    if c.hold and problem.model.release_force(r) > 0:
        return RELEASE
    return None


def switched(constraints: Constraints, kind: str) -> Constraints:
    """The constraints after a contact (hold on) or a release (hold off)."""
    return constraints.with_(hold=kind == CONTACT)


def event_function(problem: Problem) -> Callable[[np.ndarray], float] | None:
    """g(y): the contact gap on an open state, the release force on a held one (None at fixed X).

    A switch is where g crosses 0: falling for a contact, rising for a release.
    """
    c = problem.constraints
    if c.fixed_X is not None:
        return None
    m = problem.model
    if c.hold:
        return lambda y: m.release_force(problem.full(y))
    return lambda y: m.contact_gap(problem.full(y))


def starts_switched(problem: Problem, y0: np.ndarray) -> str | None:
    """The switch that is due at the very start of a relaxation, if any.

    On the axis with no hold (just released) a contact is due only if pushed inward.
    """
    g = event_function(problem)
    if g is None:
        return None
    g0 = g(y0)
    if problem.constraints.hold:
        return RELEASE if g0 > 0 else None
    if g0 < 0 or (g0 == 0.0 and problem.model.release_force(problem.full(y0)) <= 0.0):
        return CONTACT
    return None


def snap_onto_hold(model, constraints: Constraints, r: np.ndarray) -> np.ndarray:
    """r with the coordinates that the hold pins set to their held values (a located contact, exactly)."""
    c = constraints.with_(fixed_X=None)
    open_mask, _ = model.pins(c.with_(hold=False))
    held_mask, held_vals = model.pins(c.with_(hold=True))
    new = held_mask & ~open_mask
    out = np.array(r, float)
    out[new] = held_vals[new]
    return out


def follow(
    model,
    r0: np.ndarray,
    constraints: Constraints,
    run: Callable[[Problem, np.ndarray], tuple[str, np.ndarray]],
    *,
    max_switches: int = 20,
    on_switch: Callable[[str, Problem, np.ndarray], None] | None = None,
) -> tuple[str, Problem, np.ndarray]:
    """Relax through holds: ``run(problem, r)`` -> (status, r) until its status is no switch.

    At 'contact' or 'release' the constraints switch (``switched``) and ``run`` goes on from
    the switch state; ``on_switch(kind, problem, r)`` is told each switch.  Returns the last
    (status, problem, r).  More than ``max_switches`` switches is a ``SolverError``.
    """
    c = constraints
    r = np.asarray(r0, float)
    for _ in range(max_switches + 1):
        problem = Problem(model, c)
        status, r = run(problem, r)
        if status not in (CONTACT, RELEASE):
            return status, problem, r
        if on_switch is not None:
            on_switch(status, problem, r)
        c = switched(c, status)
    raise SolverError("steady state", None, f"contact switched {max_switches} times")
