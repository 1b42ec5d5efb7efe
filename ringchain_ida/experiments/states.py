"""Base states of the paper's experiments: the circle, the spheroid, the twisted problem."""

from __future__ import annotations

import numpy as np

from ..model import geometry
from ..model.params import RingChain
from ..model.problem import Constraints
from ..solvers.steady import SteadySolver, SteadyState


def spheroid(model: RingChain, solver: SteadySolver | None = None, symmetry: str = "quarter") -> SteadyState:
    """The F = 0 steady state of Eq. (6) (planar, z = 0), relaxed from the circle of Eq. (3).

    With K'' = 0 it is the circle; with K'' > 0 an ellipse elongated along y (Fig. 4b).
    Its (x_i0, y_i0) are the reference positions that Eq. (7) clamps and rotates.
    """
    solver = solver or SteadySolver()
    base = model.with_(F=0.0, phi0=0.0, twist=False)
    r0 = geometry.circle(model.N, base.circle_radius)
    return solver.solve(base, r0, Constraints(symmetry=symmetry))


def base_constraints(model: RingChain, symmetry: str, ref: np.ndarray | None) -> Constraints:
    """The constraints every state of an experiment shares (clamps for the twist problem)."""
    return Constraints(symmetry=symmetry, clamp_ref=ref if model.twist else None)


def start_state(model: RingChain, solver: SteadySolver, symmetry: str) -> tuple[np.ndarray, Constraints]:
    """The state an experiment starts from and its constraints.

    Planar problems start from the F = 0 spheroid (the circle when K'' = 0).  The
    twist problem starts from the same spheroid, untwisted (phi0 = 0), and clamps
    its end regions (Eq. 7): the reference is that spheroid.  The spheroid is mirror
    symmetric, so it is always computed in the symmetric unknowns (in the full ring its
    Jacobian has zero modes); the experiment then uses ``symmetry``.
    """
    sph = spheroid(model, solver, "quarter" if model.N % 4 == 0 else symmetry)
    return sph.r.copy(), base_constraints(model, symmetry, sph.r)
