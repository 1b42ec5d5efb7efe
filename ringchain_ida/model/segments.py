"""Compiled O(N) tests on the bonds of a closed planar polygon (numba, cached per machine).

A uniform grid of the bonds: each bond (k, k+1 mod N) is entered in every cell its bounding box (widened by
``pad``) overlaps, and only pairs of non-adjacent bonds that share a cell and whose boxes overlap are
tested, each once (in the cell of the lower-left corner of their boxes' overlap).  Only occupied cells are
stored (blocks of cells hashed, ``_bucket``).  The cell is a few mean bond lengths, doubled while the bonds
would make more than MAX_ENTRIES entries per bond (a few long bonds), and at least 2^-30 of the longer side
(all particles on a line, a huge aspect ratio, tiny N are fine): the work is O(N) for the ring's polygons
and the answers are exact whatever the grid.

``first_crossing``: the bonds that properly cross (orientation signs strictly opposite on both bonds, as
``planar.self_intersection`` always had: touching, shared-vertex and collinear pairs do not count).
``clearance``: min(L, the distance of the nearest non-adjacent bonds), L the longest bond.
Buffers are kept between calls (per thread): fresh ones would cost a page fault per 4 kB at every call.
"""

from __future__ import annotations

import math
import threading

import numpy as np
from numba import njit

MAX_ENTRIES = 16  # bond entries per bond the grid may hold before its cell is doubled
MAX_SIDE = 2.0**30  # cells along the longer side at most (the keys iy nx + ix fit in int64)
CROSS_CELL = 2.0  # the grid's cell over the mean bond length: crossing test (1: 1.4x slower at N = 10^5)
CLEAR_CELL = 3.0  # clearance (the boxes widened by half the longest bond; 2: 1.2x slower)
BLOCK = 3  # blocks of 2^BLOCK x 2^BLOCK cells: the hashed level of the grid
HASH = np.uint64(0x9E3779B97F4A7C15)  # multiplicative (Fibonacci) hashing of the block keys: the top bits


@njit(cache=True, fastmath=False, inline="always")
def _box(p: np.ndarray, k: int, pad: float) -> tuple[float, float, float, float]:
    """Bond k's bounding box widened by pad: (x0, x1, y0, y1)."""
    j = k + 1 if k + 1 < p.shape[0] else 0
    ax, ay, bx, by = p[k, 0], p[k, 1], p[j, 0], p[j, 1]
    return min(ax, bx) - pad, max(ax, bx) + pad, min(ay, by) - pad, max(ay, by) + pad


@njit(cache=True, fastmath=False, inline="always")
def _cells(
    p: np.ndarray, k: int, pad: float, xmin: float, ymin: float, inv: float, nx: int, ny: int
) -> tuple[int, int, int, int]:
    """The cells bond k's widened box overlaps: ix0, ix1, iy0, iy1 (cell of x: int((x - xmin) inv))."""
    x0, x1, y0, y1 = _box(p, k, pad)
    return (
        int((x0 - xmin) * inv),
        min(int((x1 - xmin) * inv), nx - 1),
        int((y0 - ymin) * inv),
        min(int((y1 - ymin) * inv), ny - 1),
    )


@njit(cache=True, fastmath=False)
def _layout(p: np.ndarray, pad: float, scale: float) -> tuple[bool, float, float, float, int, int, int, int]:
    """The grid over the bonds' boxes widened by pad: (all coordinates finite, xmin, ymin, 1 / cell h, nx,
    ny, (cell, bond) entries, (block, bond) entries).  h: scale x the mean bond length, doubled while the
    entries exceed MAX_ENTRIES per bond, at least the longer side / MAX_SIDE."""
    N = p.shape[0]
    total = 0.0
    xmin, xmax, ymin, ymax = np.inf, -np.inf, np.inf, -np.inf
    for k in range(N):
        j = k + 1 if k + 1 < N else 0
        x, y = p[k, 0], p[k, 1]
        if not (np.isfinite(x) and np.isfinite(y)):
            return False, 0.0, 0.0, 1.0, 1, 1, 0, 0
        xmin, xmax, ymin, ymax = min(xmin, x), max(xmax, x), min(ymin, y), max(ymax, y)
        total += np.sqrt((p[j, 0] - x) ** 2 + (p[j, 1] - y) ** 2)
    xmin, xmax, ymin, ymax = xmin - pad, xmax + pad, ymin - pad, ymax + pad
    W, H = xmax - xmin, ymax - ymin
    h = max(scale * total / N, max(W, H) / MAX_SIDE)
    if not h > 0.0:
        h = 1.0
    while True:
        inv = 1.0 / h
        nx, ny = min(int(W * inv), int(MAX_SIDE)) + 1, min(int(H * inv), int(MAX_SIDE)) + 1
        entries, blocks = 0, 0
        for k in range(N):
            ix0, ix1, iy0, iy1 = _cells(p, k, pad, xmin, ymin, inv, nx, ny)
            entries += (ix1 - ix0 + 1) * (iy1 - iy0 + 1)
            blocks += ((ix1 >> BLOCK) - (ix0 >> BLOCK) + 1) * ((iy1 >> BLOCK) - (iy0 >> BLOCK) + 1)
        if entries <= MAX_ENTRIES * N + 64:
            return True, xmin, ymin, inv, nx, ny, entries, blocks
        h *= 2.0


