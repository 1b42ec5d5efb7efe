"""The twisted ring chain: clamped end regions rotated by +/- phi0 (Eq. 7), pressure along e_t (Eq. 8)."""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import geometry
from .base import ParameterError, register
from .chain import RingChain

_EPS_RHO = 1e-300


@functools.lru_cache(maxsize=64)
def pressure_sign(N: int) -> np.ndarray:
    """The sign s_i of e_t, Eq. (8): + for i <= N/4 and i >= 3N/4 + 1, - for N/4 + 1 <= i <= 3N/4.

    With m = i - 1 that is + for m < N/4 or m >= 3N/4.  In the z = 0 plane this makes
    e_t = e_z on both halves, so Eq. (8) reduces to Eq. (1) there.
    """
    m = np.arange(N)
    s = np.where((4 * m < N) | (4 * m >= 3 * N), 1.0, -1.0)
    s.flags.writeable = False  # cached
    return s


@register
@dataclass(frozen=True)
class TwistChain(RingChain):
    """The 3D twist problem: Eq. (8) with the end regions of Eq. (7) clamped.

    Constraints need ``clamp_ref``: the F = 0, phi0 = 0 spheroid whose end regions
    Eq. (7) rotates by +/- phi0.
    """

    kind = "twist"

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.N % 4:
            raise ParameterError(f"N must be divisible by 4 for the twist problem, got {self.N}")

    def normal_field(self, r: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """e_t = s_i (-z_i, 0, x_i) / rho_i, rho_i = sqrt(x_i^2 + z_i^2) (Eq. 8).

        On the axis (rho_i = 0) its limit in the z = 0 plane, e_z, with zero derivative.
        """
        n = rows.size
        e = np.zeros((n, 3))
        s = pressure_sign(self.N)[rows]
        x, z = r[rows, 0], r[rows, 2]
        rho2 = x * x + z * z
        on_axis = rho2 <= _EPS_RHO
        rho = np.sqrt(np.where(on_axis, 1.0, rho2))
        e[:, 0] = -s * z / rho
        e[:, 2] = s * x / rho
        e[on_axis] = 0.0
        e[on_axis, 2] = 1.0
        # de/dx = s (z x, 0, z^2) / rho^3 ; de/dz = s (-x^2, 0, -x z) / rho^3
        de = np.zeros((n, 3, 3))
        r3 = rho**3
        de[:, 0, 0] = s * z * x / r3
        de[:, 2, 0] = s * z * z / r3
        de[:, 0, 2] = -s * x * x / r3
        de[:, 2, 2] = -s * x * z / r3
        de[on_axis] = 0.0
        return e, de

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
