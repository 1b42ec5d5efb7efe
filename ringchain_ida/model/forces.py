"""The force field dr_i/dt of Eqs. (1), (4), (6) and (8), and its analytic Jacobian.

Every function takes the full state r of shape (N, 3) (0-based rows, see
``params``) and is vectorised over particles.  The Jacobian is returned as its
3x3 blocks: a cyclic block-tridiagonal matrix, block (m, m), (m, m+1), (m, m-1).
Which coordinates are free is not this module's business (see ``dofs``).
"""

from __future__ import annotations

import numpy as np

from .params import RingChain

_EPS_RHO = 1e-300


def pressure_sign(N: int) -> np.ndarray:
    """The sign of e_t per particle, Eq. (8).

    The paper: + for i <= N/4 and i >= 3N/4 + 1, - for N/4 + 1 <= i <= 3N/4; with
    m = i - 1 that is + for m < N/4 or m >= 3N/4.  In the z = 0 plane this makes
    e_t = e_z on both halves, so Eq. (8) reduces to Eq. (1) there.
    """
    m = np.arange(N)
    return np.where((4 * m < N) | (4 * m >= 3 * N), 1.0, -1.0)


def _normal_field(model: RingChain, r: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
    """The vector e of the pressure term at particles ``rows`` and de/dr_i (None if constant).

    Planar problems use e = e_z (Eq. 1).  The twist problem uses
    e_t = s_i (-z_i, 0, x_i) / rho_i, rho_i = sqrt(x_i^2 + z_i^2) (Eq. 8); on the axis
    (rho_i = 0) we take its limit in the z = 0 plane, e_z, from either side (s_i = sign
    of x_i there), with zero derivative.
    """
    n = rows.size
    e = np.zeros((n, 3))
    if not model.twist:
        e[:, 2] = 1.0
        return e, None
    s = pressure_sign(r.shape[0])[rows]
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


def _rows(N: int, rows: np.ndarray | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Particles m, their successors m+1 and predecessors m-1 (mod N)."""
    m = np.arange(N) if rows is None else np.asarray(rows)
    return m, (m + 1) % N, (m - 1) % N


def _tangents(r: np.ndarray, m: np.ndarray, mp: np.ndarray, mm: np.ndarray):
    """d_i = r_{i+1} - r_{i-1}, |d_i| and the unit vector u_i = d_i / |d_i| at particles m."""
    d = r[mp] - r[mm]
    nd = np.sqrt(np.einsum("ij,ij->i", d, d))
    return d, nd, d / nd[:, None]


def forces(model: RingChain, r: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
    """dr_i/dt, Eqs. (1), (4), (6), (8), at every particle (or at particles ``rows``).

    K (r_{i+1} - 2 r_i + r_{i-1}) + P u_i x e_i - K'' (x_i, 0, z_i) -/+ F e_x (i = 1, N/2+1).
    r has shape (N, 3); the result (N, 3), or (len(rows), 3).  Clamps and contact holds
    are constraints on the unknowns, not forces.
    """
    N = r.shape[0]
    m, mp, mm = _rows(N, rows)
    rm = r[m]
    f = model.K * (r[mp] - 2.0 * rm + r[mm])
    if model.P:
        _, _, u = _tangents(r, m, mp, mm)
        e, _ = _normal_field(model, r, m)
        # u x e with e = (e_x, 0, e_z), written out (np.cross costs more than the arithmetic)
        P = model.P
        f[:, 0] += P * u[:, 1] * e[:, 2]
        f[:, 1] += P * (u[:, 2] * e[:, 0] - u[:, 0] * e[:, 2])
        f[:, 2] -= P * u[:, 1] * e[:, 0]
    if model.K2:
        f[:, 0] -= model.K2 * rm[:, 0]
        f[:, 2] -= model.K2 * rm[:, 2]
    if model.F:
        f[m == 0, 0] -= model.F
        f[m == N // 2, 0] += model.F
    return f


def _cross_matrix(a: np.ndarray) -> np.ndarray:
    """[a]_x per row: [a]_x b = a x b; a has shape (n, 3), result (n, 3, 3)."""
    c = np.zeros(a.shape[:-1] + (3, 3))
    c[..., 0, 1] = -a[..., 2]
    c[..., 0, 2] = a[..., 1]
    c[..., 1, 0] = a[..., 2]
    c[..., 1, 2] = -a[..., 0]
    c[..., 2, 0] = -a[..., 1]
    c[..., 2, 1] = a[..., 0]
    return c


def jacobian_blocks(model: RingChain, r: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
    """The analytic Jacobian of ``forces`` as blocks B of shape (3, n, 3, 3) (n = len(rows) or N).

    B[0, k] = d f_m / d r_m, B[1, k] = d f_m / d r_{m+1}, B[2, k] = d f_m / d r_{m-1}
    for m = rows[k] (indices mod N).  With u = d/|d| and g = u x e:
    dg/dd = -[e]_x (I - u u^T) / |d| = -([e]_x - (e x u) u^T) / |d|,
    and for the twist dg/dr_m = [u]_x de/dr_m.
    """
    N = r.shape[0]
    m, mp, mm = _rows(N, rows)
    B = np.zeros((3, m.size, 3, 3))
    for b, val in ((0, -2.0 * model.K), (1, model.K), (2, model.K)):
        B[b, :, 0, 0] = B[b, :, 1, 1] = B[b, :, 2, 2] = val
    if model.P:
        _, nd, u = _tangents(r, m, mp, mm)
        e, de = _normal_field(model, r, m)
        ex, ez = e[:, 0], e[:, 2]
        w = np.stack([-ez * u[:, 1], ez * u[:, 0] - ex * u[:, 2], ex * u[:, 1]], axis=1)  # e x u (e_y = 0)
        dg = -w[:, :, None] * u[:, None, :]
        dg[:, 0, 1] -= ez
        dg[:, 1, 0] += ez
        dg[:, 1, 2] -= ex
        dg[:, 2, 1] += ex
        dg *= (-model.P / nd)[:, None, None]
        B[1] += dg
        B[2] -= dg
        if de is not None:
            B[0] += model.P * np.einsum("nij,njk->nik", _cross_matrix(u), de)
    if model.K2:
        B[0, :, 0, 0] -= model.K2
        B[0, :, 2, 2] -= model.K2
    return B


def full_jacobian(model: RingChain, r: np.ndarray):
    """The full (3N x 3N) Jacobian as a scipy CSR matrix (for tests and spectra)."""
    import scipy.sparse as sp

    N = r.shape[0]
    rows, cols = full_pattern(N)
    return sp.csr_matrix((jacobian_blocks(model, r).ravel(), (rows, cols)), shape=(3 * N, 3 * N))


def full_pattern(N: int, rows: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Row and column indices (flat 3m + c) of every entry of ``jacobian_blocks``, in its order."""
    m, mp, mm = _rows(N, rows)
    nbr = np.stack([m, mp, mm])  # (3, n)
    c = np.arange(3)
    rows_ = 3 * m[None, :, None, None] + c[None, None, :, None] + 0 * nbr[:, :, None, None]
    cols = 3 * nbr[:, :, None, None] + c[None, None, None, :] + 0 * m[None, :, None, None]
    rows_, cols = np.broadcast_arrays(rows_, cols)
    return rows_.ravel().copy(), cols.ravel().copy()
