"""A discrete bending energy for one ring chain: force, Jacobian blocks, continuum modulus, mode spectrum.

The paper neglects bending (Sec. I) and leaves it to a bilayer model (Sec. IV, see ``bilayer``).
The simplest discrete curvature energy of a chain of N particles (rows m = i - 1, cyclic) is

    E_b = (kappa / 2) sum_m |r_{m+1} - 2 r_m + r_{m-1}|^2 / a0^3,

with a0 a fixed length (the bond of the reference circle, a0 = 2 pi R / N), so E_b is quadratic
and its force, dr_m/dt = -dE_b/dr_m, is linear (overdamped dynamics as in Eq. 1):

    f_m = -(kappa / a0^3) (r_{m+2} - 4 r_{m+1} + 6 r_m - 4 r_{m-1} + r_{m-2}).

Its Jacobian is constant: block (m, m+j) = -(kappa / a0^3) c_j I with c = [6, -4, -4, 1, 1] on the
stencil slots [0, +1, -1, +2, -2].

Continuum.  For bonds of length a along a smooth curve, r_{m+1} - 2 r_m + r_{m-1} = a^2 c n + O(a^4)
(c the curvature), so E_b = (kappa_c / 2) oint c^2 ds with kappa_c = kappa (a / a0)^3
(``kappa_continuum``): kappa_c = kappa when the bonds have the reference length.  The form is
isotropic (it is |r''|^2): it also penalises the tangential strain gradient a^2 (u_t'')^2, which the
bilayer's coupling does not (``bilayer``: there only the normal curvature costs energy).

Lattice spectrum.  On a Cartesian Fourier mode r_m = v e^{i k m} the force is
-(kappa / a0^3) (2 sin(k/2))^4 v: the lattice factor (2 sin(k/2))^4 replaces (k)^4 of the continuum.
At the circle of radius R (``circle_radius``) with the ring chain of Eq. (1) the shape mode of
number q, radial R A cos(q theta_m) and tangential R B sin(q theta_m), obeys d(A, B)/dt = J(q) (A, B)
with the exact 2 x 2 matrix (``ring_mode_matrix``; phi = 2 pi / N)

    J(q) = K M + (P / R) Pi - (kappa / a0^3) M^2,
    M    = [[2 cos(phi) cos(q phi) - 2, -2 sin(phi) sin(q phi)], [-2 sin(phi) sin(q phi), same]],
    Pi   = [[0, 0], [cos(phi) sin(q phi) / sin(phi), cos(q phi)]],

M being the discrete Laplacian in these coordinates (eigenvalues -(2 sin((q -/+ 1) phi / 2))^2 on
(1, -/+ 1)), Pi the linearised pressure direction u x e_z (Eq. 1), and P / R = 4 K sin^2(phi/2) +
16 kappa sin^4(phi/2) / a0^3 the circle's balance.  q = 0 (B) is the rotation and q = 1 (1, -1) the
translation, both with rate 0.  The bending term is diagonal on (1, -/+ 1) (the Cartesian modes
q -/+ 1), so the trace of J(q), the sum of the two rates of mode q, is linear in kappa.

Static stiffness.  Holding the radial mode and letting the tangential one relax (kappa = 0), the
chain settles exactly where no bond stretches to first order (J_BA / J_BB = sin(phi/2) cos(q phi/2) /
(cos(phi/2) sin(q phi/2)), the ratio of the bond-stretch vector), and the force per radial
displacement is k(q) = 4 K (sin^2(q phi/2) - sin^2(phi/2)) (``ring_static_stiffness``; K phi^2 (q^2 - 1)
in the continuum), whatever bond-stretch stiffness is added.
"""

from __future__ import annotations

import math

import numpy as np

# slot order of the 5-point stencil and the coefficients of the 4th difference on it
SLOTS = (0, 1, -1, 2, -2)
_COEF = np.array([6.0, -4.0, -4.0, 1.0, 1.0])


def bending_neighbours(N: int) -> np.ndarray:
    """Stencil (5, N): row m's slots m, m+1, m-1, m+2, m-2 (mod N)."""
    m = np.arange(N)
    return np.stack([(m + s) % N for s in SLOTS])


def _rows(N: int, rows: np.ndarray | None) -> np.ndarray:
    return np.arange(N) if rows is None else np.asarray(rows)


