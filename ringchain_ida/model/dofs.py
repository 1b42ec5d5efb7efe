"""The free unknowns: which coordinates of r (n_sites x 3) a solver moves, and in what order.

Every variant of the paper is the same force field with some coordinates not free:
the frozen z of the planar problems, the clamped end regions (Eq. 7), the contact
hold of the forced pair, the fixed-X condition (Figs. 3, 6b), and the mirror
symmetry.  A ``DofMap`` is the affine map r = A y + b from the free vector y to the
full state, plus the selection S of the force rows that are y's own equations, so

    dy/dt = S f(A y + b),      dJ_y = S J A.

Everything model-specific comes from the model (``model.base``): its stencil
(``neighbours``), its symmetry group, the band ordering of its sites, and its pins.
For the ring chain the symmetries (``symmetry=``) are:
  "quarter"  the default.  States invariant under S1: i -> N+2-i with
             (x, y, z) -> (x, -y, -z) (the mirror through the forced pair) and
             S2: i -> N/2+2-i with (x, y, z) -> (-x, y, -z).  The unknowns are the
             particles i = 1..N/4+1; y_1 = z_1 = 0 and x_{N/4+1} = z_{N/4+1} = 0 follow.
             This removes every zero mode (translations, rotation) and the
             rigid-rotation instability of the constricted states (K'' = 0).
  "half"     only S1 (i = 1..N/2+1): rotation and y-translation removed; the
             x-translation remains a zero mode when K'' = 0.
  "none"     the full space (interleaved order 1, N, 2, N-1, ...).  Zero modes stay:
             fine for time relaxation and spectra, singular for Newton.
In every case the unknowns are ordered by the band position of their site, so the
Jacobian S J A is banded (bandwidths from ``bandwidths``).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from . import kernels
from .base import Model
from .chain import SYMMETRIES, interleaved_position  # noqa: F401  (re-exported)

_STRUCTURES: dict[tuple, dict] = {}
_MAX_CACHED = 32


def full_pattern(nbr: np.ndarray, rows: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Row and column indices (flat 3m + c) of every entry of ``jacobian_blocks``, in its order.

    ``nbr`` is the model's stencil table (S, n_sites); ``rows`` the sites whose blocks are given.
    """
    m = np.arange(nbr.shape[1]) if rows is None else np.asarray(rows)
    cols_site = nbr[:, m]  # (S, n)
    S, n = cols_site.shape
    c = np.arange(3)
    rows_ = np.empty((S, n, 3, 3), np.int64)
    rows_[...] = (3 * m[:, None] + c[None, :])[None, :, :, None]
    cols = np.empty((S, n, 3, 3), np.int64)
    cols[...] = (3 * cols_site[:, :, None] + c[None, None, :])[:, :, None, :]
    return rows_.reshape(-1), cols.reshape(-1)