@njit(cache=True, fastmath=False)
def _bucket(
    p: np.ndarray,
    pad: float,
    xmin: float,
    ymin: float,
    inv: float,
    nx: int,
    ny: int,
    slot_key: np.ndarray,
    slot_id: np.ndarray,
    block_cells: np.ndarray,
    cell_key: np.ndarray,
    start: np.ndarray,
    cell_of: np.ndarray,
    items: np.ndarray,
) -> int:
    """The bonds by occupied cell (CSR: cell c holds items[start[c]:start[c+1]], its key cell_key[c] =
    iy nx + ix); returns the number of occupied cells.

    Two levels, for locality: blocks of 2^BLOCK x 2^BLOCK cells found through an open-addressing hash table
    (slot_key, slot_id: a power of 2 long; consecutive bonds mostly stay in one block, which is then not
    looked up again), and the cells of block b at block_cells[b 4^BLOCK + local index] (blocks numbered in
    the order the chain reaches them, so that these are visited nearly in sequence)."""
    N = p.shape[0]
    size = slot_key.shape[0]
    bits = 0
    while (1 << bits) < size:
        bits += 1
    shift = np.uint64(64 - bits)
    side = 1 << BLOCK
    nbx = (nx >> BLOCK) + 1
    slot_key[:] = -1
    n_blocks, n_cells, e = 0, 0, 0
    last_key, last_id = -1, -1
    for k in range(N):
        ix0, ix1, iy0, iy1 = _cells(p, k, pad, xmin, ymin, inv, nx, ny)
        for iy in range(iy0, iy1 + 1):
            for ix in range(ix0, ix1 + 1):
                bkey = (iy >> BLOCK) * nbx + (ix >> BLOCK)
                if bkey != last_key:
                    s = np.int64((np.uint64(bkey) * HASH) >> shift)
                    while slot_key[s] != bkey and slot_key[s] != -1:
                        s = (s + 1) & (size - 1)
                    if slot_key[s] == -1:
                        slot_key[s], slot_id[s] = bkey, n_blocks
                        block_cells[n_blocks * side * side : (n_blocks + 1) * side * side] = -1
                        n_blocks += 1
                    last_key, last_id = bkey, slot_id[s]
                q = last_id * side * side + (iy & (side - 1)) * side + (ix & (side - 1))
                c = block_cells[q]
                if c == -1:
                    c = n_cells
                    block_cells[q] = c
                    cell_key[c] = iy * nx + ix
                    start[c + 1] = 0
                    n_cells += 1
                cell_of[e] = c
                start[c + 1] += 1
                e += 1
    start[0] = 0
    for c in range(n_cells):
        start[c + 1] += start[c]
    fill = block_cells  # no longer needed: the fill pointers
    fill[:n_cells] = start[:n_cells]
    e = 0
    for k in range(N):
        ix0, ix1, iy0, iy1 = _cells(p, k, pad, xmin, ymin, inv, nx, ny)
        for _ in range((ix1 - ix0 + 1) * (iy1 - iy0 + 1)):
            c = cell_of[e]
            items[fill[c]] = k
            fill[c] += 1
            e += 1
    return n_cells