def bending_energy(r: np.ndarray, kappa: float, a0: float) -> float:
    """E_b = (kappa/2) sum |r_{m+1} - 2 r_m + r_{m-1}|^2 / a0^3 (r of shape (N, 3), cyclic)."""
    d2 = np.roll(r, -1, axis=0) - 2.0 * r + np.roll(r, 1, axis=0)
    return float(0.5 * kappa * np.sum(d2 * d2) / a0**3)


def bending_forces(r: np.ndarray, kappa: float, a0: float, rows: np.ndarray | None = None) -> np.ndarray:
    """f_m = -(kappa/a0^3)(r_{m+2} - 4 r_{m+1} + 6 r_m - 4 r_{m-1} + r_{m-2}) at ``rows`` (all if None)."""
    N = r.shape[0]
    m = _rows(N, rows)
    nb = bending_neighbours(N)[:, m]
    return -(kappa / a0**3) * np.einsum("s,snc->nc", _COEF, r[nb])


def bending_blocks(r: np.ndarray, kappa: float, a0: float, rows: np.ndarray | None = None) -> np.ndarray:
    """Jacobian blocks (5, n, 3, 3) of ``bending_forces`` on the slots [0, +1, -1, +2, -2] (constant)."""
    n = _rows(r.shape[0], rows).size
    B = np.zeros((5, n, 3, 3))
    diag = -(kappa / a0**3) * _COEF
    for c in range(3):
        B[:, :, c, c] = diag[:, None]
    return B


def kappa_continuum(kappa: float, a0: float, a: float | None = None) -> float:
    """kappa_c = kappa (a/a0)^3, the modulus of (kappa_c/2) oint c^2 ds for bonds of length a (a0 if None)."""
    return kappa if a is None else kappa * (a / a0) ** 3


def circle_radius(N: int, K: float, P: float, kappa: float = 0.0, a0: float = 1.0) -> float:
    """R = P / (4 K s^2 + 16 kappa s^4 / a0^3), s = sin(pi/N): Eq. (3) with the bending force on a circle.

    On the circle of radius R the 4th difference is 16 s^4 R times the outward unit vector, so the
    bending force points inward, like the springs (4 K s^2 R), and both balance the pressure P.
    """
    s2 = math.sin(math.pi / N) ** 2
    return P / (4.0 * K * s2 + 16.0 * kappa * s2 * s2 / a0**3)


def ring_mode_matrix(N: int, K: float, q: int | np.ndarray, kappa: float = 0.0, a0: float = 1.0) -> np.ndarray:
    """The exact 2 x 2 mode matrix J(q) (..., 2, 2) of springs + pressure (Eq. 1) + bending at the circle.

    Basis (A, B): radial displacement R A cos(q theta), tangential R B sin(q theta); see the module
    docstring.  The circle is the one of ``circle_radius``: its balance fixes P / R, so J(q) does not
    depend on P otherwise.
    """
    q = np.asarray(q, float)
    phi = 2.0 * math.pi / N
    c, s1 = math.cos(phi), math.sin(phi)
    cq, sq = np.cos(q * phi), np.sin(q * phi)
    M = np.empty(q.shape + (2, 2))
    M[..., 0, 0] = M[..., 1, 1] = 2.0 * c * cq - 2.0
    M[..., 0, 1] = M[..., 1, 0] = -2.0 * s1 * sq
    Pi = np.zeros_like(M)
    Pi[..., 1, 0] = c * sq / s1
    Pi[..., 1, 1] = cq
    s2 = math.sin(phi / 2) ** 2
    p_over_R = 4.0 * K * s2 + 16.0 * kappa * s2 * s2 / a0**3
    return K * M + p_over_R * Pi - (kappa / a0**3) * (M @ M)


def ring_static_stiffness(N: int, K: float, q: int | np.ndarray) -> np.ndarray:
    """k(q) = 4 K (sin^2(q pi/N) - sin^2(pi/N)): Schur complement -(J_AA - J_AB J_BA / J_BB) of J(q), kappa = 0."""
    q = np.asarray(q, float)
    return 4.0 * K * (np.sin(q * np.pi / N) ** 2 - math.sin(math.pi / N) ** 2)
