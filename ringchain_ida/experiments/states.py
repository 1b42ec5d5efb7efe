"""Base states of the experiments: the model's reference state and the constraints that refer to it."""

from __future__ import annotations

import numpy as np

from ..model.base import Model
from ..model.problem import Constraints
from ..solvers.steady import SteadySolver, SteadyState


def reference_state(model: Model, solver: SteadySolver | None = None) -> SteadyState:
    """The F = 0 steady state of ``model.reference_model()``, relaxed from its initial state.

    For the ring chain: the planar spheroid of Eq. (6) (the circle when K'' = 0, an ellipse
    elongated along y when K'' > 0, Fig. 4b), whose (x_i0, y_i0) Eq. (7) clamps and rotates.
    It is mirror symmetric, so it is computed in the symmetric unknowns where the model
    allows them (in the full ring its Jacobian has zero modes).
    """
    solver = solver or SteadySolver()
    base = model.reference_model()
    try:
        base.symmetry_group("quarter")
        symmetry = "quarter"
    except ValueError:
        symmetry = "half"
    return solver.solve(base, base.initial_state(), Constraints(symmetry=symmetry))


def start_state(model: Model, solver: SteadySolver, symmetry: str) -> tuple[np.ndarray, Constraints]:
    """The state an experiment starts from and its constraints (in the unknowns ``symmetry``).

    Every experiment starts from the reference state (``reference_state``); it is also
    the clamp reference of the constraints (the twist model clamps its end regions, Eq. 7;
    other models ignore it).
    """
    ref = reference_state(model, solver)
    return ref.r.copy(), Constraints(symmetry=symmetry, clamp_ref=ref.r)
