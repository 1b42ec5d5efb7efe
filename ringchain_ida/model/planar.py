"""The planar ring chain: z = 0 and the pressure along e_z (Eqs. 1-6).

Its contact (``PairMeeting``) is the forced pair meeting, wherever the two particles are:
their x-gap closing while they are within a bond length of each other in y.  If the gap
closes farther apart in y the pair passes by (no contact).  A ring that crosses itself is
an error naming the crossing bonds (``self_intersection``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import segments
from .base import ContactGeometry, register
from .chain import RingChain


@register
@dataclass(frozen=True)
class PlanarChain(RingChain):
    """The ring chain in the plane z = 0, Eqs. (1), (4), (6); phi0 plays no role."""

    kind = "planar"
    unused_parameters = frozenset({"phi0", "clamp_rule"})  # the twist angle and its clamps (Eq. 7)

    def split_checks(self, r: np.ndarray) -> dict[str, float]:
        """A held (split) state at K'' = 0: the mean radius of the upper cell against two lattice
        circles of N/2 particles, P / (4 K sin^2(2 pi / N)) (Eq. 5's geometry)."""
        if self.K2 != 0.0 or self.kappa != 0.0:
            return {}
        cell = r[: self.N // 2, :2]
        return {
            "cell_radius": float(np.linalg.norm(cell - cell.mean(axis=0), axis=1).mean()),
            "cell_radius_theory": self.P / (4.0 * self.K * math.sin(2.0 * math.pi / self.N) ** 2),
        }

    def neck_radius(self, r: np.ndarray) -> float:
        """X = |x_1 - x_{N/2+1}| / 2, half the x-gap of the forced pair wherever it is (x_1 in the
        mirror-symmetric states; blind to the translations of the full space)."""
        return 0.5 * abs(float(r[0, 0] - r[self.N // 2, 0]))

    def _model_pin_mask(self, constraints: Any, mask: np.ndarray) -> None:
        mask[:, 2] = True  # z = 0 (Eqs. 1-6)

    def _model_pin_values(self, constraints: Any, vals: np.ndarray) -> None:
        pass  # z = 0

    def _pair_glued(self, constraints: Any) -> bool:
        return constraints.symmetry in ("half", "none")

    def shares(self, constraints: Any) -> tuple[tuple[int, int, int], ...]:
        """The held pair glued where it met: x (and y in the full space) of N/2+1 follow i = 1's."""
        if not (constraints.hold and self._pair_glued(constraints)):
            return ()
        q = self.N // 2
        return ((q, 0, 0),) if constraints.symmetry == "half" else ((q, 0, 0), (q, 1, 0))

    def contact_geometry(self, constraints: Any) -> ContactGeometry:
        return PairMeeting(self, constraints)


CLEARANCE_RETRY = 8  # full checks between two tries of a clearance that did not pay


class PairMeeting(ContactGeometry):
    """The planar contact: the forced pair meeting (``PlanarChain``).

    Gap sigma (x_1 - x_{N/2+1}) / 2, with sigma the side the pair is on (kept from step to
    step; in the symmetric states sigma = +1 and this is the paper's X).  Its zero is a contact
    if |y_1 - y_{N/2+1}| <= one bond length (always, in the mirror-symmetric states), else a pass.
    Release: the net outward force on the pair, (f_x(1) - f_x(N/2+1)) / 2 > 0.
    """

    def __init__(self, model: PlanarChain, constraints: Any) -> None:
        super().__init__(model, constraints)
        self.open = not constraints.hold and constraints.fixed_X is None
        self.sigma: float | None = None
        self.check_every_step = constraints.symmetry != "quarter"  # both mirrors keep the ring simple
        self._simple: tuple[np.ndarray, float] | None = None  # a state known simple, and its bond clearance
        self._skipped = 0  # checks the current clearance has saved
        self._unpaid = CLEARANCE_RETRY  # full checks since a clearance last paid for itself (first: compute one)

    def _dx(self, r: np.ndarray) -> float:
        return float(r[0, 0] - r[self.model.N // 2, 0])

    def gaps(self, r: np.ndarray) -> np.ndarray:
        if not self.open:
            return np.zeros(0)
        if self.sigma is None:
            self.accept(r)
        return np.array([self.sigma * 0.5 * self._dx(r)])

    def accept(self, r: np.ndarray) -> None:
        if not self.open:
            return
        dx = self._dx(r)
        if abs(dx) > 1e-9 * self.model.bond_length():
            self.sigma = 1.0 if dx > 0 else -1.0
        elif self.sigma is None:  # on the meeting line: the side the pair is moving to
            f = self.model.forces(r, np.array(self.model.pair))
            self.sigma = 1.0 if f[0, 0] - f[1, 0] >= 0 else -1.0

    def made(self, k: int, r: np.ndarray) -> Any:
        dy = abs(float(r[0, 1] - r[self.model.N // 2, 1]))
        return "pair" if dy <= self.model.bond_length() else None

    def releases(self, r: np.ndarray, f: np.ndarray, holds: list) -> np.ndarray:
        return np.array([self.model.release_force(r) for _ in holds])

    def topology_error(self, r: np.ndarray) -> str | None:
        """The crossing bonds, or None.  Exact and cheap along a trajectory: while every particle is within
        half the bond clearance c of a state known simple (``bond_clearance``), no two non-adjacent bonds can
        meet (each point of a bond moves at most delta, so their distance stays >= c - 2 delta > 0).

        The clearance costs 1.5-2 full checks, so it is computed again only while it pays: after it saved
        two checks, else after ``CLEARANCE_RETRY`` full checks without one (large N: steps move particles farther
        than the bond length, and the full check runs at every step).
        """
        p = np.asarray(r, float)[:, :2]
        if self._simple is not None and self._simple[0].shape == p.shape:
            d = p - self._simple[0]
            if 2.0 * math.sqrt(float(np.max(np.einsum("ij,ij->i", d, d)))) < self._simple[1]:
                self._skipped += 1
                return None
        hit = self_intersection(r)
        if hit is None:
            if self._simple is not None:
                self._unpaid = 0 if self._skipped >= 2 else 1
            else:
                self._unpaid += 1
            self._skipped = 0
            if self._unpaid == 0 or self._unpaid > CLEARANCE_RETRY:
                self._simple = (p.copy(), bond_clearance(r))  # r: (N, 3), read without a copy
            else:
                self._simple = None
            return None
        a, b = hit
        N = self.model.N
        return (
            f"the ring crosses itself: bond ({a + 1}, {(a + 1) % N + 1}) crosses bond ({b + 1}, {(b + 1) % N + 1}) "
            f"(particles i, 1-based)"
        )


def bond_clearance(p: np.ndarray) -> float:
    """A lower bound of the distance between any two non-adjacent bonds of the simple closed polygon p (N, 2),
    or of the x, y columns of a state (N, 3).

    min(L, the nearest non-adjacent bonds' distance), L the longest bond (each distance the nearest of the
    four endpoint-to-segment distances; they do not cross): ``segments.clearance``, a compiled bond grid,
    O(N).  0 if two bonds touch.
    """
    return float(segments.clearance(p))


def self_intersection(r: np.ndarray) -> tuple[int, int] | None:
    """The first pair (a < b, smallest a, then b) of bonds (a, a+1), (b, b+1) of the closed (x, y) polygon
    that properly cross, or None.

    ``segments.first_crossing``: a compiled bond grid, O(N), and the exact orientation test.  Bonds sharing
    a particle, and bonds that only touch (at a held contact) or overlap collinearly, do not count.
    """
    a, b = segments.first_crossing(r)
    return None if a < 0 else (int(a), int(b))