def _structure(
    model: Model,
    symmetry: str,
    pin_mask: np.ndarray,
    sector: tuple[int, int] = (1, 1),
    shares: tuple[tuple[int, int, int], ...] = (),
) -> dict:
    """Everything of a DofMap that depends on which coordinates are free, not on pin values.

    ``sector`` (chi1, chi2): the characters of S1 and S2.  (1, 1) is the symmetric subspace;
    the others are the perturbations odd under S1 and/or S2, with which the full-space
    Jacobian at a symmetric state splits into four quarter-size blocks (for spectra only).
    ``shares``: (q, c, p) makes coordinate c of site q follow the unknown of site p (a glued
    pair); that unknown moves with the mean of the two forces.  q and p must be
    representatives mapped to themselves by the group.
    """
    N = model.n_sites
    reps, group = model.symmetry_group(symmetry)
    group = [(img, sgn * float(sector[0] ** a * sector[1] ** b)) for img, sgn, (a, b) in group]
    # A representative coordinate is fixed at 0 if a symmetry maps its particle
    # to itself with a sign flip on that coordinate.
    forced_zero = np.zeros((reps.size, 3), bool)
    for img, sgn in group[1:]:
        self_map = img[reps] == reps
        forced_zero |= self_map[:, None] & (sgn[None, :] < 0)
    rep_of = np.full(N, -1)
    rep_of[reps] = np.arange(reps.size)
    share_mask = np.zeros((reps.size, 3), bool)
    for q, c, p in shares:
        if rep_of[q] < 0 or rep_of[p] < 0 or any(img[q] != q or img[p] != p for img, _ in group):
            raise ValueError(f"a shared coordinate needs self-mapped representatives, got sites {q}, {p}")
        share_mask[rep_of[q], c] = True
    fixed = pin_mask[reps] | forced_zero | share_mask
    free_rc = np.argwhere(~fixed)  # (n, 2): rep index, component
    pos = (model.band_position() if not shares else _glued_position(model, shares))[reps[free_rc[:, 0]]]
    free_rc = free_rc[np.lexsort((free_rc[:, 1], pos))]
    n = free_rc.shape[0]
    col_index = np.full((reps.size, 3), -1)
    col_index[free_rc[:, 0], free_rc[:, 1]] = np.arange(n)
    col_of = np.full(3 * N, -1)
    sign_of = np.zeros(3 * N)
    b_src = np.full(3 * N, -1)  # flat (rep, c) index whose pin value fills b, -1: none
    b_sign = np.zeros(3 * N)
    pinned = fixed & ~forced_zero & ~share_mask
    for img, sgn in group:  # in the group's order: a later element overwrites an earlier one
        kernels.place_images(
            np.asarray(img, np.intp), np.asarray(sgn, float), reps, col_index, pinned, col_of, sign_of, b_src, b_sign
        )
    for q, c, p in shares:
        col_of[3 * q + c], sign_of[3 * q + c] = col_index[rep_of[p], c], 1.0
    keep = col_of >= 0
    rows = 3 * reps[free_rc[:, 0]] + free_rc[:, 1]
    share_rows = np.array([3 * q + c for q, c, _ in shares], int)
    share_k = np.array([col_index[rep_of[p], c] for _, c, p in shares], int)
    owner = np.zeros(N, bool)
    owner[rows // 3] = True
    owner[share_rows // 3] = True
    particles = np.flatnonzero(owner)  # sorted
    local = np.searchsorted(particles, rows // 3) * 3 + rows % 3
    share_local = np.searchsorted(particles, share_rows // 3) * 3 + share_rows % 3
    # The sparse map from the Jacobian blocks of the active particles to S J A (CSC order).
    row_inv = np.full(3 * N, -1, np.intp)
    row_inv[rows] = np.arange(n)
    row_w = np.ones(3 * N)
    if shares:  # a shared unknown's equation is the mean of its two rows
        row_inv[share_rows] = share_k
        row_w[share_rows] = row_w[rows[share_k]] = 0.5
    nbr = np.ascontiguousarray(model.neighbours(), dtype=np.intp)
    src, k, l, w, loc, ptr = kernels.block_entries(nbr, particles, row_inv, np.asarray(col_of, np.intp), sign_of, row_w)
    slot, indptr, indices = kernels.csc_slots(k, l, n)
    pattern = sp.csc_matrix((np.ones(indices.size), indices, indptr), shape=(n, n))
    # r = A y + b as a compact gather (``kernels.gather_full``): per coordinate the unknown it follows
    # (-1: fixed, then r = b there) and its sign; 4 + 1 bytes instead of 3 x 8 per coordinate.
    gather = col_of.astype(np.int32)  # -1 where fixed
    gather_sign = sign_of.astype(np.int8)
    fixed_at = np.flatnonzero(~keep).astype(np.int32)
    # The coordinates that the forces at ``particles`` read (their stencil): the only ones the
    # right-hand side needs of r (a quarter of r in the quarter symmetry).
    read = np.zeros(N, bool)
    read[nbr[:, particles]] = True
    near = np.flatnonzero(read)
    closure = (3 * near[:, None] + np.arange(3)[None, :]).reshape(-1)
    return dict(
        closure=closure.astype(np.int32),
        closure_gather=gather[closure],
        closure_sign=gather_sign[closure],
        closure_fixed=np.flatnonzero(~keep[closure]).astype(np.int32),  # positions in closure
        gather_sign=gather_sign,
        fixed_at=fixed_at,
        identity=np.arange(indices.size, dtype=np.intp),
        rows=rows,
        col_of=col_of,
        sign_of=sign_of,
        particles=particles,
        local=local,
        pattern=pattern,
        reps=reps,
        b_src=b_src,
        b_sign=b_sign,
        gather=gather,
        jac_slot=slot,
        jac_src=src,
        jac_w=w,
        jac_loc=loc,
        jac_ptr=ptr,
        n_slots=int(indices.size),
        share_k=share_k,
        share_rows=share_rows,
        share_local=share_local,
    )


_SECTORS: dict[tuple, tuple[int, int]] = {}


def _canonical_sector(model: Model, skey: tuple, symmetry: str, sector: tuple[int, int]) -> tuple[int, int]:
    """The listed sector of ``symmetry`` with the same characters on its elements as ``sector``
    (cached per ``skey`` = ``model.structure_key()``, which fixes the symmetry group)."""
    key = (skey, symmetry, sector)
    out = _SECTORS.get(key)
    if out is not None:
        return out
    _, group = model.symmetry_group(symmetry)

    def chars(s: tuple[int, int]) -> tuple[int, ...]:
        return tuple(s[0] ** a * s[1] ** b for _, _, (a, b) in group)

    want = chars(sector)
    for s in model.sectors(symmetry):
        if chars(s) == want:
            if len(_SECTORS) >= 256:
                _SECTORS.clear()
            _SECTORS[key] = tuple(s)
            return _SECTORS[key]
    raise ValueError(f"sector {sector} is not a sector of symmetry {symmetry!r}")


def _glued_position(model: Model, shares: tuple[tuple[int, int, int], ...]) -> np.ndarray:
    """A banded order of the sites when shares glue distant sites: reverse Cuthill-McKee on the
    graph of the stencil plus the glue (a ring glued at two points is a figure eight)."""
    from scipy.sparse.csgraph import reverse_cuthill_mckee

    nbr = model.neighbours()
    N = model.n_sites
    i = np.concatenate([np.repeat(np.arange(N), nbr.shape[0]), [q for q, _, _ in shares]])
    j = np.concatenate([nbr.T.ravel(), [p for _, _, p in shares]])
    g = sp.csr_matrix((np.ones(i.size), (i, j)), shape=(N, N))
    perm = reverse_cuthill_mckee((g + g.T).tocsr(), symmetric_mode=True)
    pos = np.empty(N, int)
    pos[perm] = np.arange(N)
    return pos


@dataclass
class DofMap:
    """Free unknowns y of the full state r (n_sites x 3): r = A y + b, dy/dt = S f.

    Build with ``DofMap.build(model, symmetry, pin_mask, pin_values)``: ``pin_mask``
    (n_sites, 3) marks coordinates held at ``pin_values``; pins must respect the symmetry
    (they are read at the representative site and mirrored).  Only the forces on
    ``particles`` (the sites owning an unknown) are ever needed; the structure is cached
    per (``model.structure_key()``, symmetry, mask), so a new pin value (a new phi0, a new X)
    costs O(N).  ``N`` is the number of sites.
    """

    N: int
    symmetry: str
    rows: np.ndarray  # flat index 3m + c of each unknown's own coordinate (S)
    _pins: np.ndarray  # (3N,) the pin values read by ``b`` (built on first use: most problems need b_fixed only)
    col_of: np.ndarray  # (3N,) unknown that each full coordinate follows, -1 if fixed
    sign_of: np.ndarray  # (3N,) its sign
    particles: np.ndarray  # the particles owning an unknown (sorted)
    local: np.ndarray  # position of each unknown in forces(..., rows=particles).ravel()
    pattern: sp.csc_matrix = field(repr=False)
    _st: dict = field(repr=False, default_factory=dict)  # gather/scatter index arrays (the fast paths)
    share_k: np.ndarray = field(default_factory=lambda: np.zeros(0, int), repr=False)  # shared unknowns
    share_rows: np.ndarray = field(default_factory=lambda: np.zeros(0, int), repr=False)  # their 2nd rows
    share_local: np.ndarray = field(default_factory=lambda: np.zeros(0, int), repr=False)
    b_fixed: np.ndarray | None = field(default=None, repr=False)  # b at the fixed coordinates (``full``)
    _b: np.ndarray | None = field(default=None, repr=False, compare=False)  # ``b``, once built
    _buf: np.ndarray | None = field(default=None, repr=False, compare=False)  # ``state``'s buffer
    _b_closure: np.ndarray | None = field(default=None, repr=False, compare=False)
    _targets: tuple | None = field(default=None, repr=False, compare=False)  # ``targets``' last
    _spare: np.ndarray | None = field(default=None, repr=False, compare=False)  # ``full``'s last result

    @property
    def n(self) -> int:
        return self.rows.size

    @property
    def b(self) -> np.ndarray:
        """r = A y + b: b (3N,) from the representatives' pins, mirrored (built on first use)."""
        b = self._b
        if b is None:
            st = self._st
            b = np.zeros(3 * self.N)
            b[st["b_at"]] = st["b_at_sign"] * self._pins[st["b_flat"]]
            self._b = b
        return b

    @classmethod
    def build(
        cls,
        model: Model,
        symmetry: str = "quarter",
        pin_mask: np.ndarray | None = None,
        pin_values: np.ndarray | None = None,
        sector: tuple[int, int] = (1, 1),
        shares: tuple[tuple[int, int, int], ...] = (),
    ) -> DofMap:
        N = model.n_sites
        shares = tuple(tuple(int(v) for v in s) for s in shares)
        pin_mask = np.zeros((N, 3), bool) if pin_mask is None else np.asarray(pin_mask, bool)
        pin_values = np.zeros((N, 3)) if pin_values is None else np.asarray(pin_values, float)
        skey = model.structure_key()
        sector = _canonical_sector(model, skey, symmetry, tuple(sector))
        key = (skey, symmetry, pin_mask.shape, pin_mask.tobytes(), sector, shares)
        st = _STRUCTURES.get(key)
        if st is None:
            st = _structure(model, symmetry, pin_mask, sector, shares)
            src = st["b_src"]
            st["b_at"] = np.flatnonzero(src >= 0)  # the coordinates b fills, from the representatives' pins
            st["b_from"], st["b_at_sign"] = src[st["b_at"]], st["b_sign"][st["b_at"]]
            st["b_flat"] = 3 * st["reps"][st["b_from"] // 3] + st["b_from"] % 3  # into pin_values.ravel()
            if len(_STRUCTURES) >= _MAX_CACHED:
                _STRUCTURES.pop(next(iter(_STRUCTURES)))
            _STRUCTURES[key] = st
        if "fixed_from" not in st:  # b at the fixed coordinates straight from the pins (``b``, restricted)
            at = np.full(3 * N, -1, np.intp)
            at[st["b_at"]] = np.arange(st["b_at"].size)
            k = at[st["fixed_at"]]
            st["fixed_has"] = np.flatnonzero(k >= 0)
            st["fixed_from"], st["fixed_sign"] = st["b_flat"][k[st["fixed_has"]]], st["b_at_sign"][k[st["fixed_has"]]]
        flat = pin_values.reshape(-1).copy()  # kept for ``b``: the caller may reuse its array
        b_fixed = np.zeros(st["fixed_at"].size)  # b where r is fixed (0 wherever r follows an unknown)
        b_fixed[st["fixed_has"]] = st["fixed_sign"] * flat[st["fixed_from"]]
        return cls(
            N,
            symmetry,
            st["rows"],
            flat,
            st["col_of"],
            st["sign_of"],
            st["particles"],
            st["local"],
            st["pattern"],
            st,
            st["share_k"],
            st["share_rows"],
            st["share_local"],
            b_fixed=b_fixed,
        )

    @property
    def A(self) -> sp.csr_matrix:
        """r = A y + b: the (3N, n) matrix with one +/-1 per free coordinate (built on first use)."""
        A = self._st.get("A")
        if A is None:
            keep = self.col_of >= 0
            A = sp.csr_matrix(
                (self.sign_of[keep], (np.flatnonzero(keep), self.col_of[keep])), shape=(3 * self.N, self.n)
            )
            self._st["A"] = A
        return A

    @property
    def structure(self) -> dict:
        """The structure's cache, shared by every map of the same structure (``build``) and freed with it:
        the place for facts that depend on the structure alone."""
        return self._st

    def fixed_coordinates(self) -> np.ndarray:
        """(3,) bool: whether any site has its x, y, z fixed (then no rigid translation along it is
        representable); cached with the structure."""
        out = self._st.get("fixed_xyz")
        if out is None:
            out = self._st["fixed_xyz"] = (self.col_of.reshape(-1, 3) < 0).any(axis=0)
        return out

    # --- maps -------------------------------------------------------------------
    def full(self, y: np.ndarray) -> np.ndarray:
        """The full state r (N, 3) of the free vector y: b + A y as a gather (A has one +/-1 per row)."""
        st = self._st
        if self.b_fixed is None:
            self.b_fixed = self.b[st["fixed_at"]]
        out = self._spare
        # The last result's memory again if nothing refers to it any more (no array, no view: the only
        # references are this attribute, ``out`` and getrefcount's argument), else a new array: at
        # N = 10^6 a fresh 24 MB array costs more in page faults than the gather itself.
        if out is None or sys.getrefcount(out) > 3:
            out = self._spare = np.empty(3 * self.N)
        kernels.gather_full(st["gather"], st["gather_sign"], np.asarray(y, float), self.b_fixed, out)
        return out.reshape(self.N, 3)

    def free(self, r: np.ndarray) -> np.ndarray:
        """The free vector y read off a full state r (its representative coordinates)."""
        return np.asarray(r, float).reshape(-1)[self.rows].copy()

    def reduce_forces(self, f: np.ndarray) -> np.ndarray:
        """dy/dt = S f: the unknowns' own force components, from forces at all particles
        (shape (N, 3)) or at ``particles`` only."""
        flat = f.reshape(-1)
        full = f.shape[0] == self.N and self.particles.size != self.N
        out = flat[self.rows] if full else flat[self.local]
        if self.share_k.size:  # a glued pair moves with the mean of its two forces
            out[self.share_k] = 0.5 * (out[self.share_k] + flat[self.share_rows if full else self.share_local])
        return out

    def reduce_jacobian(self, blocks: np.ndarray) -> np.ndarray:
        """The CSC data of S J A (pattern ``self.pattern``) from ``jacobian_blocks`` at all
        particles or at ``particles`` only."""
        if blocks.shape[1] == self.N and self.particles.size != self.N:
            blocks = blocks[:, self.particles]
        st = self._st
        out = np.empty(st["n_slots"])
        self.jacobian_into(blocks, out, st["identity"])
        return out

    def jacobian_into(self, blocks: np.ndarray, out: np.ndarray, dest: np.ndarray) -> None:
        """Write S J A into ``out``: CSC entry k (of ``pattern``) at out[dest[k]], every other entry 0.

        ``blocks``: ``jacobian_blocks`` at ``particles``.  One compiled pass (``kernels.scatter_blocks``);
        with dest the band positions of the entries it fills a SUNDIALS band matrix in place.
        """
        st = self._st
        kernels.scatter_blocks(np.ascontiguousarray(blocks), st["jac_src"], st["jac_w"], self.targets(dest), out)

    def targets(self, dest: np.ndarray) -> np.ndarray:
        """dest[slot of each block entry]: where each entry of the Jacobian blocks goes, for storage positions
        ``dest`` of the CSC entries (the slots themselves for dest = ``identity``).  The last composition is
        kept for the same ``dest`` object (a polisher's band index, which must not change in place)."""
        st = self._st
        if dest is st["identity"]:
            return st["jac_slot"]
        last = self._targets
        if last is None or last[0] is not dest:
            last = self._targets = (dest, np.asarray(dest)[st["jac_slot"]])
        return last[1]

    def state_args(self, y: np.ndarray) -> tuple[np.ndarray, ...]:
        """(buffer, rows, columns, signs, fixed values) of ``state``'s gather (``kernels.gather_into``),
        the buffer initialised from y on first use; for kernels that fuse the gather."""
        if self._buf is None:
            self._buf = self.full(y)
        st = self._st
        if self._b_closure is None:
            self._b_closure = self.b[st["closure"]][st["closure_fixed"]]
        return self._buf, st["closure"], st["closure_gather"], st["closure_sign"], self._b_closure

    def state(self, y: np.ndarray) -> np.ndarray:
        """r = A y + b (N, 3) where the forces at ``particles`` read it (their stencil), in a buffer
        that the next call overwrites: for right-hand sides, not to keep.  Elsewhere the buffer holds
        the first y's state."""
        buf = self._buf
        if buf is None:
            buf = self._buf = self.full(y)
            return buf
        st = self._st
        if self._b_closure is None:
            self._b_closure = self.b[st["closure"]][st["closure_fixed"]]
        kernels.gather_into(
            buf.reshape(-1),
            st["closure"],
            st["closure_gather"],
            st["closure_sign"],
            np.asarray(y, float),
            self._b_closure,
        )
        return buf

    def bandwidths(self) -> tuple[int, int]:
        """Lower and upper bandwidth (ml, mu) of S J A in this ordering."""
        return csc_bandwidths(self.pattern.indptr, self.pattern.indices)


def csc_bandwidths(indptr: np.ndarray, indices: np.ndarray) -> tuple[int, int]:
    """Lower and upper bandwidth (ml, mu) of a square CSC pattern (0, 0 if it has no entries)."""
    d = indices - np.repeat(np.arange(indptr.size - 1), np.diff(indptr))
    return (max(int(d.max()), 0), max(int(-d.min()), 0)) if d.size else (0, 0)


def full_jacobian(model: Model, r: np.ndarray) -> sp.csr_matrix:
    """The full (3 n_sites)^2 Jacobian of ``model.forces`` at r as a scipy CSR matrix (tests, spectra)."""
    rows, cols = full_pattern(model.neighbours())
    n = 3 * model.n_sites
    return sp.csr_matrix((model.jacobian_blocks(r).ravel(), (rows, cols)), shape=(n, n))
