"""The compiled bond grid (``model.segments``) against brute force over all O(N^2) bond pairs."""

from __future__ import annotations

import numpy as np
import pytest

from ringchain_ida.model import planar, segments


def _pairs(N: int) -> tuple[np.ndarray, np.ndarray]:
    """All non-adjacent bond pairs (a < b) of a closed polygon of N particles."""
    a, b = np.triu_indices(N, 2)
    keep = b - a != N - 1
    return a[keep], b[keep]


def brute_crossing(p: np.ndarray) -> tuple[int, int] | None:
    """The smallest (a, b) of properly crossing bonds, testing every pair with the same orientation formula."""
    N = p.shape[0]
    a, b = _pairs(N)
    q = np.roll(p, -1, axis=0)

    def orient(u, v, w):
        return (v[:, 0] - u[:, 0]) * (w[:, 1] - u[:, 1]) - (v[:, 1] - u[:, 1]) * (w[:, 0] - u[:, 0])

    o1, o2 = orient(p[a], q[a], p[b]), orient(p[a], q[a], q[b])
    o3, o4 = orient(p[b], q[b], p[a]), orient(p[b], q[b], q[a])
    hit = np.flatnonzero((o1 * o2 < 0) & (o3 * o4 < 0))  # (a, b) in lexicographic order already
    return None if hit.size == 0 else (int(a[hit[0]]), int(b[hit[0]]))


def brute_clearance(p: np.ndarray) -> float:
    """min(longest bond, the nearest of the four endpoint-to-bond distances over every non-adjacent pair)."""
    N = p.shape[0]
    q = np.roll(p, -1, axis=0)
    d = q - p
    L = float(np.sqrt((d**2).sum(axis=1)).max())
    a, b = _pairs(N)
    if a.size == 0:
        return L

    def point_segment(x, s, ds):
        t = np.clip(((x - s) * ds).sum(axis=1) / np.maximum((ds**2).sum(axis=1), 1e-300), 0.0, 1.0)
        e = x - (s + t[:, None] * ds)
        return np.sqrt((e**2).sum(axis=1))

    dist = np.minimum.reduce(
        [
            point_segment(p[a], p[b], d[b]),
            point_segment(q[a], p[b], d[b]),
            point_segment(p[b], p[a], d[a]),
            point_segment(q[b], p[a], d[a]),
        ]
    )
    return float(min(L, dist.min()))


def star(rng: np.random.Generator, N: int, wobble: float = 0.3) -> np.ndarray:
    """A simple polygon: sorted angles, positive radii."""
    th = np.sort(rng.uniform(0.0, 2.0 * np.pi, N))
    rad = 1.0 + wobble * rng.uniform(-1.0, 1.0, N)
    return np.stack([rad * np.cos(th), rad * np.sin(th)], axis=1)


def check(p: np.ndarray) -> tuple[int, int] | None:
    p = np.ascontiguousarray(p, float)
    got = planar.self_intersection(p)
    assert got == brute_crossing(p)
    return got


def test_random_simple_and_self_intersecting_polygons_against_brute_force():
    rng = np.random.default_rng(11)
    crossing = 0
    for trial in range(300):
        N = int(rng.integers(4, 160))
        kind = trial % 5
        if kind == 0:  # simple
            p = star(rng, N)
        elif kind == 1:  # random points: many crossings
            p = rng.uniform(-1.0, 1.0, (N, 2))
        elif kind == 2:  # a simple star with a few particles pushed across it
            p = star(rng, N)
            k = rng.integers(0, N, 3)
            p[k] *= -rng.uniform(0.2, 1.2, (3, 1))
        elif kind == 3:  # a random walk: long stretches, crossings of distant parts
            p = np.cumsum(rng.standard_normal((N, 2)), axis=0)
        else:  # a smooth ring folded over itself (a figure eight) at a random phase
            t = np.linspace(0.0, 2.0 * np.pi, N, endpoint=False) + rng.uniform(0, 2 * np.pi / N)
            p = np.stack([np.sin(2 * t), np.sin(t)], axis=1) * rng.uniform(0.5, 5.0, 2)
        crossing += check(p) is not None
    assert 100 < crossing < 300  # both kinds were tested


