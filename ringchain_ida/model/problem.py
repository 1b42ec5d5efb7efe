"""A model together with its constraints: the ODE dy/dt = S f(A y + b) that solvers see."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .dofs import DofMap
from .forces import forces, jacobian_blocks
from .geometry import clamp_mask, clamp_positions
from .params import ParameterError, RingChain


@dataclass(frozen=True, eq=False)
class Constraints:
    """Which coordinates are held, and the symmetry of the unknowns (see ``dofs``).

    symmetry   "quarter" (default: the paper's mirror-symmetric states), "half", "none"
    sector     (chi1, chi2), characters of the two mirrors: (1, 1) the symmetric states; the
               other sectors are perturbations odd under S1 and/or S2 (spectra only)
    hold       the contact hold: i = 1 and N/2 + 1 held on the axis, x = 0 (and z = 0
               in the twist problem), the paper's stand-in for short-range repulsion
    fixed_X    the fixed-X condition of Figs. 3 and 6b: x_1 = -x_{N/2+1} = X,
               y = z = 0 on both; everything else relaxes
    clamp_ref  the F = 0, phi0 = 0 spheroid (N, 3) whose end regions Eq. (7) clamps,
               rotated by +/- phi0 (twist problems only)
    """

    symmetry: str = "quarter"
    sector: tuple[int, int] = (1, 1)
    hold: bool = False
    fixed_X: float | None = None
    clamp_ref: np.ndarray | None = None

    def with_(self, **changes) -> Constraints:
        return replace(self, **changes)


class Problem:
    """The reduced ODE of a ``RingChain`` under ``Constraints``.

    ``rhs(y)`` is dy/dt, ``jac(y)`` the CSC data of its Jacobian on ``dofs.pattern``.
    """

    def __init__(self, model: RingChain, constraints: Constraints | None = None) -> None:
        c = constraints or Constraints()
        N = model.N
        if c.symmetry == "quarter" and N % 4:
            raise ParameterError(f"N must be divisible by 4 for the symmetric states, got {N}")
        if c.hold and c.fixed_X is not None:
            raise ParameterError("hold and fixed_X exclude each other")
        mask = np.zeros((N, 3), bool)
        vals = np.zeros((N, 3))
        if not model.twist:
            mask[:, 2] = True  # planar problems: z = 0 (Eqs. 1-6)
        if model.twist:
            if c.clamp_ref is None:
                raise ParameterError("the twist problem needs clamp_ref (the F=0 spheroid)")
            if N % 4:
                raise ParameterError(f"N must be divisible by 4 for the twist problem, got {N}")
            if model.clamp_rule != "symmetric" and c.symmetry != "none":
                raise ParameterError(f"clamp_rule {model.clamp_rule!r} breaks the mirror symmetry: "
                                     "use the full-ring unknowns (solver.symmetry: none)")
            cm = clamp_mask(N, model.clamp_rule)
            mask[cm] = True
            vals[cm] = clamp_positions(np.asarray(c.clamp_ref), model.phi0)[cm]
        pair = [0, N // 2]
        if c.hold:
            mask[pair, 0] = True
            mask[pair, 2] = True
        if c.fixed_X is not None:
            mask[pair] = True
            vals[pair] = 0.0
            vals[0, 0], vals[N // 2, 0] = c.fixed_X, -c.fixed_X
        self.model = model
        self.constraints = c
        self.dofs = DofMap.build(N, c.symmetry, mask, vals, c.sector)
        self._blocks = None

    # --- the ODE ----------------------------------------------------------------
    def full(self, y: np.ndarray) -> np.ndarray:
        return self.dofs.full(y)

    def free(self, r: np.ndarray) -> np.ndarray:
        return self.dofs.free(r)

    def rhs(self, y: np.ndarray) -> np.ndarray:
        """dy/dt = S f(A y + b)."""
        return self.dofs.reduce_forces(forces(self.model, self.full(y), self.dofs.particles))

    def jac(self, y: np.ndarray) -> np.ndarray:
        """CSC data of d(dy/dt)/dy = S J A on ``self.dofs.pattern``."""
        return self.dofs.reduce_jacobian(jacobian_blocks(self.model, self.full(y), self.dofs.particles))

    def jac_matrix(self, y: np.ndarray):
        """S J A as a scipy CSC matrix."""
        J = self.dofs.pattern.copy()
        J.data = self.jac(y)
        return J

    def jac_matrix_at(self, r: np.ndarray):
        """S J A evaluated at the full state r (for a sector, r is the symmetric state)."""
        J = self.dofs.pattern.copy()
        J.data = self.dofs.reduce_jacobian(jacobian_blocks(self.model, r, self.dofs.particles))
        return J

    # --- diagnostics ------------------------------------------------------------
    def residual(self, y: np.ndarray) -> float:
        """max |dy/dt| over the unknowns, relative to ``model.force_scale``."""
        f = self.rhs(y)
        return float(np.max(np.abs(f)) / self.model.force_scale) if f.size else 0.0

    def pair_force(self, r: np.ndarray) -> float:
        """f_x on particle i = 1 from the full force (Eq. 4): v = dx_1/dt of Figs. 3, 6b.

        On the contact hold this is the net force on the held particle: it is
        released when this points outward (> 0).
        """
        return float(forces(self.model, r)[0, 0])
