"""Compiled kernels (numba, cached per machine) of the single chain's force field and Jacobian blocks (and,
at the end, the twist's contact gaps and clamp values of Eq. 7).

One loop over the requested particles m does, for Eqs. (1), (4), (6) and (8),

    f_m = K (r_{m+1} - 2 r_m + r_{m-1}) + P u_m x e_m - K'' (x_m, 0, z_m) -/+ F e_x [m = 0, N/2],

with u_m = d_m / |d_m|, d_m = r_{m+1} - r_{m-1}, and e_m = e_z (planar) or
e_t = s_m (-z_m, 0, x_m) / rho_m (twist; e_z on the axis, rho_m = 0), and the blocks
B[0] = d f_m / d r_m, B[1] = d f_m / d r_{m+1}, B[2] = d f_m / d r_{m-1}:

    dg/dd = -[e]_x (I - u u^T) / |d| = -([e]_x - (e x u) u^T) / |d|,   g = u x e,
    B[1] += P dg/dd,  B[2] -= P dg/dd,  and (twist) B[0] += P [u]_x de/dr_m.

They replace some thirty numpy temporaries per call with one pass (the per-call overhead of
numpy dominates at N = 1000, its memory traffic at N = 10^6).  ``cache=True``: compiled once
per machine, loaded from ``__pycache__`` afterwards.  The operations are written in the order
numpy used, so the results agree with the former array code to rounding.
"""

from __future__ import annotations

import numpy as np
from numba import njit

EPS_RHO = 1e-300


@njit(cache=True, fastmath=False)
def _normal(r: np.ndarray, m: int, twist: bool, s: float) -> tuple[float, float, float, float]:
    """e_x, e_z and rho of the pressure direction at particle m (e_y = 0); rho < 0 means constant e."""
    if not twist:
        return 0.0, 1.0, -1.0, 0.0
    x, z = r[m, 0], r[m, 2]
    rho2 = x * x + z * z
    if rho2 <= EPS_RHO:
        return 0.0, 1.0, -1.0, 0.0
    rho = np.sqrt(rho2)
    return -s * z / rho, s * x / rho, rho, rho2


@njit(cache=True, fastmath=False)
def chain_forces(
    r: np.ndarray, rows: np.ndarray, K: float, P: float, K2: float, F: float, twist: bool, sign: np.ndarray
) -> np.ndarray:
    """dr/dt at particles ``rows`` of the full state r (N, 3); ``sign`` = s_i of Eq. (8) (twist only)."""
    f = np.empty((rows.shape[0], 3))
    _chain_forces(r, rows, K, P, K2, F, twist, sign, f)
    return f


@njit(cache=True, fastmath=False)
def chain_free_motion_into(
    y: np.ndarray,
    at: np.ndarray,
    index: np.ndarray,
    gsign: np.ndarray,
    fixed: np.ndarray,
    buf: np.ndarray,
    rows: np.ndarray,
    K: float,
    P: float,
    K2: float,
    F: float,
    twist: bool,
    sign: np.ndarray,
    local: np.ndarray,
    out: np.ndarray,
) -> None:
    """S f(A y + b) in one pass: r gathered on the stencil ``at`` into ``buf`` (N, 3) (``gather_into``),
    the forces at ``rows`` (``chain_forces``), out[j] = f.flat[local[j]] (``DofMap.reduce_forces``)."""
    gather_into(buf.reshape(-1), at, index, gsign, y, fixed)
    f = np.empty((rows.shape[0], 3))
    _chain_forces(buf, rows, K, P, K2, F, twist, sign, f)
    flat = f.reshape(-1)
    for j in range(local.shape[0]):
        out[j] = flat[local[j]]