def test_touching_shared_vertex_and_collinear_bonds_are_not_crossings():
    # dyadic coordinates: every orientation below is computed exactly
    square = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]])
    assert check(square) is None
    # a vertex exactly on a non-adjacent bond (a touch), then pushed just across it, then just short of it
    touch = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [2.0, 4.0], [2.0, 0.0], [1.0, 4.0], [0.0, 4.0]])
    assert check(touch) is None
    for eps, crosses in ((2.0**-40, True), (-(2.0**-40), False)):
        q = touch.copy()
        q[4, 1] -= eps  # below y = 0: crosses bond (0, 1)
        assert (check(q) is not None) is crosses
    # two non-adjacent particles at the same place (a figure eight pinched at a vertex): touching only
    bow = np.array([[0.0, 0.0], [2.0, 1.0], [4.0, 0.0], [4.0, 2.0], [2.0, 1.0], [0.0, 2.0]])
    assert check(bow) is None
    # bonds overlapping along a line (the ring folded flat), and all particles on one line
    flat = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 1.0], [2.0, 0.0], [1.0, 0.0], [1.0, -1.0]])
    assert check(flat) is None
    line = np.stack([np.r_[np.arange(10.0), np.arange(9.0, 0.0, -1.0)], np.zeros(19)], axis=1)
    assert check(line) is None
    assert check(np.zeros((7, 2))) is None  # every particle at one place
    # near-touching: a particle 1e-12 above / below a non-adjacent bond
    for d, crosses in ((1e-12, False), (-1e-12, True), (0.0, False)):
        finger = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [2.5, 3.0], [2.0, d], [1.5, 3.0], [0.0, 3.0]])
        assert check(finger) == ((0, 3) if crosses else None)


def test_degenerate_grids():
    rng = np.random.default_rng(5)
    for N in (4, 5, 6):
        for _ in range(20):
            check(rng.integers(0, 3, (N, 2)).astype(float))  # many coincident and collinear particles
    t = np.linspace(0.0, 2.0 * np.pi, 500, endpoint=False)
    for sx, sy in ((1e6, 1e-6), (1e-9, 1.0), (1.0, 0.0)):  # huge aspect ratio, a line
        p = np.stack([sx * np.cos(t), sy * np.sin(2 * t)], axis=1)
        assert check(p) is not None or sy == 0.0
        check(np.stack([sx * np.cos(t), sy * np.sin(t)], axis=1))
    p = star(rng, 300, 0.05)
    p[0] = [1e4, 0.0]  # one huge bond pair: the grid's cell grows, the answers stay exact
    check(p)
    p = rng.uniform(-1.0, 1.0, (400, 2))  # long random bonds: O(N^2) crossings, still exact
    check(p)


def test_clearance_against_brute_force():
    rng = np.random.default_rng(7)
    simple = 0
    for trial in range(150):
        N = int(rng.integers(4, 150))
        p = star(rng, N, wobble=0.45 if trial % 2 else 0.02)
        if trial % 3 == 0:  # flattened, down to a needle whose two sides nearly touch
            p[:, 1] *= 10.0 ** rng.uniform(-10, 0)
        if trial % 3 == 1:  # a peanut: its neck's two sides 1e-9 ... 0.1 apart
            th = np.arctan2(p[:, 1], p[:, 0])
            p[:, 1] *= 10.0 ** rng.uniform(-9, -1) + np.cos(th) ** 2
        if brute_crossing(p) is not None:
            continue  # the peanut's squeeze folded a wobbly star over itself
        simple += 1
        assert planar.bond_clearance(p) == pytest.approx(brute_clearance(p), rel=1e-12, abs=1e-300)
    assert simple >= 100
    for p in ([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]], [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]]):
        assert planar.bond_clearance(np.array(p)) == 1.0  # the square: L; the rectangle: its short side


def test_large_smooth_ring_matches_brute_force_on_its_crossings():
    """N = 1500: the grid keeps only nearby bonds; a crossing inserted anywhere is found, and the smallest pair."""
    N = 1500
    t = np.linspace(0.0, 2.0 * np.pi, N, endpoint=False)
    p = np.stack([np.cos(t), 0.2 * np.sin(t) * (1.0 + 0.5 * np.cos(3 * t))], axis=1)
    assert check(p) is None
    assert segments.clearance(np.ascontiguousarray(p)) == pytest.approx(brute_clearance(p), rel=1e-12)
    q = p.copy()
    q[[100, 1000]] = q[[1000, 100]]  # two far particles swapped: four bonds cross others
    assert check(q) is not None


def test_non_finite_states_are_an_error():
    p = np.zeros((10, 3))
    p[3, 1] = np.nan
    with pytest.raises(ValueError, match="finite"):
        planar.self_intersection(p)
