"""Closed-form results to check the numerics against (independent derivations).

* Eq. (3): the circle radius R = P / (4 K sin^2(pi/N)) ~ P N^2 / (4 K pi^2).
* Eq. (5): the remerging force F_c = 4 K R' sin(phi'/2) cos(phi'/2) = P cot(2 pi / N)
  ~ N P / (2 pi) (two lattice circles of N/2 particles, phi' = 4 pi / N).  It counts the
  springs only; the contact particle also feels its own pressure P along +x, so the
  release threshold of the held two-cell state is F_rel ~ P (cot(2 pi/N) + 1).
* Twist release: on the contact hold the two cells touch only at the axis, and the
  force field is invariant under rotations about y (springs, squeeze, and the
  azimuthal e_t of Eq. 8), so each cell is the untwisted held cell rotated rigidly
  by +/- phi0.  With (x_2, y_2) the neighbour of the held particle at phi0 = 0,
  the outward force on i = 1 is
      f(phi0) = 2 K x_2 cos(phi0) + P y_2 / sqrt(y_2^2 + x_2^2 sin^2(phi0)),
  and the necked state is released where f = 0: just above pi/2.
"""

from __future__ import annotations

import math

from scipy.optimize import brentq


def circle_radius(N: int, K: float, P: float) -> float:
    """Eq. (3), exact on the lattice."""
    return P / (4.0 * K * math.sin(math.pi / N) ** 2)


def circle_radius_continuum(N: int, K: float, P: float) -> float:
    """Eq. (3), the paper's approximation P N^2 / (4 K pi^2)."""
    return P * N * N / (4.0 * K * math.pi**2)


def remerging_force_eq5(N: int, P: float) -> float:
    """Eq. (5) on the lattice: 4 K R' sin(phi'/2) cos(phi'/2) = P cot(2 pi / N)."""
    return P / math.tan(2.0 * math.pi / N)


def remerging_force_continuum(N: int, P: float) -> float:
    """Eq. (5), the paper's approximation N P / (2 pi)."""
    return N * P / (2.0 * math.pi)


def release_force_estimate(N: int, P: float) -> float:
    """Eq. (5) plus the contact particle's own pressure: P (cot(2 pi/N) + 1)."""
    return remerging_force_eq5(N, P) + P


def twist_release_force(phi0: float, K: float, P: float, x2: float, y2: float) -> float:
    """Outward force on the held particle of the rigidly twisted necked state (see above)."""
    s = math.sin(phi0)
    return 2.0 * K * x2 * math.cos(phi0) + P * y2 / math.sqrt(y2 * y2 + x2 * x2 * s * s)


def twist_release_angle(K: float, P: float, x2: float, y2: float) -> float:
    """The phi0 in (0, pi) at which ``twist_release_force`` vanishes."""
    return float(brentq(lambda p: twist_release_force(p, K, P, x2, y2), 1e-9, math.pi - 1e-9, xtol=1e-14, rtol=1e-15))