@njit(cache=True, fastmath=False)
def _chain_forces(
    r: np.ndarray,
    rows: np.ndarray,
    K: float,
    P: float,
    K2: float,
    F: float,
    twist: bool,
    sign: np.ndarray,
    f: np.ndarray,
) -> None:
    """The body of ``chain_forces``, into f (len(rows), 3)."""
    N = r.shape[0]
    n = rows.shape[0]
    half = N // 2
    for k in range(n):
        m = rows[k]
        mp = m + 1 if m + 1 < N else 0
        mm = m - 1 if m > 0 else N - 1
        for c in range(3):
            f[k, c] = K * (r[mp, c] - 2.0 * r[m, c] + r[mm, c])
        if P != 0.0:
            d0 = r[mp, 0] - r[mm, 0]
            d1 = r[mp, 1] - r[mm, 1]
            d2 = r[mp, 2] - r[mm, 2]
            nd = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
            u0, u1, u2 = d0 / nd, d1 / nd, d2 / nd
            ex, ez, _, _ = _normal(r, m, twist, sign[m] if twist else 1.0)
            f[k, 0] += P * u1 * ez
            f[k, 1] += P * (u2 * ex - u0 * ez)
            f[k, 2] -= P * u1 * ex
        if K2 != 0.0:
            f[k, 0] -= K2 * r[m, 0]
            f[k, 2] -= K2 * r[m, 2]
        if F != 0.0:
            if m == 0:
                f[k, 0] -= F
            elif m == half:
                f[k, 0] += F


@njit(cache=True, fastmath=False)
def _chain_jacobian(
    r: np.ndarray,
    rows: np.ndarray,
    K: float,
    P: float,
    K2: float,
    twist: bool,
    sign: np.ndarray,
    B: np.ndarray,
    ptr: np.ndarray,
    loc: np.ndarray,
    w: np.ndarray,
    target: np.ndarray,
    out: np.ndarray,
) -> None:
    """The three blocks of each particle rows[k] (module docstring), then either stored as B[:, k]
    (B of shape (3, n, 3, 3)) or, if B is empty, scattered: out[target[e]] += w[e] * block entry
    loc[e] (= s * 9 + 3 i + j) for e in ptr[k]:ptr[k + 1], out zeroed first.

    One body for both (the physics once; in one function, as a call per particle would cost more
    than the particle).  Each entry accumulates from zero in the order of the former array code."""
    N = r.shape[0]
    to_blocks = B.size > 0
    if not to_blocks:
        out[:] = 0.0
    blk = np.empty((3, 3, 3))
    flat = blk.reshape(-1)
    for k in range(rows.shape[0]):
        m = rows[k]
        # Slot 0 (d f_m / d r_m) in scalars, slots 1 and 2 (m + 1, m - 1) stored once each: every entry
        # is the value the former accumulation from zero gave (0.0 + x where it added x to a zero).
        b00 = b11 = b22 = -2.0 * K
        b01 = b02 = b10 = b12 = b20 = b21 = 0.0
        if P == 0.0:
            for i in range(3):
                for j in range(3):
                    blk[1, i, j] = blk[2, i, j] = K if i == j else 0.0
        else:
            mp = m + 1 if m + 1 < N else 0
            mm = m - 1 if m > 0 else N - 1
            d0 = r[mp, 0] - r[mm, 0]
            d1 = r[mp, 1] - r[mm, 1]
            d2 = r[mp, 2] - r[mm, 2]
            nd = np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
            u0, u1, u2 = d0 / nd, d1 / nd, d2 / nd
            s = sign[m] if twist else 1.0
            ex, ez, rho, rho2 = _normal(r, m, twist, s)
            w0, w1, w2 = -ez * u1, ez * u0 - ex * u2, ex * u1  # e x u (e_y = 0)
            a = -P / nd
            # P dg/dd = -P (e x u) u^T / |d| - P [e]_x / |d|, [e]_x = ((0, -ez, 0), (ez, 0, -ex), (0, ex, 0))
            g00, g01, g02 = (-w0 * u0) * a, (-w0 * u1 - ez) * a, (-w0 * u2) * a
            g10, g11, g12 = (-w1 * u0 + ez) * a, (-w1 * u1) * a, (-w1 * u2 - ex) * a
            g20, g21, g22 = (-w2 * u0) * a, (-w2 * u1 + ex) * a, (-w2 * u2) * a
            blk[1, 0, 0], blk[1, 0, 1], blk[1, 0, 2] = K + g00, 0.0 + g01, 0.0 + g02
            blk[1, 1, 0], blk[1, 1, 1], blk[1, 1, 2] = 0.0 + g10, K + g11, 0.0 + g12
            blk[1, 2, 0], blk[1, 2, 1], blk[1, 2, 2] = 0.0 + g20, 0.0 + g21, K + g22
            blk[2, 0, 0], blk[2, 0, 1], blk[2, 0, 2] = K - g00, 0.0 - g01, 0.0 - g02
            blk[2, 1, 0], blk[2, 1, 1], blk[2, 1, 2] = 0.0 - g10, K - g11, 0.0 - g12
            blk[2, 2, 0], blk[2, 2, 1], blk[2, 2, 2] = 0.0 - g20, 0.0 - g21, K - g22
            if twist and rho > 0.0:
                x, z = r[m, 0], r[m, 2]
                r3 = rho**3
                # de/dr_m (columns x and z only): de[0,0], de[2,0], de[0,2], de[2,2]
                de00, de20 = s * z * x / r3, s * z * z / r3
                de02, de22 = -s * x * x / r3, -s * x * z / r3
                # [u]_x rows: (0, -u2, u1), (u2, 0, -u0), (-u1, u0, 0); ([u]_x de)[i, k] for k = 0, 2
                b00 += P * (u1 * de20)
                b02 += P * (u1 * de22)
                b10 += P * (u2 * de00 + -u0 * de20)
                b12 += P * (u2 * de02 + -u0 * de22)
                b20 += P * (-u1 * de00)
                b22 += P * (-u1 * de02)
        if K2 != 0.0:
            b00 -= K2
            b22 -= K2
        blk[0, 0, 0], blk[0, 0, 1], blk[0, 0, 2] = b00, b01, b02
        blk[0, 1, 0], blk[0, 1, 1], blk[0, 1, 2] = b10, b11, b12
        blk[0, 2, 0], blk[0, 2, 1], blk[0, 2, 2] = b20, b21, b22
        if to_blocks:
            for s_ in range(3):
                for i in range(3):
                    for j in range(3):
                        B[s_, k, i, j] = blk[s_, i, j]
        else:
            for e in range(ptr[k], ptr[k + 1]):
                out[target[e]] += w[e] * flat[loc[e]]


