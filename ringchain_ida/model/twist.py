"""The twisted ring chain: clamped end regions rotated by +/- phi0 (Eq. 7), pressure along e_t (Eq. 8)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from . import geometry
from .base import ParameterError, register
from .chain import RingChain, kernels_sign


def pressure_sign(N: int) -> np.ndarray:
    """The sign s_i of e_t, Eq. (8) (``chain.kernels_sign``)."""
    return kernels_sign(N)


@register
@dataclass(frozen=True)
class TwistChain(RingChain):
    """The 3D twist problem: Eq. (8) with the end regions of Eq. (7) clamped.

    Constraints need ``clamp_ref``: the F = 0, phi0 = 0 spheroid whose end regions
    Eq. (7) rotates by +/- phi0.
    """

    kind = "twist"
    COST = (7.8, 1.33, 1500.0)  # measured (runner/cost.py): more CVODE steps at larger N
    TWISTED_PRESSURE = True  # e_t = s_i (-z_i, 0, x_i) / rho_i, Eq. (8); e_z on the axis (its in-plane limit)

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.N % 4:
            raise ParameterError(f"N must be divisible by 4 for the twist problem, got {self.N}")

    def _model_pins(self, constraints: Any, mask: np.ndarray, vals: np.ndarray) -> None:
        if constraints.clamp_ref is None:
            raise ParameterError("the twist problem needs clamp_ref (the F=0 spheroid)")
        if self.clamp_rule != "symmetric" and constraints.symmetry != "none":
            raise ParameterError(f"clamp_rule {self.clamp_rule!r} breaks the mirror symmetry: "
                                 "use the full-ring unknowns (solver.symmetry: none)")
        cm = geometry.clamp_mask(self.N, self.clamp_rule)
        mask[cm] = True
        vals[cm] = geometry.clamp_positions(np.asarray(constraints.clamp_ref), self.phi0)[cm]

    def profile_2d(self, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(+/- r_i, y_i): the distance from the y axis, signed by the side of the ring."""
        return np.hypot(r[:, 0], r[:, 2]) * pressure_sign(self.N), r[:, 1].copy()

    profile_xlabel = "$r_i$ (signed by side)"
