"""steady_state(): relax with CVODE (following contact and release events), then polish with KINSOL.

The contact rule (the paper's stand-in for a short-range repulsion without
reconnection): when the forced pair meets the axis (``contact_gap`` falls to 0)
its x (and z) are held at 0; the hold ends when the net force on the held pair
points outward (``release_force`` > 0).  Each switch rebuilds the unknowns and the
relaxation continues from the switch state, so the state reached is the one the
dynamics reach.  Newton polishes a state whose residual is already below
``relax_tol``; its result is kept only if it obeys the rule and is linearly stable,
else the relaxation goes on to a smaller residual.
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
from .stability import stability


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

    def __init__(self, *, relax_tol: float = 1e-4, tol: float = 1e-10, polish: bool = True,
                 rtol: float = 1e-8, linsolver: str = "sparse", t_max: float = 1e9,
                 max_switches: int = 20, verify: bool = True) -> None:
        self.relax_tol, self.tol, self.do_polish, self.verify = relax_tol, tol, polish, verify
        self.rtol, self.linsolver, self.t_max = rtol, linsolver, t_max
        self.max_switches = max_switches
        self._polishers: dict[tuple, NewtonPolisher] = {}

    @property
    def options(self) -> dict:
        """The settings, to build an equal solver elsewhere (SUNDIALS objects are not picklable)."""
        return {"relax_tol": self.relax_tol, "tol": self.tol, "polish": self.do_polish, "rtol": self.rtol,
                "linsolver": self.linsolver, "t_max": self.t_max, "max_switches": self.max_switches,
                "verify": self.verify}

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
        """The steady state the dynamics reach from r0 (see the module docstring).

        Newton polishes once the residual is below ``relax_tol``; its result is kept only if
        it obeys the contact rule and is linearly stable in the same unknowns (a slow
        passage near a saddle also has a small residual).  Otherwise the relaxation goes on
        from where it stopped, to a 100x smaller residual, and Newton is tried again.
        """
        t0 = time.perf_counter()
        c = constraints or Constraints()
        problem = Problem(model, c)
        r = np.asarray(r0, float)
        stages: list[dict] = []
        tol = self.relax_tol
        switches = 0
        while switches <= self.max_switches:
            rr = relax(problem, problem.free(r), tol=tol, rtol=self.rtol, t_max=self.t_max,
                       linsolver=self.linsolver)
            stages.append({"stage": "relax", "status": rr.status, "tol": tol, **rr.stats})
            r = problem.full(rr.y)
            if rr.status == "t_max":
                raise SolverError("relax (CVODE)", None,
                                  f"not steady by t = {rr.t:.3g} (residual {rr.residual:.2e})")
            if rr.status in ("contact", "release"):
                c = c.with_(hold=rr.status == "contact")
                stages.append({"stage": rr.status, "t": rr.t})
                problem = Problem(model, c)
                switches += 1
                continue
            if not self.do_polish:
                return SteadyState(r, problem, rr.residual, stages, time.perf_counter() - t0)
            verdict, cand = self._polish_and_check(problem, rr.y, stages)
            if verdict == "ok":
                return SteadyState(cand, problem, problem.residual(problem.free(cand)), stages,
                                   time.perf_counter() - t0)
            if tol > self.FLOOR:
                tol = max(tol * 1e-2, self.FLOOR)  # relax further from the relaxed (unpolished) state
                continue
            if verdict in ("contact", "release"):  # at the floor: follow the rule from the polished state
                c = c.with_(hold=verdict == "contact")
                stages.append({"stage": verdict, "t": None})
                problem, r = Problem(model, c), cand
                switches += 1
                continue
            raise SolverError("steady state", None, f"relaxation stalls at a {verdict} state "
                                                    f"(residual {rr.residual:.1e} x force scale)")
        raise SolverError("steady state", None, f"contact switched {self.max_switches} times")

    FLOOR = 1e-11

    def _polish_and_check(self, problem: Problem, y: np.ndarray, stages: list[dict]) -> tuple[str, np.ndarray]:
        """Newton from y: ('ok', r), or why not: 'failed', 'contact', 'release', 'unstable'."""
        try:
            pr = self._polisher(problem).solve(y)
        except SolverError as exc:
            stages.append({"stage": "polish", "failed": str(exc)})
            return "failed", problem.full(y)
        stages.append({"stage": "polish", **pr.stats})
        r = problem.full(pr.y)
        c = problem.constraints
        if c.fixed_X is None:
            if not c.hold and contact_gap(problem, r) < 0:
                return "contact", r
            if c.hold and release_force(problem, r) > 0:
                return "release", r
        if self.verify and not stability(problem, r).stable:
            stages.append({"stage": "unstable"})
            return "unstable", r
        return "ok", r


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