@njit(cache=True, fastmath=False)
def chain_blocks(
    r: np.ndarray, rows: np.ndarray, K: float, P: float, K2: float, twist: bool, sign: np.ndarray
) -> np.ndarray:
    """The Jacobian blocks B (3, n, 3, 3) of ``chain_forces`` (module docstring)."""
    B = np.empty((3, rows.shape[0], 3, 3))
    none_i = np.zeros(0, np.intp)
    none_f = np.zeros(0)
    _chain_jacobian(r, rows, K, P, K2, twist, sign, B, none_i, none_i, none_f, none_i, none_f)
    return B


@njit(cache=True, fastmath=False)
def chain_jacobian_into(
    r: np.ndarray,
    rows: np.ndarray,
    K: float,
    P: float,
    K2: float,
    twist: bool,
    sign: np.ndarray,
    ptr: np.ndarray,
    loc: np.ndarray,
    w: np.ndarray,
    target: np.ndarray,
    out: np.ndarray,
) -> None:
    """``chain_blocks`` scattered straight into S J A's storage, particle by particle (``_chain_jacobian``):
    entry e of particle k (e in ptr[k]:ptr[k + 1]) adds w[e] * its block entry loc[e] to out[target[e]]."""
    _chain_jacobian(r, rows, K, P, K2, twist, sign, np.zeros((0, 0, 0, 0)), ptr, loc, w, target, out)


@njit(cache=True, fastmath=False)
def gather_full(index: np.ndarray, sign: np.ndarray, y: np.ndarray, fixed: np.ndarray, out: np.ndarray) -> None:
    """r = A y + b for A with one entry sign[k] in column index[k] per row (index[k] < 0: none, and then
    r = b there: ``fixed`` lists b at those rows in order; b is 0 elsewhere).  0.0 + s y as b + s y was
    (the same bits, also for -0.0).  Into out (index.size,)."""
    t = 0
    for k in range(index.shape[0]):
        j = index[k]
        if j >= 0:
            out[k] = 0.0 + sign[k] * y[j]
        else:
            out[k] = fixed[t]
            t += 1