@njit(cache=True, fastmath=False, inline="always")
def _candidates(
    p: np.ndarray, a: int, b: int, pad: float, xmin: float, ymin: float, inv: float, cx: int, cy: int
) -> bool:
    """Bonds a, b (met in cell (cx, cy)): not adjacent, their widened boxes overlap, and this cell holds the
    lower-left corner of the overlap (each pair is tested once)."""
    N = p.shape[0]
    d = abs(a - b)
    if d == 1 or d == N - 1:
        return False
    ax0, ax1, ay0, ay1 = _box(p, a, pad)
    bx0, bx1, by0, by1 = _box(p, b, pad)
    if ax0 > bx1 or bx0 > ax1 or ay0 > by1 or by0 > ay1:
        return False
    return int((max(ax0, bx0) - xmin) * inv) == cx and int((max(ay0, by0) - ymin) * inv) == cy


@njit(cache=True, fastmath=False)
def _orient(ax: float, ay: float, bx: float, by: float, cx: float, cy: float) -> float:
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


@njit(cache=True, fastmath=False)
def _first_crossing(
    p: np.ndarray,
    xmin: float,
    ymin: float,
    inv: float,
    nx: int,
    n_cells: int,
    cell_key: np.ndarray,
    start: np.ndarray,
    items: np.ndarray,
) -> tuple[int, int]:
    N = p.shape[0]
    best_a, best_b = N, N
    for c in range(n_cells):
        cx, cy = cell_key[c] % nx, cell_key[c] // nx
        for u in range(start[c], start[c + 1]):
            a = items[u]
            for v in range(u + 1, start[c + 1]):
                b = items[v]
                if not _candidates(p, a, b, 0.0, xmin, ymin, inv, cx, cy):
                    continue
                i, j = min(a, b), max(a, b)
                i1 = i + 1 if i + 1 < N else 0
                j1 = j + 1 if j + 1 < N else 0
                pix, piy, qix, qiy = p[i, 0], p[i, 1], p[i1, 0], p[i1, 1]
                pjx, pjy, qjx, qjy = p[j, 0], p[j, 1], p[j1, 0], p[j1, 1]
                o1 = _orient(pix, piy, qix, qiy, pjx, pjy)
                o2 = _orient(pix, piy, qix, qiy, qjx, qjy)
                o3 = _orient(pjx, pjy, qjx, qjy, pix, piy)
                o4 = _orient(pjx, pjy, qjx, qjy, qix, qiy)
                if o1 * o2 < 0 and o3 * o4 < 0 and (i < best_a or (i == best_a and j < best_b)):
                    best_a, best_b = i, j
    if best_a == N:
        return -1, -1
    return best_a, best_b


@njit(cache=True, fastmath=False)
def _point_segment(x: float, y: float, ax: float, ay: float, dx: float, dy: float) -> float:
    t = ((x - ax) * dx + (y - ay) * dy) / max(dx * dx + dy * dy, 1e-300)
    t = min(max(t, 0.0), 1.0)
    ex, ey = x - (ax + t * dx), y - (ay + t * dy)
    return np.sqrt(ex * ex + ey * ey)


@njit(cache=True, fastmath=False)
def _longest(p: np.ndarray) -> float:
    N = p.shape[0]
    L = 0.0
    for k in range(N):
        j = k + 1 if k + 1 < N else 0
        L = max(L, np.sqrt((p[j, 0] - p[k, 0]) ** 2 + (p[j, 1] - p[k, 1]) ** 2))
    return L


@njit(cache=True, fastmath=False)
def _clearance(
    p: np.ndarray,
    L: float,
    xmin: float,
    ymin: float,
    inv: float,
    nx: int,
    n_cells: int,
    cell_key: np.ndarray,
    start: np.ndarray,
    items: np.ndarray,
) -> float:
    N = p.shape[0]
    best = L
    pad = 0.5 * L
    for c in range(n_cells):
        cx, cy = cell_key[c] % nx, cell_key[c] // nx
        for u in range(start[c], start[c + 1]):
            a = items[u]
            for v in range(u + 1, start[c + 1]):
                b = items[v]
                if not _candidates(p, a, b, pad, xmin, ymin, inv, cx, cy):
                    continue
                a1 = a + 1 if a + 1 < N else 0
                b1 = b + 1 if b + 1 < N else 0
                pax, pay, qax, qay = p[a, 0], p[a, 1], p[a1, 0], p[a1, 1]
                pbx, pby, qbx, qby = p[b, 0], p[b, 1], p[b1, 0], p[b1, 1]
                dax, day, dbx, dby = qax - pax, qay - pay, qbx - pbx, qby - pby
                best = min(
                    best,
                    _point_segment(pax, pay, pbx, pby, dbx, dby),
                    _point_segment(qax, qay, pbx, pby, dbx, dby),
                    _point_segment(pbx, pby, pax, pay, dax, day),
                    _point_segment(qbx, qby, pax, pay, dax, day),
                )
    return best


