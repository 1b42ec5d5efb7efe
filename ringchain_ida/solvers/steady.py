"""steady_state(): relax with CVODE (following the contact rule), then polish with KINSOL.

The contact rule is ``contacts``: each switch rebuilds the unknowns and the relaxation
continues from the switch state, so the state reached is the one the dynamics reach.
Newton polishes a state whose residual is already below ``relax_tol``; its result is
kept only if it obeys the rule and is linearly stable, else the relaxation goes on to
a smaller residual.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..model.base import Model
from ..model.problem import Constraints, Problem
from . import contacts
from .errors import SolverError
from .options import SolverOptions
from .polish import NewtonPolisher
from .relax import relax
from .stability import Stability, rigid_modes, stability, zero_modes


@dataclass
class SteadyState:
    """A polished equilibrium: full state ``r`` (n_sites, 3), the ``problem`` it solves, stage stats."""

    r: np.ndarray
    problem: Problem
    residual: float
    stages: list[dict] = field(default_factory=list)
    wall: float = 0.0

    @property
    def model(self) -> Model:
        return self.problem.model

    @property
    def held(self) -> bool:
        """True if anything is on the hold (the paper's pair, or any other contact)."""
        return self.problem.constraints.held

    @property
    def y(self) -> np.ndarray:
        return self.problem.free(self.r)

    @property
    def X(self) -> float:
        """Neck radius (``Model.neck_radius``: sqrt(x_1^2 + z_1^2) for the ring chain)."""
        return self.model.neck_radius(self.r)

    @property
    def half_distance(self) -> float:
        """r of Fig. 2(b)."""
        return self.model.half_distance(self.r)

    @property
    def pair_force(self) -> float:
        """f_x on i = 1 (Eq. 4): v of the fixed-X condition, the release force when held."""
        return self.model.pair_force(self.r)

    def stats(self) -> dict:
        """Summed stage statistics (steps, evaluations, Newton iterations, wall time)."""
        out = {"relax_steps": 0, "relax_nfev": 0, "relax_njev": 0, "newton_iters": 0, "switches": 0, "wall": self.wall}
        for s in self.stages:
            if s["stage"] == "relax":
                out["relax_steps"] += s.get("steps", 0)
                out["relax_nfev"] += s.get("nfev", 0)
                out["relax_njev"] += s.get("njev", 0)
            elif s["stage"] == "polish":
                out["newton_iters"] += s.get("newton_iters", 0)
            elif s["stage"] in (contacts.CONTACT, contacts.RELEASE):
                out["switches"] += 1
        return out


class SteadySolver:
    """steady_state() with reusable Newton polishers (for sweeps: one per set of unknowns).

    Built from one ``SolverOptions`` (keyword overrides allowed: ``SteadySolver(tol=1e-12)``).
    """

    FLOOR = 1e-11  # the smallest relaxation criterion tried before giving up on a Newton result

    def __init__(self, options: SolverOptions | None = None, **overrides) -> None:
        opts = options or SolverOptions()
        self.options = opts.with_(**overrides) if overrides else opts
        self._polishers: dict[tuple, NewtonPolisher] = {}
        self._spectra: dict[tuple, Stability] = {}  # the last verified spectrum per set of unknowns (warm starts)

    def __reduce__(self):
        return (SteadySolver, (self.options,))

    def _polisher(self, problem: Problem) -> NewtonPolisher:
        c = problem.constraints
        key = (problem.model.structure_key(), c.symmetry, c.hold_key(), c.fixed_X is not None)
        p = self._polishers.get(key)
        if p is None or not p.retarget(problem):
            p = NewtonPolisher(problem, ftol=self.options.tol)
            self._polishers[key] = p
        return p

    def polish_only(self, model: Model, r0: np.ndarray, constraints: Constraints) -> SteadyState:
        """Newton alone from r0 (for branches that relaxation cannot reach, e.g. unstable ones)."""
        t0 = time.perf_counter()
        problem = Problem(model, constraints)
        pr = self._polisher(problem).solve(problem.free(r0))
        return SteadyState(
            _recentred(problem, problem.full(pr.y), r0),
            problem,
            pr.residual,
            [{"stage": "polish", **pr.stats}],
            time.perf_counter() - t0,
        )

    def solve(self, model: Model, r0: np.ndarray, constraints: Constraints | None = None) -> SteadyState:
        """The steady state the dynamics reach from r0 (see the module docstring).

        Newton polishes once the residual is below ``relax_tol``; its result is kept only if
        it obeys the contact rule and is linearly stable in the same unknowns (a slow
        passage near a saddle also has a small residual).  Otherwise the relaxation goes on
        from where it stopped, to a 100x smaller residual, and Newton is tried again.
        """
        t0 = time.perf_counter()
        o = self.options
        stages: list[dict] = []
        tol = [o.relax_tol]
        residual = [0.0]

        def run(problem: Problem, r: np.ndarray) -> tuple[str, np.ndarray]:
            while True:
                rr = relax(problem, problem.free(r), tol=tol[0], rtol=o.rtol, t_max=o.t_max, linsolver=o.linsolver)
                stages.append({"stage": "relax", "status": rr.status, "tol": tol[0], **rr.stats})
                r = problem.full(rr.y)
                if rr.status == "t_max":
                    raise SolverError(
                        "relax (CVODE)", None, f"not steady by t = {rr.t:.3g} (residual {rr.residual:.2e})"
                    )
                if isinstance(rr.status, contacts.Switch):
                    stages.append({"stage": rr.status.kind, "t": rr.t})
                    return rr.status, r
                if not o.polish:
                    residual[0] = rr.residual
                    return "steady", r
                verdict, cand = self._polish_and_check(problem, rr.y, stages)
                if verdict == "ok":
                    residual[0] = problem.residual(problem.free(cand))
                    return "steady", cand
                if tol[0] > self.FLOOR:
                    tol[0] = max(tol[0] * 1e-2, self.FLOOR)  # relax further from the relaxed (unpolished) state
                    continue
                if verdict in contacts.SWITCHES:  # at the floor: follow the rule from here
                    sw = contacts.Tracker(problem, r).switch(problem.free(cand))
                    if sw is not None:
                        stages.append({"stage": sw.kind, "t": None})
                        return sw, cand
                raise SolverError(
                    "steady state",
                    None,
                    f"relaxation stalls at a {verdict} state (residual {rr.residual:.1e} x force scale)",
                )

        _, problem, r = contacts.follow(model, r0, constraints or Constraints(), run, max_switches=o.max_switches)
        if problem.constraints.contacts:  # the holds' memory (the side each came from) at the final state
            problem = Problem(model, contacts.Tracker(problem, r).reanchored(problem.free(r)))
        return SteadyState(r, problem, residual[0], stages, time.perf_counter() - t0)

    def _polish_and_check(self, problem: Problem, y: np.ndarray, stages: list[dict]) -> tuple[str, np.ndarray]:
        """Newton from y: ('ok', r), or why not: 'failed', 'contact', 'release', 'unstable'."""
        try:
            pr = self._polisher(problem).solve(y)
        except SolverError as exc:
            stages.append({"stage": "polish", "failed": str(exc)})
            return "failed", problem.full(y)
        stages.append({"stage": "polish", **pr.stats})
        ref = problem.full(y)
        r = _recentred(problem, problem.full(pr.y), ref)
        broken = contacts.violation(problem, r, ref=ref)
        if broken is not None:
            return broken, r
        if self.options.verify:
            c = problem.constraints
            key = (problem.model.structure_key(), c.symmetry, c.sector, c.hold, c.fixed_X is not None)
            st = stability(problem, r, warm=self._spectra.get(key))
            self._spectra[key] = st
            if not st.stable:
                stages.append({"stage": "unstable"})
                return "unstable", r
        return "ok", r


def _recentred(problem: Problem, r: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Newton's result r without the rigid translation it made from ``ref`` along an exact zero mode.

    In the full planar space a translation is an exact symmetry (K'' = 0: x and y; else y), so the
    Jacobian is singular along it and Newton's step may carry the state far along it; the
    translated state is an equally good steady state, so the translation is undone.  Where the
    unknowns allow no translation (the mirror-symmetric states, the clamped twist) r is returned as is.
    """
    modes = _translation_modes(problem, ref)
    if not modes:
        return r
    out = np.array(r, float)
    for c in modes:
        out[:, c] -= float(np.mean(out[:, c] - ref[:, c]))
    return problem.full(problem.free(out))


def _translation_modes(problem: Problem, r: np.ndarray) -> list[int]:
    """The coordinates c whose rigid translation the unknowns represent and the Jacobian maps to ~0."""
    cache = getattr(problem, "_translations", None)
    if cache is not None:
        return cache
    # A translation along c moves every site's c: the unknowns cannot represent it if any coordinate c
    # is fixed (``rigid_modes``' first test), which is decided on the structure alone, in O(N).
    if problem.dofs.fixed_coordinates().all():
        problem._translations = []  # type: ignore[attr-defined]
        return []
    facts = problem.dofs.structure  # which translations the structure can represent, kept with it (an id of
    if facts.get("translations") is False:  # its matrix A, the key before, could be reused once it was freed)
        problem._translations = []  # type: ignore[attr-defined]
        return []
    cand = {name: v for name, v in rigid_modes(problem, r).items() if name.startswith("translation")}
    facts["translations"] = bool(cand) or bool(facts.get("translations"))
    out = []
    if cand:
        out = ["xyz".index(name[-1]) for name in zero_modes(problem.jac_matrix_at(r), cand)]
    problem._translations = out  # type: ignore[attr-defined]
    return out


def steady_state(
    model: Model,
    initial: np.ndarray | None = None,
    constraints: Constraints | None = None,
    options: SolverOptions | None = None,
    **overrides,
) -> SteadyState:
    """The steady state the dynamics reach from ``initial`` (default: ``model.initial_state()``).

    Relaxation by CVODE (with the contact rule), then a KINSOL Newton polish to
    max|dr/dt| <= ``tol`` x force_scale.  Options: a ``SolverOptions`` and/or its fields.
    """
    if initial is None:
        initial = model.initial_state()
    return SteadySolver(options, **overrides).solve(model, initial, constraints)
