"""Linear stability of a steady state: the leading eigenvalues of S J A (sparse shift-invert).

Stable means no eigenvalue, after the exact zero modes are removed, has a
detectably positive real part (> 1e-9 rate_scale).  The pressure term is not
momentum-conserving, so in the full space a translation can come with a Jordan
partner (a shape change that drives a drift): a second, defective zero eigenvalue,
which is counted as ``marginal``, not unstable.  Zero modes are detected, not assumed: a rigid translation
or rotation of the state that the constraints allow and that J maps to (nearly)
zero.  The rates are in units of 1/time; ``rate_scale`` = 4 K sin^2(pi/N) is the
slowest relaxation rate of the free circle (its breathing mode).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse.linalg as spla

from ..model.problem import Problem


@dataclass
class Stability:
    """Leading eigenvalues (largest real part first) with the zero modes removed."""

    eigenvalues: np.ndarray
    zero_modes: list[str]
    rate_scale: float
    start: np.ndarray | None = None  # a Krylov start vector for the next, nearby state
    sector: tuple[int, int] | None = None  # the symmetry sector of the leading eigenvalue (full space)

    @property
    def leading(self) -> complex:
        return complex(self.eigenvalues[0]) if self.eigenvalues.size else complex("nan")

    @property
    def stable(self) -> bool:
        """No eigenvalue with a detectably positive real part (|Re| <= 1e-9 rate_scale is neutral)."""
        return bool(self.eigenvalues.size) and self.leading.real <= 1e-9 * self.rate_scale

    @property
    def marginal(self) -> int:
        """Eigenvalues left within 1e-9 rate_scale of zero (e.g. the Jordan partner of a drift mode)."""
        return int(np.sum(np.abs(self.eigenvalues) <= 1e-9 * self.rate_scale))

    def summary(self) -> dict:
        out = {"stable": self.stable, "leading_eigenvalue": self.leading.real,
               "leading_imag": self.leading.imag, "zero_modes": self.zero_modes,
               "marginal": self.marginal}
        if self.sector is not None:
            out["leading_sector"] = list(self.sector)
        return out


def rigid_modes(problem: Problem, r: np.ndarray) -> dict[str, np.ndarray]:
    """Rigid motions of r that the unknowns can represent exactly, as vectors in y."""
    N = problem.model.N
    cand = {}
    for c, name in enumerate("xyz"):
        t = np.zeros((N, 3))
        t[:, c] = 1.0
        cand[f"translation_{name}"] = t
    x, y, z = r[:, 0], r[:, 1], r[:, 2]
    zero = np.zeros(N)
    cand["rotation_z"] = np.stack([-y, x, zero], axis=1)
    cand["rotation_y"] = np.stack([z, zero, -x], axis=1)
    cand["rotation_x"] = np.stack([zero, -z, y], axis=1)
    out = {}
    A = problem.dofs.A
    for name, v in cand.items():
        vy = problem.free(v)
        full = (A @ vy).reshape(N, 3)
        if np.linalg.norm(vy) > 0 and np.allclose(full, v, atol=1e-12 * (1 + np.abs(v).max())):
            out[name] = vy
    return out


LEADING_K = 6  # eigenvalues sought near 0: with fewer, a positive one farther from the shift than
#               two negative ones can be missed (seen with k = 2 on the twist branch near X -> 0)


def stability(problem: Problem, r: np.ndarray, k: int = LEADING_K, v0: np.ndarray | None = None) -> Stability:
    """The k leading eigenvalues of the Jacobian at the steady state r, zero modes removed.

    ``v0``: the ``start`` of a nearby state's result (same unknowns) speeds up ARPACK
    (about 3x along a sweep); it does not change what is computed.
    """
    model = problem.model
    J = problem.jac_matrix_at(r).tocsc()
    n = J.shape[0]
    scale = 4.0 * model.K * math.sin(math.pi / model.N) ** 2
    jnorm = float(abs(J).sum(axis=0).max())
    zero = [name for name, v in rigid_modes(problem, r).items()
            if np.linalg.norm(J @ v) <= 1e-9 * jnorm * np.linalg.norm(v)]
    kk = min(k + len(zero), n - 2)
    start = None
    if n <= 400:
        vals = np.linalg.eigvals(J.toarray())
    else:
        sigma = 0.0137 * scale  # off every exact eigenvalue, near the slow end
        if v0 is not None and v0.shape != (n,):
            v0 = None
        vals, vecs = spla.eigs(J, k=kk, sigma=sigma, which="LM", tol=1e-10, maxiter=5000, v0=v0)
        start = np.real(vecs @ np.ones(vecs.shape[1]))  # a mix of the leading modes
    vals = np.asarray(vals, complex)
    # Remove as many eigenvalues nearest 0 as there are exact zero modes.
    if zero:
        order = np.argsort(np.abs(vals))
        vals = np.delete(vals, order[: len(zero)])
    vals = vals[np.argsort(-vals.real)][:k]
    return Stability(vals, zero, scale, start)


SECTORS = {"quarter": [(1, 1), (-1, 1), (1, -1), (-1, -1)], "half": [(1, 1), (-1, 1)], "none": [(1, 1)]}


def full_space_stability(problem: Problem, r: np.ndarray, k: int = LEADING_K,
                         symmetric: Stability | None = None) -> Stability:
    """Stability in the full space of a mirror-symmetric state r, sector by sector.

    At a state invariant under S1 and S2 the full-space Jacobian is block diagonal in the
    four sectors (chi1, chi2) of perturbations even or odd under each mirror, each block the
    size of the quarter problem.  The leading eigenvalue over the sectors is the full-space
    one, and its sector says which symmetry an instability breaks: (-1, -1) is odd under
    both mirrors, like a rigid rotation about z; (1, -1) like a translation along x.
    ``symmetric``: the (1, 1) result if already computed.
    """
    c = problem.constraints
    vals, zero = [], []
    best: tuple[float, tuple[int, int]] | None = None
    for sec in SECTORS[c.symmetry]:
        if sec == (1, 1) and symmetric is not None and c.sector == (1, 1):
            st = symmetric
        else:
            st = stability(Problem(problem.model, c.with_(sector=sec)), r, k)
        vals.append(st.eigenvalues)
        zero += [f"{z} {sec}" for z in st.zero_modes] if sec != (1, 1) else st.zero_modes
        if st.eigenvalues.size and (best is None or st.leading.real > best[0]):
            best = (st.leading.real, sec)
    allv = np.concatenate(vals) if vals else np.zeros(0, complex)
    allv = allv[np.argsort(-allv.real)][:k]
    scale = 4.0 * problem.model.K * math.sin(math.pi / problem.model.N) ** 2
    return Stability(allv, zero, scale, None, best[1] if best else None)