class _Work(threading.local):
    """Buffers kept between calls (per thread): fresh ones each call cost a page fault per 4 kB."""

    def __init__(self) -> None:
        self.arrays: dict[str, np.ndarray] = {}

    def get(self, name: str, shape: tuple[int, ...], dtype: type) -> np.ndarray:
        a = self.arrays.get(name)
        n = int(np.prod(shape))
        if a is None or a.size < n:
            a = np.empty(max(n, int(1.25 * (0 if a is None else a.size))), dtype)
            self.arrays[name] = a
        return a[:n].reshape(shape)


_work = _Work()


def _grid(p: np.ndarray, pad: float, scale: float) -> tuple:
    """The grid of p's bonds (boxes widened by pad): the arguments of the pair kernels after p (and L)."""
    N = p.shape[0]
    finite, xmin, ymin, inv, nx, ny, entries, block_entries = _layout(p, pad, scale)
    if not finite:
        _finite(p)
    # a bond's first cell (block) holds its first particle, already in the previous bond's: at most
    # entries - N + 1 cells and block_entries - N + 1 blocks; the blocks' table at least 1.5 times that
    cells, blocks = entries - N + 1, block_entries - N + 1
    size = 1 << max(int(math.ceil(math.log2(1.5 * blocks + 1))), 4)
    slot_key, slot_id = _work.get("slot_key", (size,), np.int64), _work.get("slot_id", (size,), np.int32)
    block_cells = _work.get("block_cells", (max(blocks << (2 * BLOCK), cells),), np.int32)
    cell_key, start = _work.get("cell_key", (cells,), np.int64), _work.get("start", (cells + 1,), np.int32)
    cell_of, items = _work.get("cell_of", (entries,), np.int32), _work.get("items", (entries,), np.int32)
    n_cells = _bucket(p, pad, xmin, ymin, inv, nx, ny, slot_key, slot_id, block_cells, cell_key, start, cell_of, items)
    return xmin, ymin, inv, nx, n_cells, cell_key, start, items


def _points(p: np.ndarray) -> np.ndarray:
    """p as C-contiguous float64 (N, >= 2), of which the kernels read the first two columns (no copy if it
    already is; one compiled signature per kernel, each loaded once per process from the cache)."""
    p = np.ascontiguousarray(p, np.float64)
    if p.ndim != 2 or p.shape[1] < 2:
        raise ValueError(f"expected (N, 2) or (N, 3) coordinates, got shape {p.shape}")
    return p


def _finite(p: np.ndarray) -> None:
    if not np.isfinite(p[:, :2]).all():
        raise ValueError("data must be finite, check for nan or inf values")


def first_crossing(p: np.ndarray) -> tuple[int, int]:
    """The smallest (a, b), a < b, of non-adjacent bonds (a, a+1), (b, b+1) that properly cross; (-1, -1) if none.

    p: (N, 2) or (N, 3) (z ignored), finite (else ValueError).  A proper crossing: o1 o2 < 0 and o3 o4 < 0,
    o the orientations of each bond's ends against the other bond.
    """
    p = _points(p)
    if p.shape[0] < 4:
        _finite(p)
        return -1, -1
    return _first_crossing(p, *_grid(p, 0.0, CROSS_CELL))


def clearance(p: np.ndarray) -> float:
    """min(L, the smallest distance of two non-adjacent bonds) of the simple closed polygon p (N, 2), L the
    longest bond: each distance is the nearest of the four endpoint-to-bond distances (exact when the bonds
    do not cross).  Bonds closer than L have boxes widened by L / 2 that overlap: they share a cell."""
    p = _points(p)
    if p.shape[0] < 4:
        _finite(p)
        return _longest(p)
    L = _longest(p)
    return _clearance(p, L, *_grid(p, 0.5 * L, CLEAR_CELL))
