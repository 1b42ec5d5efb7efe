"""The bilayer ring chain: the paper's "inner and outer ring chains" (Sec. IV), with its bending rigidity.

Sites (rows): 0..N-1 the outer leaflet r_m, N..2N-1 the inner leaflet s_m (row N + m), m = i - 1 as in
``params``; so the forced pair of Eq. (4) is rows 0 and N/2 as in the single chain.  Every particle
obeys overdamped dynamics dr/dt = f as in Eq. (1).  With phi = 2 pi / N, sigma = sin(phi/2):

  leaflets   K (r_{m+1} - 2 r_m + r_{m-1}) and the same for s (zero-rest-length springs, Eq. 1);
  pressure   P_o u x e on the outer, P_i u x e on the inner leaflet, u = (x_{m+1} - x_{m-1}) / |...|
             of the particle's own leaflet, e = e_z (planar, Eq. 1) or e_t (twist, Eq. 8).
             The pressure difference acts across the whole membrane: P_o + P_i = P per site.  The
             default split "balanced" puts on each leaflet what its own tension carries on the
             reference circle, P_o : P_i = R_o : R_i, so that circle is an exact equilibrium with an
             unstressed coupling; "outer" puts all of P on the outer leaflet (the coupling then
             carries the inner leaflet's tension; the rungs are pre-stretched);
  coupling   springs K_h with rest lengths from the reference circle, -K_h (1 - L/l) (x - y) on x for
             each partner y: rungs r_m - s_m (L = h) and diagonals r_m - s_{m+1}, r_{m+1} - s_m
             (L = d0, d0^2 = h^2 + 4 R_o R_i sigma^2 = h^2 + a_o a_i);
  squeeze    -K'' (x, 0, z) on both leaflets (Eq. 6), K'' = 4 K' sin^2(pi/N): each leaflet is a
             surface of revolution whose latitude circles carry the paper's virtual chain, so the
             membrane has 2K along and 2K' across the meridian, the paper's ratio K'/K;
  constriction  -/+ F e_x on the outer forced pair, rows 0 and N/2 (Eq. 4): the ring presses from outside.

Reference circle (balanced): R_o + R_i = P / (4 K sigma^2) (each leaflet satisfies Eq. 3 with its
share), R_o - R_i = h; its mid radius R_m = P / (8 K sigma^2) is half the single chain's (tension 2 K a).

Contact rule.  The two halves of the membrane touch when the inner leaflet's forced sites (rows N
and N + N/2) reach the axis x = 0: ``contact_gap`` = min(x_{s_0}, -x_{s_{N/2}}), the smaller signed
distance of the two to the axis (= x_{s_0} in mirror-symmetric states); the hold pins their x (and z
in the twist problem) at 0 and ends when the net outward force on them,
``release_force`` = (f_x(s_0) - f_x(s_{N/2})) / 2, turns positive.  The fixed-X condition pins the same
inner pair at (+/-X, 0, 0), so X runs from the open state down to contact (X = 0).

Bending rigidity (docs/bilayer.md): with rigid shear coupling the leaflets at +/- h/2 are strained by
-/+ (h/2) c, each with stretch modulus K a (zero rest length: tension K a and dT/d(strain) = K a), so
kappa_inf = 2 (K a)(h/2)^2 = K a h^2 / 2.  Finite K_h lets the leaflets slip: shear modulus
G = 2 K_h a h^2 / d0^2 per length, and kappa(k) = kappa_inf / (1 + kappa_inf k^2 / G), i.e.
kappa_inf / (1 + (K d0^2 / 4 K_h) k^2).  On the lattice (flat ladder, exact) the static bending
stiffness per particle is b(k) = (8 kappa_inf / a^3) sin^4(k/2) / (cos^2(k/2) + mu sin^2(k/2)),
mu = K d0^2 / (K_h a^2).  It is static: the free relaxation rates do not show it (the leaflets are
isotropic, so the unsheared bending-plus-slip mode relaxes at the bare leaflet rate).  Planar: this
is the in-plane bending; twist: the same for the meridian's curvature, while bending out of the
ladder's plane and its torsion cost nothing in the coupling at quadratic order.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import scipy.sparse as sp

from .base import Model, ParameterError, register
from .chain import SECTORS, RingChain, interleaved_position, mirror_group
from .geometry import clamp_mask
from .modes import fourier_blocks  # noqa: F401  (re-exported: the bilayer's spectra)
from .twist import pressure_sign

_EPS_RHO = 1e-300
SPLITS = ("balanced", "outer")
CLAMP_RULES = ("symmetric", "integer")


# --- stencil and ordering -------------------------------------------------------------


def bilayer_neighbours(N: int) -> np.ndarray:
    """Stencil (6, 2N).  Outer row m: m, m+1, m-1, inner m, inner m+1, inner m-1; inner row N + m:
    inner m, m+1, m-1, outer m, outer m+1, outer m-1 (slot 3 the rung, slots 4, 5 the diagonals)."""
    m = np.arange(N)
    mp, mm = (m + 1) % N, (m - 1) % N
    outer = np.stack([m, mp, mm, N + m, N + mp, N + mm])
    inner = np.stack([N + m, N + mp, N + mm, m, mp, mm])
    return np.concatenate([outer, inner], axis=1)


def bilayer_band_position(N: int) -> np.ndarray:
    """(2N,) positions: the ring interleaved (``dofs.interleaved_position``), outer at 2 pos, inner at 2 pos + 1."""
    pos = interleaved_position(N)
    return np.concatenate([2 * pos, 2 * pos + 1])


# --- reference geometry ---------------------------------------------------------------


def reference_radii(N: int, K: float, P: float, h: float) -> tuple[float, float]:
    """(R_o, R_i) of the reference circle: R_o + R_i = P / (4 K sin^2(pi/N)), R_o - R_i = h."""
    R1 = P / (4.0 * K * math.sin(math.pi / N) ** 2)
    return 0.5 * (R1 + h), 0.5 * (R1 - h)


def two_circles(N: int, R_o: float, R_i: float) -> np.ndarray:
    """(2N, 3): outer and inner site m at theta = 2 pi m / N on radii R_o and R_i, z = 0."""
    th = 2.0 * np.pi * np.arange(N) / N
    c, s = np.cos(th), np.sin(th)
    z = np.zeros(N)
    return np.concatenate([np.stack([R_o * c, R_o * s, z], 1), np.stack([R_i * c, R_i * s, z], 1)])


# --- the kernels ----------------------------------------------------------------------


def _normal_field(N: int, r: np.ndarray, j: np.ndarray, twist: bool):
    """e of the pressure term at rows j and de/dr (None if constant): e_z (Eq. 1) or e_t (Eq. 8).

    e_t = s_m (-z, 0, x) / rho with s_m = ``pressure_sign`` of the site's m = j mod N (the same for both
    leaflets); on the axis (rho = 0) its limit in the z = 0 plane, e_z, with zero derivative.
    """
    n = j.size
    e = np.zeros((n, 3))
    if not twist:
        e[:, 2] = 1.0
        return e, None
    s = pressure_sign(N)[j % N]
    x, z = r[j, 0], r[j, 2]
    rho2 = x * x + z * z
    on_axis = rho2 <= _EPS_RHO
    rho = np.sqrt(np.where(on_axis, 1.0, rho2))
    e[:, 0] = -s * z / rho
    e[:, 2] = s * x / rho
    e[on_axis] = (0.0, 0.0, 1.0)
    de = np.zeros((n, 3, 3))
    r3 = rho**3
    de[:, 0, 0] = s * z * x / r3
    de[:, 2, 0] = s * z * z / r3
    de[:, 0, 2] = -s * x * x / r3
    de[:, 2, 2] = -s * x * z / r3
    de[on_axis] = 0.0
    return e, de


def _cross_matrix(a: np.ndarray) -> np.ndarray:
    """[a]_x per row (n, 3, 3): [a]_x b = a x b."""
    c = np.zeros(a.shape[:-1] + (3, 3))
    c[..., 0, 1], c[..., 0, 2] = -a[..., 2], a[..., 1]
    c[..., 1, 0], c[..., 1, 2] = a[..., 2], -a[..., 0]
    c[..., 2, 0], c[..., 2, 1] = -a[..., 1], a[..., 0]
    return c


def _rows(N: int, rows: np.ndarray | None) -> np.ndarray:
    return np.arange(2 * N) if rows is None else np.asarray(rows)


def _pressure_weights(params: Any, j: np.ndarray) -> np.ndarray:
    return np.where(j < params.N, params.P_outer, params.P_inner)


def _rest_lengths(params: Any) -> np.ndarray:
    return np.array([params.h, params.diagonal_rest, params.diagonal_rest])


def _coupling_geometry(r: np.ndarray, j: np.ndarray, nb: np.ndarray, L: np.ndarray):
    """d = x_j - x_partner (3, n, 3) for slots 3..5, |d|, L/|d| (0 where |d| = 0) and d/|d|."""
    d = r[j][None] - r[nb[3:]]
    ell = np.sqrt(np.einsum("snc,snc->sn", d, d))
    pos = ell > 0.0
    ratio = np.divide(np.broadcast_to(L[:, None], ell.shape), ell, out=np.zeros_like(ell), where=pos)
    u = np.divide(d, ell[..., None], out=np.zeros_like(d), where=pos[..., None])
    return d, ell, ratio, u


def bilayer_forces(params: Any, r: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
    """dr/dt at ``rows`` of the (2N, 3) state (all if None): leaflets, pressure, coupling, squeeze, F.

    ``params`` has N, K, K_h, h, diagonal_rest, P_outer, P_inner, K2, F, twist (a ``BilayerChain``).
    """
    N = params.N
    j = _rows(N, rows)
    nb = bilayer_neighbours(N)[:, j]
    rj = r[j]
    f = params.K * (r[nb[1]] - 2.0 * rj + r[nb[2]])
    Pw = _pressure_weights(params, j)
    if np.any(Pw):
        d = r[nb[1]] - r[nb[2]]
        u = d / np.sqrt(np.einsum("ij,ij->i", d, d))[:, None]
        e, _ = _normal_field(N, r, j, params.twist)
        f[:, 0] += Pw * u[:, 1] * e[:, 2]
        f[:, 1] += Pw * (u[:, 2] * e[:, 0] - u[:, 0] * e[:, 2])
        f[:, 2] -= Pw * u[:, 1] * e[:, 0]
    if params.K_h:
        d, _, ratio, _ = _coupling_geometry(r, j, nb, _rest_lengths(params))
        f -= params.K_h * np.einsum("sn,snc->nc", 1.0 - ratio, d)
    if params.K2:
        f[:, 0] -= params.K2 * rj[:, 0]
        f[:, 2] -= params.K2 * rj[:, 2]
    if params.F:
        f[j == 0, 0] -= params.F
        f[j == N // 2, 0] += params.F
    return f


def bilayer_blocks(params: Any, r: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
    """The analytic Jacobian of ``bilayer_forces`` as blocks (6, n, 3, 3) on ``bilayer_neighbours``.

    Pressure: with g = u x e, dg/dd = -([e]_x - (e x u) u^T) / |d| (d = x_{m+1} - x_{m-1}) and, for the
    twist, dg/dx_m = [u]_x de/dx_m.  A spring -K_h (1 - L/l) d: d f/d x_j = -K_h ((1 - L/l) I + (L/l) u u^T)
    and the opposite on the partner's slot.
    """
    N = params.N
    j = _rows(N, rows)
    nb = bilayer_neighbours(N)[:, j]
    n = j.size
    B = np.zeros((6, n, 3, 3))
    eye = np.eye(3)
    B[0] = -2.0 * params.K * eye
    B[1] = B[2] = params.K * eye
    Pw = _pressure_weights(params, j)
    if np.any(Pw):
        d = r[nb[1]] - r[nb[2]]
        nd = np.sqrt(np.einsum("ij,ij->i", d, d))
        u = d / nd[:, None]
        e, de = _normal_field(N, r, j, params.twist)
        ex, ez = e[:, 0], e[:, 2]
        w = np.stack([-ez * u[:, 1], ez * u[:, 0] - ex * u[:, 2], ex * u[:, 1]], axis=1)  # e x u (e_y = 0)
        dg = -w[:, :, None] * u[:, None, :]
        dg[:, 0, 1] -= ez
        dg[:, 1, 0] += ez
        dg[:, 1, 2] -= ex
        dg[:, 2, 1] += ex
        dg *= (-Pw / nd)[:, None, None]
        B[1] += dg
        B[2] -= dg
        if de is not None:
            B[0] += Pw[:, None, None] * np.einsum("nij,njk->nik", _cross_matrix(u), de)
    if params.K_h:
        _, _, ratio, u = _coupling_geometry(r, j, nb, _rest_lengths(params))
        uu = u[..., :, None] * u[..., None, :]
        G = params.K_h * ((1.0 - ratio)[..., None, None] * eye + ratio[..., None, None] * uu)
        B[3:] += G
        B[0] -= G.sum(axis=0)
    if params.K2:
        B[0, :, 0, 0] -= params.K2
        B[0, :, 2, 2] -= params.K2
    return B


def coupling_energy(params: Any, r: np.ndarray) -> float:
    """(K_h/2) sum (l - L)^2 over rungs and diagonals (each spring once)."""
    N = params.N
    m = np.arange(N)
    o, i = r[:N], r[N:]
    total = 0.0
    d0 = params.diagonal_rest
    for a, b, L in ((o, i, params.h), (o, i[(m + 1) % N], d0), (o[(m + 1) % N], i, d0)):
        ell = np.linalg.norm(a - b, axis=1)
        total += float(np.sum((ell - L) ** 2))
    return 0.5 * params.K_h * total


def bilayer_energy(params: Any, r: np.ndarray) -> float:
    """The conservative part: leaflet springs, coupling, squeeze and F (f = -grad E when P = 0).

    Eq. (1)'s pressure has a fixed magnitude per particle; it is the gradient of P V only in the continuum.
    """
    N = params.N
    e = 0.0
    for c in (r[:N], r[N:]):
        dd = np.roll(c, -1, axis=0) - c
        e += 0.5 * params.K * float(np.sum(dd * dd))
    e += coupling_energy(params, r) if params.K_h else 0.0
    e += 0.5 * params.K2 * float(np.sum(r[:, 0] ** 2 + r[:, 2] ** 2))
    e += params.F * float(r[0, 0] - r[N // 2, 0])
    return e


def full_jacobian(model: Model, r: np.ndarray) -> sp.csr_matrix:
    """The full (3 n_sites)^2 Jacobian of any ``Model`` from its stencil and blocks (tests, spectra)."""
    nbr = model.neighbours()
    B = model.jacobian_blocks(r)
    S, n = nbr.shape
    c = np.arange(3)
    rows = np.broadcast_to(3 * np.arange(n)[None, :, None, None] + c[None, None, :, None], B.shape)
    cols = np.broadcast_to(3 * nbr[:, :, None, None] + c[None, None, None, :], B.shape)
    return sp.csr_matrix((B.ravel(), (rows.ravel(), cols.ravel())), shape=(3 * n, 3 * n))


# --- continuum theory -----------------------------------------------------------------


def kappa_rigid(K: float, a: float, h: float) -> float:
    """kappa_inf = 2 (K a) (h/2)^2 = K a h^2 / 2: two leaflets of stretch modulus K a at +/- h/2, no slip."""
    return 0.5 * K * a * h * h


def shear_modulus(K_h: float, a: float, h: float) -> float:
    """G = 2 K_h a h^2 / (a^2 + h^2) per unit length: the two diagonals of a cell resist the slip (d0^2 = a^2 + h^2)."""
    return 2.0 * K_h * a * h * h / (a * a + h * h)


def kappa_effective(K: float, K_h: float, a: float, h: float, k: float | np.ndarray = 0.0):
    """kappa(k) = kappa_inf / (1 + kappa_inf k^2 / G): the slip softens bending at wavenumber k (1/length).

    kappa_inf / G = K (a^2 + h^2) / (4 K_h) is the square of the shear-lag length; kappa(0) = kappa_inf for
    any K_h > 0 (and 0 at K_h = 0).
    """
    if K_h <= 0.0:
        return 0.0 * np.asarray(k, float)
    kr = kappa_rigid(K, a, h)
    return kr / (1.0 + kr * np.asarray(k, float) ** 2 / shear_modulus(K_h, a, h))


def ladder_bending_stiffness(K: float, K_h: float, a: float, h: float, k: float | np.ndarray):
    """b(k): the bending part of the flat ladder's static normal stiffness per particle at k (radians per site).

    Exact for the linearised ladder (W held, slip relaxed): (8 kappa_inf / a^3) sin^4(k/2) /
    (cos^2(k/2) + mu sin^2(k/2)), mu = K (a^2 + h^2) / (K_h a^2): the rigid lattice factor
    (2 sin(k/2))^4 / cos^2(k/2) and the slip; kappa k^4 a / 2 in the continuum (2 particles per site).
    In units of a rate (force per displacement per particle); it is not a free relaxation rate.
    """
    k = np.asarray(k, float)
    s2, c2 = np.sin(k / 2) ** 2, np.cos(k / 2) ** 2
    mu = np.inf if K_h <= 0.0 else K * (a * a + h * h) / (K_h * a * a)
    return 8.0 * kappa_rigid(K, a, h) / a**3 * s2 * s2 / (c2 + mu * s2)


def ring_factor(N: int, q: int | np.ndarray) -> np.ndarray:
    """1 - sin^2(pi/N) / sin^2(q pi/N), the lattice (q^2 - 1) / q^2: the ring's correction to the flat ladder.

    Measured, not derived: with it the static bending stiffness of a thin, stiff bilayer ring
    (h = 0.3 a, K_h = 100 K, N = 128) equals the flat-ladder formula within 0.4 % down to q = 2.
    """
    q = np.asarray(q, float)
    return 1.0 - math.sin(math.pi / N) ** 2 / np.sin(q * np.pi / N) ** 2


def static_radial_stiffness(Jq: np.ndarray) -> np.ndarray:
    """Force per particle and per displacement needed to hold the mean radial mode W = (w_o + w_i)/2.

    ``Jq`` (..., 4, 4) in-plane blocks of the bilayer (order w_o, u_o, w_i, u_i): the thickness w_o - w_i
    and both tangential displacements relax (Schur complement); the holding force is f_{w_o} + f_{w_i},
    divided by 2 (two particles per site) to compare with one chain.
    """
    T = np.array([[1.0, 0.5, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [1.0, -0.5, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
    Jy = T.T @ Jq @ T
    rest = np.linalg.solve(Jy[..., 1:, 1:], Jy[..., 1:, :1])[..., 0]
    return -0.5 * (Jy[..., 0, 0] - np.einsum("...i,...i->...", Jy[..., 0, 1:], rest)).real


# --- the model ------------------------------------------------------------------------


@register
@dataclass(frozen=True)
class BilayerChain(Model):
    """The bilayer ring chain (module docstring).  Parameters as in ``RingChain`` plus:

    K_h             spring constant of the rungs and diagonals between the leaflets
    h               leaflet distance of the reference circle (rung rest length), 0 <= h < P / (4 K sin^2(pi/N))
    pressure_split  "balanced" (P_o : P_i = R_o : R_i, default) or "outer" (all of P on the outer leaflet)
    """

    kind: ClassVar[str] = "bilayer"
    COST: ClassVar[tuple[float, float, float]] = (2.2, 1.0, 2200.0)  # two leaflets: twice the planar chain (assumed)

    N: int
    K: float = 64.0
    P: float = 0.01
    K_prime: float = 0.0
    F: float = 0.0
    phi0: float = 0.0
    K_h: float = 64.0
    h: float = 0.05
    twist: bool = False
    clamp_rule: str = "symmetric"
    pressure_split: str = "balanced"

    def __post_init__(self) -> None:
        if not isinstance(self.N, int) or isinstance(self.N, bool):
            raise ParameterError(f"N must be an integer, got {self.N!r}")
        if self.N < 16 or self.N % 2:
            raise ParameterError(f"N must be even and at least 16, got {self.N}")
        self._check_finite(K=self.K, P=self.P, K_prime=self.K_prime, F=self.F, phi0=self.phi0, K_h=self.K_h, h=self.h)
        for name in ("K", "P"):
            if getattr(self, name) <= 0:
                raise ParameterError(f"{name} must be positive, got {getattr(self, name)}")
        for name in ("K_prime", "F", "K_h", "h"):
            if getattr(self, name) < 0:
                raise ParameterError(f"{name} must be non-negative, got {getattr(self, name)}")
        R1 = self.P / (4.0 * self.K * math.sin(math.pi / self.N) ** 2)
        if self.h >= R1:
            raise ParameterError(f"h must be below P / (4 K sin^2(pi/N)) = {R1:g} (inner radius > 0), got {self.h}")
        if self.clamp_rule not in CLAMP_RULES:
            raise ParameterError(f"clamp_rule must be one of {CLAMP_RULES}, got {self.clamp_rule!r}")
        if self.pressure_split not in SPLITS:
            raise ParameterError(f"pressure_split must be one of {SPLITS}, got {self.pressure_split!r}")

    # --- derived constants ----------------------------------------------------------
    @property
    def K2(self) -> float:
        """K'' = 4 K' sin^2(pi/N), Eq. (6), on each leaflet."""
        return 4.0 * self.K_prime * math.sin(math.pi / self.N) ** 2

    @property
    def radii(self) -> tuple[float, float]:
        """(R_o, R_i) of the reference circle (``reference_radii``)."""
        return reference_radii(self.N, self.K, self.P, self.h)

    @property
    def mid_radius(self) -> float:
        return 0.5 * sum(self.radii)

    @property
    def bond(self) -> float:
        """a = 2 R_m sin(pi/N), the mid-surface bond of the reference circle."""
        return 2.0 * self.mid_radius * math.sin(math.pi / self.N)

    @property
    def diagonal_rest(self) -> float:
        """d0 = sqrt(h^2 + 4 R_o R_i sin^2(pi/N)) = |r_m - s_{m+1}| on the reference circle."""
        R_o, R_i = self.radii
        return math.sqrt(self.h**2 + 4.0 * R_o * R_i * math.sin(math.pi / self.N) ** 2)

    @property
    def P_outer(self) -> float:
        R_o, R_i = self.radii
        return self.P if self.pressure_split == "outer" else self.P * R_o / (R_o + R_i)

    @property
    def P_inner(self) -> float:
        return self.P - self.P_outer

    @property
    def kappa_eff(self) -> float:
        """kappa_inf = K a h^2 / 2 at the mid bond a (the k -> 0 limit for any K_h > 0)."""
        return kappa_rigid(self.K, self.bond, self.h) if self.K_h > 0 else 0.0

    # --- contract: sites and stencil --------------------------------------------------
    @property
    def n_sites(self) -> int:
        return 2 * self.N

    def neighbours(self) -> np.ndarray:
        return bilayer_neighbours(self.N)

    def forces(self, r: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        return bilayer_forces(self, r, rows)

    def jacobian_blocks(self, r: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        return bilayer_blocks(self, r, rows)

    def band_position(self) -> np.ndarray:
        return bilayer_band_position(self.N)

    def symmetry_group(self, symmetry: str) -> tuple[np.ndarray, list[tuple[np.ndarray, np.ndarray, tuple[int, int]]]]:
        """The single chain's mirrors (``chain.mirror_group``: S1, S2 and their subgroups) on both leaflets."""
        N = self.N
        reps, group = mirror_group(N, symmetry)

        def both(a: np.ndarray) -> np.ndarray:
            return np.concatenate([a, N + a])

        return both(reps), [(both(img), sgn, ab) for img, sgn, ab in group]

    def sectors(self, symmetry: str) -> list[tuple[int, int]]:
        mirror_group(self.N, symmetry)
        return SECTORS[symmetry]

    @property
    def contact_sites(self) -> np.ndarray:
        """Rows of the inner forced pair s_0, s_{N/2}: the sites that touch, are held and fixed at X."""
        return np.array([self.N, self.N + self.N // 2])

    def pins(self, constraints: Any) -> tuple[np.ndarray, np.ndarray]:
        """Frozen z (planar), both leaflets' clamps (twist, Eq. 7), hold or fixed X on the inner pair."""
        c = constraints
        N, n = self.N, 2 * self.N
        if c.hold and c.fixed_X is not None:
            raise ParameterError("hold and fixed_X exclude each other")
        if c.symmetry == "quarter" and N % 4:
            raise ParameterError(f"N must be divisible by 4 for the symmetric states, got {N}")
        mask = np.zeros((n, 3), bool)
        vals = np.zeros((n, 3))
        if not self.twist:
            mask[:, 2] = True
        else:
            if c.clamp_ref is None:
                raise ParameterError("the twist problem needs clamp_ref (the F=0 bilayer spheroid, (2N, 3))")
            ref = np.asarray(c.clamp_ref, float)
            if ref.shape != (n, 3):
                raise ParameterError(f"clamp_ref must have shape {(n, 3)}, got {ref.shape}")
            if N % 4:
                raise ParameterError(f"N must be divisible by 4 for the twist problem, got {N}")
            if self.clamp_rule != "symmetric" and c.symmetry != "none":
                raise ParameterError(f"clamp_rule {self.clamp_rule!r} breaks the mirror symmetry: use symmetry 'none'")
            cm = np.tile(clamp_mask(N, self.clamp_rule), 2)
            sgn = np.where(np.arange(n) % N < N // 2, 1.0, -1.0)
            rot = np.stack([ref[:, 0] * math.cos(self.phi0), ref[:, 1], sgn * ref[:, 0] * math.sin(self.phi0)], 1)
            mask[cm] = True
            vals[cm] = rot[cm]
        pair = self.contact_sites
        if c.hold:
            mask[pair, 0] = True
            mask[pair, 2] = True
            vals[pair, 0] = vals[pair, 2] = 0.0
        if c.fixed_X is not None:
            mask[pair] = True
            vals[pair] = 0.0
            vals[pair, 0] = (c.fixed_X, -c.fixed_X)
        return mask, vals

    # --- contract: scales -------------------------------------------------------------
    @property
    def length_scale(self) -> float:
        """R_m, the mid radius of the reference circle."""
        return self.mid_radius

    @property
    def force_scale(self) -> float:
        """K 2 pi R_m / N: one leaflet's spring tension."""
        return self.K * 2.0 * math.pi * self.mid_radius / self.N

    @property
    def rate_scale(self) -> float:
        return 4.0 * self.K * math.sin(math.pi / self.N) ** 2

    # --- contract: states and observables ---------------------------------------------
    def initial_state(self) -> np.ndarray:
        """Two concentric circles: the exact F = 0, K'' = 0 equilibrium (closed form when balanced).

        "outer": the radii solve the two radial balances (a 2 x 2 Newton on the circle forces).
        """
        R_o, R_i = self.radii
        if self.pressure_split == "balanced":
            return two_circles(self.N, R_o, R_i)
        flat = self.with_(F=0.0, K_prime=0.0, twist=False)
        N = self.N

        def radial(x: np.ndarray) -> np.ndarray:
            return flat.forces(two_circles(N, x[0], x[1]), np.array([0, N]))[:, 0]

        x = np.array([R_o, R_i])
        for _ in range(50):
            g = radial(x)
            eps = 1e-7 * x[0]
            Jn = np.stack([(radial(x + eps * e) - radial(x - eps * e)) / (2 * eps) for e in np.eye(2)], axis=1)
            dx = np.linalg.solve(Jn, -g)
            x = x + dx
            if np.abs(dx).max() <= 1e-15 * x[0]:
                break
        return two_circles(N, x[0], x[1])

    def reference_model(self) -> BilayerChain:
        return self.with_(F=0.0, phi0=0.0, twist=False)  # type: ignore[return-value]

    def neck_radius(self, r: np.ndarray) -> float:
        """X: the distance of the contact site s_0 (row N) from the y axis, hypot(x, z)."""
        return float(np.hypot(r[self.N, 0], r[self.N, 2]))

    def half_distance(self, r: np.ndarray) -> float:
        """|s_0 - s_{N/2}| / 2, half the distance of the contact (inner forced) pair (r of Fig. 2b)."""
        a, b = self.contact_sites
        return float(0.5 * np.linalg.norm(r[a] - r[b]))

    def pair_force(self, r: np.ndarray) -> float:
        """v = f_x on s_0, the pinned site of the fixed-X condition (Figs. 3, 6b)."""
        return float(self.forces(r, self.contact_sites[:1])[0, 0])

    def contact_gap(self, r: np.ndarray) -> float:
        """min(x_{s_0}, -x_{s_{N/2}}): the smaller signed distance of the inner forced sites to the axis x = 0."""
        a, b = self.contact_sites
        return float(min(r[a, 0], -r[b, 0]))

    def release_force(self, r: np.ndarray) -> float:
        """(f_x(s_0) - f_x(s_{N/2})) / 2: the net outward force on the held pair (release when > 0)."""
        f = self.forces(r, self.contact_sites)
        return float(0.5 * (f[0, 0] - f[1, 0]))

    def dG_dp(self, name: str, r: np.ndarray) -> np.ndarray | None:
        """d f / d F: -e_x on row 0, +e_x on row N/2 (Eq. 4, exact: f is affine in F); None for the others
        (phi0 acts through pins; P and h also move the coupling's rest lengths: differenced)."""
        if name == "F":
            d = np.zeros((2 * self.N, 3))
            d[0, 0], d[self.N // 2, 0] = -1.0, 1.0
            return d
        return None

    # --- contract: parameters and drawing -------------------------------------------
    UNITS: ClassVar[dict[str, str]] = {**RingChain.UNITS, "K_h": "force/length", "h": "length"}
    FIELD_DOCS: ClassVar[dict[str, str]] = {
        **RingChain.FIELD_DOCS,
        "K_h": "spring constant of the rungs and diagonals between the leaflets (>= 0)",
        "h": "leaflet distance of the reference circle, the rungs' rest length (0 <= h < P/(4K sin^2(pi/N))) [length]",
        "twist": "the twisted bilayer (Eq. 8 on both leaflets, both leaflets clamped, Eq. 7)",
        "pressure_split": "balanced: P_o : P_i = R_o : R_i (an unstressed coupling on the reference circle); "
        "outer: all of P on the outer leaflet",
    }

    def parameter_scale(self, name: str) -> float:
        """F in the force scale, phi0 in rad, P in itself, K' and K_h in K, h in the length scale, a bending
        modulus (kappa) in T R_m^2."""
        return {
            "F": self.force_scale,
            "phi0": 1.0,
            "P": self.P,
            "K_prime": self.K,
            "K": self.K,
            "K_h": self.K,
            "h": self.length_scale,
            "N": float(self.N),
            "kappa": self.bending_scale,
        }[name]

    @property
    def bending_scale(self) -> float:
        """T R_m^2, T = 2 K a the membrane's tension on the reference circle: kappa_eff / (T R_m^2) = (h / 2 R_m)^2."""
        return 2.0 * self.K * self.bond * self.mid_radius**2

    def parameter_range(self, name: str) -> tuple[float, float]:
        if name == "F":
            return 0.0, 4.0 * self.force_scale
        if name == "phi0":
            return -math.pi, math.pi
        if name in ("P", "K_prime", "K_h"):
            return 0.0, 10.0 * max(getattr(self, name), self.K if name != "P" else self.P)
        raise ParameterError(f"no default range for parameter {name!r}")

    def parameter_unit(self, name: str) -> str:
        return self.UNITS.get(name, "1")

    def profile_2d(self, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The outer leaflet's profile: (x_i, y_i), or (+/- r_i, y_i) signed by side when twisted."""
        o = r[: self.N]
        if self.twist:
            return np.hypot(o[:, 0], o[:, 2]) * pressure_sign(self.N), o[:, 1].copy()
        return o[:, 0].copy(), o[:, 1].copy()

    @property
    def profile_xlabel(self) -> str:  # type: ignore[override]
        return "$r_i$ (signed by side)" if self.twist else "$x_i$"

    @property
    def bending_modulus(self) -> float:
        """kappa_eff = K a h^2 / 2 (``kappa_rigid``; the k -> 0 limit of the slip-softened kappa(k))."""
        return self.kappa_eff

    def circle_modes(self, r: np.ndarray, q: np.ndarray) -> np.ndarray:
        """J(q) (len(q), 4, 4) at the two reference circles (``fourier_blocks``; order w_o, u_o, w_i, u_i)."""
        return fourier_blocks(self.neighbours(), self.jacobian_blocks(r), self.N, q)

    def circle_mode_theory(self, q: np.ndarray, kappa: float) -> dict[str, np.ndarray]:
        """Static: the single leaflet's 4 K (sin^2(q phi/2) - sin^2(phi/2)) plus kappa x the flat-ladder shape
        (8 / a^3) sin^4(k/2) / (cos^2(k/2) + mu sin^2(k/2)) x ``ring_factor`` (k = q phi, mu = K d0^2 / (K_h a^2));
        continuum: K a^2 (q^2 - 1) / R^2 + kappa(q/R) a q^2 (q^2 - 1) / (2 R^4) per particle (tension 2 K a, two
        particles per site, kappa(p) slip-softened as ``kappa_effective``); rate: the slowest in-plane rate of
        the same bilayer at h -> 0 (no bending: the leaflets on top of each other, the exact lattice J(q))."""
        from .bending import ring_static_stiffness

        q = np.asarray(q, float)
        N, K, a, R = self.N, self.K, self.bond, self.mid_radius
        k = 2.0 * np.pi * q / N
        s2, c2 = np.sin(k / 2) ** 2, np.cos(k / 2) ** 2
        mu = np.inf if self.K_h <= 0 else K * self.diagonal_rest**2 / (self.K_h * a * a)
        tension = ring_static_stiffness(N, K, q)
        ratio = 0.0 if kappa == 0 else kappa_effective(K, self.K_h, a, self.h, q / R) / max(self.kappa_eff, 1e-300)
        continuum = K * a * a * (q * q - 1) / R**2 + kappa * ratio * a * q * q * (q * q - 1) / (2 * R**4)
        return {
            "static": tension + kappa * 8.0 / a**3 * s2 * s2 / (c2 + mu * s2) * ring_factor(N, q),
            "static_tension": tension,
            "static_continuum": continuum,
            "rate_tension": self._thin_rates(q),
        }

    def _thin_rates(self, q: np.ndarray) -> np.ndarray:
        # h -> 0+, not h = 0: a rung of zero rest length is isotropic (K_h I) and resists the slip, one of
        # rest length h > 0 only along itself (K_h u u^T), whatever h
        thin = self.with_(h=1e-6 * self.mid_radius, F=0.0, K_prime=0.0, twist=False)
        return np.linalg.eigvals(thin.circle_modes(thin.initial_state(), q)).real.max(axis=-1)

    def chains(self, r: np.ndarray) -> list[np.ndarray]:
        """The two leaflets, outer first (each a closed ring of N sites)."""
        return [r[: self.N], r[self.N :]]