@njit(cache=True, fastmath=False)
def gather_into(
    out: np.ndarray,
    at: np.ndarray,
    index: np.ndarray,
    sign: np.ndarray,
    y: np.ndarray,
    fixed: np.ndarray,
) -> None:
    """``gather_full`` on the rows ``at`` only, in place: out[at[k]] = 0.0 + sign[k] y[index[k]], or the
    next entry of ``fixed`` where index[k] < 0."""
    t = 0
    for k in range(at.shape[0]):
        j = index[k]
        if j >= 0:
            out[at[k]] = 0.0 + sign[k] * y[j]
        else:
            out[at[k]] = fixed[t]
            t += 1


@njit(cache=True, fastmath=False)
def scatter_blocks(blocks: np.ndarray, src: np.ndarray, w: np.ndarray, target: np.ndarray, out: np.ndarray) -> None:
    """out = 0, then out[target[e]] += w[e] * blocks.flat[src[e]]: S J A's entries summed into their
    storage positions (CSC data: target = the CSC slot; or a band matrix's column-major storage)."""
    flat = blocks.reshape(-1)
    out[:] = 0.0
    for e in range(src.shape[0]):
        out[target[e]] += w[e] * flat[src[e]]


@njit(cache=True, fastmath=False)
def block_entries(
    nbr: np.ndarray,
    particles: np.ndarray,
    row_inv: np.ndarray,
    col_of: np.ndarray,
    sign_of: np.ndarray,
    row_w: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The entries of ``jacobian_blocks`` (S, n, 3, 3) at ``particles`` that S J A keeps, particle by
    particle (then slot, row, column): flat index, unknown row k, unknown column l, weight
    sign_of[col] * row_w[row], the index s * 9 + 3 i + j in the particle's own blocks, and the
    particles' first entries ``ptr`` (n + 1)."""
    S = nbr.shape[0]
    n = particles.shape[0]
    cnt = 0  # first pass: how many
    for p in range(n):
        for s in range(S):
            m, q = particles[p], nbr[s, particles[p]]
            for i in range(3):
                if row_inv[3 * m + i] >= 0:
                    for j in range(3):
                        if col_of[3 * q + j] >= 0:
                            cnt += 1
    src = np.empty(cnt, np.intp)
    kk = np.empty(cnt, np.intp)
    ll = np.empty(cnt, np.intp)
    ww = np.empty(cnt)
    loc = np.empty(cnt, np.intp)
    ptr = np.zeros(n + 1, np.intp)
    cnt = 0
    for p in range(n):
        m = particles[p]
        for s in range(S):
            q = nbr[s, m]
            for i in range(3):
                k = row_inv[3 * m + i]
                if k < 0:
                    continue
                for j in range(3):
                    l = col_of[3 * q + j]
                    if l < 0:
                        continue
                    src[cnt] = ((s * n + p) * 3 + i) * 3 + j
                    loc[cnt] = (s * 3 + i) * 3 + j
                    kk[cnt] = k
                    ll[cnt] = l
                    ww[cnt] = sign_of[3 * q + j] * row_w[3 * m + i]
                    cnt += 1
        ptr[p + 1] = cnt
    return src, kk, ll, ww, loc, ptr


@njit(cache=True, fastmath=False)
def csc_slots(k: np.ndarray, l: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Entries (k[e], l[e]) of an n x n matrix, duplicates summed: the position (slot) of each in CSC
    order (columns, then rows, ascending), with the pattern's indptr and row indices.  O(entries + n):
    a counting sort by column, then an insertion sort of each (short) column."""
    ne = k.shape[0]
    start = np.zeros(n + 1, np.intp)
    for e in range(ne):
        start[l[e] + 1] += 1
    for c in range(n):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    order = np.empty(ne, np.intp)
    for e in range(ne):
        order[fill[l[e]]] = e
        fill[l[e]] += 1
    slot = np.empty(ne, np.intp)
    indices = np.empty(ne, np.int32)
    indptr = np.zeros(n + 1, np.int32)
    ns = 0
    for c in range(n):
        a, b = start[c], start[c + 1]
        for x in range(a + 1, b):  # sort the column's entries by row (stable)
            e = order[x]
            y = x - 1
            while y >= a and k[order[y]] > k[e]:
                order[y + 1] = order[y]
                y -= 1
            order[y + 1] = e
        for x in range(a, b):
            e = order[x]
            if x == a or k[e] != k[order[x - 1]]:
                indices[ns] = k[e]
                ns += 1
            slot[e] = ns - 1
        indptr[c + 1] = ns
    return slot, indptr, indices[:ns].copy()


@njit(cache=True, fastmath=False)
def place_images(
    img: np.ndarray,
    sgn: np.ndarray,
    reps: np.ndarray,
    col_index: np.ndarray,
    pinned: np.ndarray,
    col_of: np.ndarray,
    sign_of: np.ndarray,
    b_src: np.ndarray,
    b_sign: np.ndarray,
) -> None:
    """One group element (image sites ``img``, coordinate signs ``sgn``) on the representatives' maps: at
    the flat coordinate 3 img[reps[q]] + c, the unknown col_index[q, c] with its sign (0 if fixed), and
    for a pinned coordinate the source 3 q + c of its value in b with the sign (-1, 0 otherwise)."""
    for q in range(reps.shape[0]):
        base = 3 * img[reps[q]]
        for c in range(3):
            k = base + c
            col = col_index[q, c]
            col_of[k] = col
            sign_of[k] = sgn[c] if col >= 0 else 0.0
            if pinned[q, c]:
                b_src[k] = 3 * q + c
                b_sign[k] = sgn[c]
            else:
                b_src[k] = -1
                b_sign[k] = 0.0


# --- the twist's contact gaps (``twist.AxisGeometry``) ---------------------------------------------
_PI = np.pi
_TWO_PI = 2.0 * np.pi


@njit(cache=True, fastmath=False)
def axis_gaps(
    r: np.ndarray,
    sites: np.ndarray,
    sigma: np.ndarray,
    bonds: np.ndarray,
    dth: np.ndarray,
    N: int,
    tiny: float,
    turns: np.ndarray,
    out: np.ndarray,
    commit: bool,
) -> bool:
    """The twist's contact gaps in one pass (``twist.AxisGeometry``): out[k] = sigma_k x_k at the sites, then
    pi - |t_j| per bond (a, a + 1 mod N), t_j = dth_j + wrap(d_j - dth_j) the turn followed continuously,
    d_j = wrap(theta_{a+1} - theta_a), theta = atan2(z, x) the azimuth about y, wrap into [-pi, pi).
    With ``commit`` (an accepted state) the memory is carried instead, in place: dth_j = t_j and
    sigma_k = sign(x_k) where |x_k| > tiny.  False, with dth and sigma untouched, as soon as a bond end lies on
    the axis (x^2 + z^2 <= tiny^2), whose azimuth is its force's direction: the caller then gives d as
    ``turns`` (else an empty array)."""
    ns = sites.shape[0]
    tiny2 = tiny * tiny
    given = turns.shape[0] == bonds.shape[0] and bonds.shape[0] > 0
    for j in range(bonds.shape[0]):
        if given:
            out[ns + j] = turns[j]
            continue
        a = bonds[j]
        b = a + 1 if a + 1 < N else 0
        xa, za, xb, zb = r[a, 0], r[a, 2], r[b, 0], r[b, 2]
        if xa * xa + za * za <= tiny2 or xb * xb + zb * zb <= tiny2:
            return False
        out[ns + j] = (np.arctan2(zb, xb) - np.arctan2(za, xa) + _PI) % _TWO_PI - _PI
    for j in range(bonds.shape[0]):
        t = dth[j] + ((out[ns + j] - dth[j] + _PI) % _TWO_PI - _PI)
        if commit:
            dth[j] = t
        else:
            out[ns + j] = _PI - abs(t)
    for k in range(ns):
        x = r[sites[k], 0]
        if commit:
            if abs(x) > tiny:
                sigma[k] = 1.0 if x > 0.0 else -1.0
        else:
            out[k] = sigma[k] * x
    return True


@njit(cache=True, fastmath=False)
def clamp_into(
    out: np.ndarray, sites: np.ndarray, x0: np.ndarray, y0: np.ndarray, sx0: np.ndarray, c: float, s: float
) -> None:
    """Eq. (7) at the clamped sites (``geometry.clamp_into``): out[m] = (x0 c, y0, (+/- x0) s), c = cos(phi0),
    s = sin(phi0); the products as numpy formed them (x0 * cos, then (sign x0) * sin)."""
    for k in range(sites.shape[0]):
        m = sites[k]
        out[m, 0] = x0[k] * c
        out[m, 1] = y0[k]
        out[m, 2] = sx0[k] * s
