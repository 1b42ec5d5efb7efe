"""A model together with its constraints: the ODE dy/dt = S f(A y + b) that solvers see."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .base import Model, ParameterError
from .dofs import DofMap


@dataclass(frozen=True, eq=False)
class Constraints:
    """Which coordinates are held, and the symmetry of the unknowns (see ``dofs``).

    symmetry   "quarter" (default: the paper's mirror-symmetric states), "half", "none"
    sector     (chi1, chi2), characters of the two mirrors: (1, 1) the symmetric states; the
               other sectors are perturbations odd under S1 and/or S2 (spectra only)
    hold       the contact hold (the model's contact sites held on the axis), the paper's
               stand-in for a short-range repulsion
    fixed_X    the fixed-X condition of Figs. 3 and 6b: x_1 = -x_{N/2+1} = X,
               y = z = 0 on both; everything else relaxes
    clamp_ref  the reference state (the F = 0 steady state of ``model.reference_model()``),
               whose end regions the twist model clamps (Eq. 7); other models ignore it
    """

    symmetry: str = "quarter"
    sector: tuple[int, int] = (1, 1)
    hold: bool = False
    fixed_X: float | None = None
    clamp_ref: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.hold and self.fixed_X is not None:
            raise ParameterError("hold and fixed_X exclude each other")

    def with_(self, **changes) -> Constraints:
        return replace(self, **changes)


class Problem:
    """The reduced ODE of a ``Model`` under ``Constraints``.

    ``rhs(y)`` is dy/dt, ``jac(y)`` the CSC data of its Jacobian on ``dofs.pattern``.
    """

    def __init__(self, model: Model, constraints: Constraints | None = None) -> None:
        c = constraints or Constraints()
        mask, vals = model.pins(c)
        self.model = model
        self.constraints = c
        self.dofs = DofMap.build(model, c.symmetry, mask, vals, c.sector)

    # --- the ODE ----------------------------------------------------------------
    def full(self, y: np.ndarray) -> np.ndarray:
        return self.dofs.full(y)

    def free(self, r: np.ndarray) -> np.ndarray:
        return self.dofs.free(r)

    def rhs(self, y: np.ndarray) -> np.ndarray:
        """dy/dt = S f(A y + b)."""
        return self.dofs.reduce_forces(self.model.forces(self.full(y), self.dofs.particles))

    def jac(self, y: np.ndarray) -> np.ndarray:
        """CSC data of d(dy/dt)/dy = S J A on ``self.dofs.pattern``."""
        return self.jac_at(self.full(y))

    def jac_at(self, r: np.ndarray) -> np.ndarray:
        """CSC data of S J A evaluated at the full state r (for a sector, r is the symmetric state)."""
        return self.dofs.reduce_jacobian(self.model.jacobian_blocks(r, self.dofs.particles))

    def jac_matrix(self, y: np.ndarray):
        """S J A as a scipy CSC matrix."""
        return self.jac_matrix_at(self.full(y))

    def jac_matrix_at(self, r: np.ndarray):
        """S J A at the full state r as a scipy CSC matrix."""
        J = self.dofs.pattern.copy()
        J.data = self.jac_at(r)
        return J

    def reduce(self, d: np.ndarray) -> np.ndarray:
        """A full per-site field (n_sites, 3) (e.g. dG/dp) on the unknowns' rows."""
        return self.dofs.reduce_forces(d)

    # --- diagnostics ------------------------------------------------------------
    def residual(self, y: np.ndarray) -> float:
        """max |dy/dt| over the unknowns, relative to ``model.force_scale``."""
        f = self.rhs(y)
        return float(np.max(np.abs(f)) / self.model.force_scale) if f.size else 0.0
