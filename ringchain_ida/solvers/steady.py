"""steady_state(): relax with CVODE (following contact and release events), then polish with KINSOL.

The contact rule (the paper's stand-in for a short-range repulsion without
reconnection): when the forced pair meets the axis (``contact_gap`` falls to 0)
its x (and z) are held at 0; the hold ends when the net force on the held pair
points outward (``release_force`` > 0).  Each switch rebuilds the unknowns and the
relaxation continues from the switch state, so the state reached is the one the
dynamics reach.  Newton only polishes a state whose residual is already below
``relax_tol``, and the result is checked against the rule once more.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..model import geometry
from ..model.params import RingChain
from ..model.problem import Constraints, Problem
from .errors import SolverError
from .polish import NewtonPolisher
from .relax import contact_gap, relax, release_force


@dataclass
class SteadyState:
    """A polished equilibrium: full state ``r`` (N, 3), the ``problem`` it solves, stage stats."""

    r: np.ndarray
    problem: Problem
    residual: float
    stages: list[dict] = field(default_factory=list)
    wall: float = 0.0

    @property
    def model(self) -> RingChain:
        return self.problem.model

    @property
    def held(self) -> bool:
        """True if the forced pair is on the contact hold."""
        return self.problem.constraints.hold

    @property
    def y(self) -> np.ndarray:
        return self.problem.free(self.r)

    @property
    def X(self) -> float:
        """Neck radius sqrt(x_1^2 + z_1^2) (Figs. 4, 6, 7); x_1 of Fig. 3."""
        return geometry.neck_radius(self.r)

    @property
    def half_distance(self) -> float:
        """r of Fig. 2(b)."""
        return geometry.half_distance(self.r)

    @property
    def pair_force(self) -> float:
        """f_x on i = 1 (Eq. 4): v of the fixed-X condition, the release force when held."""
        return self.problem.pair_force(self.r)

    def stats(self) -> dict:
        """Summed stage statistics (steps, evaluations, Newton iterations, wall time)."""
        out = {"relax_steps": 0, "relax_nfev": 0, "relax_njev": 0, "newton_iters": 0,
               "switches": 0, "wall": self.wall}
        for s in self.stages:
            if s["stage"] == "relax":
                out["relax_steps"] += s.get("steps", 0)
                out["relax_nfev"] += s.get("nfev", 0)
                out["relax_njev"] += s.get("njev", 0)
            elif s["stage"] == "polish":
                out["newton_iters"] += s.get("newton_iters", 0)
            else:
                out["switches"] += 1
        return out


class SteadySolver:
    """steady_state() with reusable Newton polishers (for sweeps: one per set of unknowns)."""

    def __init__(self, *, relax_tol: float = 1e-7, tol: float = 1e-10, polish: bool = True,
                 rtol: float = 1e-8, linsolver: str = "sparse", t_max: float = 1e9,
                 max_switches: int = 20) -> None:
        self.relax_tol, self.tol, self.do_polish = relax_tol, tol, polish
        self.rtol, self.linsolver, self.t_max = rtol, linsolver, t_max
        self.max_switches = max_switches
        self._polishers: dict[tuple, NewtonPolisher] = {}

    @property
    def options(self) -> dict:
        """The settings, to build an equal solver elsewhere (SUNDIALS objects are not picklable)."""
        return {"relax_tol": self.relax_tol, "tol": self.tol, "polish": self.do_polish, "rtol": self.rtol,
                "linsolver": self.linsolver, "t_max": self.t_max, "max_switches": self.max_switches}

    def __reduce__(self):
        return (_rebuild_solver, (self.options,))

    def _polisher(self, problem: Problem) -> NewtonPolisher:
        c = problem.constraints
        key = (problem.model.N, c.symmetry, c.hold, c.fixed_X is not None, problem.model.twist)
        p = self._polishers.get(key)
        if p is None or not p.retarget(problem):
            p = NewtonPolisher(problem, ftol=self.tol)
            self._polishers[key] = p
        return p

    def polish_only(self, model: RingChain, r0: np.ndarray, constraints: Constraints) -> SteadyState:
        """Newton alone from r0 (for branches that relaxation cannot reach, e.g. unstable ones)."""
        t0 = time.perf_counter()
        problem = Problem(model, constraints)
        pr = self._polisher(problem).solve(problem.free(r0))
        return SteadyState(problem.full(pr.y), problem, pr.residual,
                           [{"stage": "polish", **pr.stats}], time.perf_counter() - t0)

    def solve(self, model: RingChain, r0: np.ndarray, constraints: Constraints | None = None) -> SteadyState:
        t0 = time.perf_counter()
        c = constraints or Constraints()
        problem = Problem(model, c)
        r = np.asarray(r0, float)
        stages: list[dict] = []
        for _ in range(self.max_switches):
            y = problem.free(r)
            rr = relax(problem, y, tol=self.relax_tol, rtol=self.rtol, t_max=self.t_max,
                       linsolver=self.linsolver)
            stages.append({"stage": "relax", "status": rr.status, **rr.stats})
            r = problem.full(rr.y)
            if rr.status == "t_max":
                raise SolverError("relax (CVODE)", None,
                                  f"not steady by t = {rr.t:.3g} (residual {rr.residual:.2e})")
            if rr.status in ("contact", "release"):
                c = c.with_(hold=rr.status == "contact")
                stages.append({"stage": rr.status, "t": rr.t})
                problem = Problem(model, c)
                continue
            if self.do_polish:
                pr = self._polisher(problem).solve(rr.y)
                stages.append({"stage": "polish", **pr.stats})
                r = problem.full(pr.y)
            # The polished state must still obey the contact rule.
            if c.fixed_X is None:
                if not c.hold and contact_gap(problem, r) < 0:
                    c = c.with_(hold=True)
                    stages.append({"stage": "contact", "t": None})
                    problem = Problem(model, c)
                    continue
                if c.hold and release_force(problem, r) > 0:
                    c = c.with_(hold=False)
                    stages.append({"stage": "release", "t": None})
                    problem = Problem(model, c)
                    continue
            return SteadyState(r, problem, problem.residual(problem.free(r)), stages,
                               time.perf_counter() - t0)
        raise SolverError("steady state", None, f"contact switched {self.max_switches} times")


def _rebuild_solver(options: dict) -> SteadySolver:
    return SteadySolver(**options)


def steady_state(model: RingChain, initial: np.ndarray | None = None,
                 constraints: Constraints | None = None, **options) -> SteadyState:
    """The steady state the dynamics reach from ``initial`` (default: the circle of Eq. 3).

    Relaxation by CVODE (with contact/release events), then a KINSOL Newton polish
    to max|dr/dt| <= ``tol`` x force_scale.  Options as for ``SteadySolver``.
    """
    if initial is None:
        initial = geometry.circle(model.N, model.circle_radius)
    return SteadySolver(**options).solve(model, initial, constraints)
