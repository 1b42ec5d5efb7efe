"""The shape modes of a rotationally symmetric state: the Jacobian split by angular mode number.

A model whose sites are C rings of N (site c N + m at theta_m = 2 pi m / N: the single chain, C = 1;
the bilayer's two leaflets, C = 2) has, at a rotationally symmetric state and in the local frames
(e_r, e_theta, e_z), a Jacobian that depends on m' - m only.  ``fourier_blocks`` splits it into
blocks J(q) by mode number q; ``static_mode_stiffness`` is the force per particle that holds the mean
radial mode of the C rings with everything else relaxed (the quasi-static stiffness of mode q).
"""

from __future__ import annotations

import numpy as np


def fourier_blocks(nbr: np.ndarray, B: np.ndarray, N: int, q: np.ndarray, comps: tuple[int, ...] = (0, 1)):
    """The Jacobian at a rotationally symmetric state split by angular mode number: (len(q), C n, C n) complex.

    Sites c N + m (C chains) sit at theta_m = 2 pi m / N; in the local frames (e_r, e_theta, e_z) the blocks
    depend on m' - m only, so J acts on v e^{i q m} as J(q) = sum_k Q_0^T J_{c 0, c' k} Q_k e^{i q k 2 pi/N}
    (components ``comps``: (0, 1) in-plane, (2,) out-of-plane).  The eigenvalues of J(q) over q = 0..N-1
    are the full spectrum.  ``nbr``, ``B``: a model's stencil and its blocks at all sites.
    """
    q = np.atleast_1d(np.asarray(q, float))
    C = nbr.shape[1] // N
    th = 2.0 * np.pi * np.arange(N) / N
    Q = np.zeros((N, 3, 3))
    Q[:, 0, 0], Q[:, 1, 0], Q[:, 0, 1], Q[:, 1, 1], Q[:, 2, 2] = np.cos(th), np.sin(th), -np.sin(th), np.cos(th), 1.0
    cs = list(comps)
    nc = len(cs)
    out = np.zeros((q.size, C * nc, C * nc), complex)
    for c in range(C):
        c2, k = np.divmod(nbr[:, c * N], N)
        local = np.einsum("ij,sjk,skl->sil", Q[0].T, B[:, c * N], Q[k])[:, cs][:, :, cs]  # (S, nc, nc)
        phase = np.exp(1j * np.outer(q, k) * 2.0 * np.pi / N)  # (nq, S)
        for s in range(nbr.shape[0]):
            out[:, c * nc : (c + 1) * nc, c2[s] * nc : (c2[s] + 1) * nc] += phase[:, s, None, None] * local[s]
    return out


def static_mode_stiffness(Jq: np.ndarray) -> np.ndarray:
    """Force per particle and per displacement that holds the mean radial mode W = (1/C) sum_c w_c.

    ``Jq`` (..., 2C, 2C) in-plane blocks (order w_0, u_0, w_1, u_1, ...).  Everything else (the
    tangential displacements, the differences of the w_c) relaxes: with the functional l = (1/C) on
    every w_c, the holding force conjugate to W is 1 / (l J^-1 l^T), divided by C particles per site:
    -1 / (C l J(q)^-1 l^T).  For C = 1 it is the Schur complement -(J_ww - J_wu J_uw / J_uu); for the
    bilayer it equals ``bilayer.static_radial_stiffness``.
    """
    C = Jq.shape[-1] // 2
    ell = np.zeros(2 * C)
    ell[0::2] = 1.0 / C
    x = np.linalg.solve(Jq, np.broadcast_to(ell, Jq.shape[:-1]).astype(Jq.dtype)[..., None])[..., 0]
    return (-1.0 / (C * np.einsum("i,...i->...", ell, x))).real
