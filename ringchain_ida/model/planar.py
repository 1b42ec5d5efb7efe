"""The planar ring chain: z = 0 and the pressure along e_z (Eqs. 1-6)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .base import register
from .chain import RingChain


@register
@dataclass(frozen=True)
class PlanarChain(RingChain):
    """The ring chain in the plane z = 0, Eqs. (1), (4), (6); phi0 plays no role."""

    kind = "planar"

    def normal_field(self, r: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, None]:
        e = np.zeros((rows.size, 3))
        e[:, 2] = 1.0
        return e, None

    def split_checks(self, r: np.ndarray) -> dict[str, float]:
        """A held (split) state at K'' = 0: the mean radius of the upper cell against two lattice
        circles of N/2 particles, P / (4 K sin^2(2 pi / N)) (Eq. 5's geometry)."""
        if self.K2 != 0.0 or self.kappa != 0.0:
            return {}
        cell = r[: self.N // 2, :2]
        return {"cell_radius": float(np.linalg.norm(cell - cell.mean(axis=0), axis=1).mean()),
                "cell_radius_theory": self.P / (4.0 * self.K * math.sin(2.0 * math.pi / self.N) ** 2)}

    def _model_pins(self, constraints: Any, mask: np.ndarray, vals: np.ndarray) -> None:
        mask[:, 2] = True  # z = 0 (Eqs. 1-6)
