"""DofMap: the free unknowns y of the full state r = A y + b, their order and bandwidths."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from ringchain_ida.model import ParameterError, ring_chain
from ringchain_ida.model.dofs import DofMap, full_jacobian, interleaved_position
from ringchain_ida.model.geometry import circle
from ringchain_ida.model.problem import Constraints, Problem


def group(N: int, symmetry: str):
    """The mirror images written out from the DofMap docstring (independent of dofs._images).

    S1: i -> N + 2 - i, (x, y, z) -> (x, -y, -z);  S2: i -> N/2 + 2 - i, (x, y, z) -> (-x, y, -z).
    With m = i - 1: S1 m -> -m, S2 m -> N/2 - m (mod N).
    """
    m = np.arange(N)
    s1 = ((N - m) % N, np.array([1.0, -1.0, -1.0]))
    s2 = ((N // 2 - m) % N, np.array([-1.0, 1.0, -1.0]))
    s12 = ((N // 2 + m) % N, np.array([-1.0, -1.0, 1.0]))
    return {"none": [], "half": [s1], "quarter": [s1, s2, s12]}[symmetry]


def symmetrize(r: np.ndarray, symmetry: str) -> np.ndarray:
    """Average of r over the symmetry group: a state invariant under every element."""
    els = group(r.shape[0], symmetry)
    out = r.copy()
    for img, sgn in els:
        out[img] += r * sgn
    return out / (1 + len(els))


@pytest.mark.parametrize("N", [16, 64, 1000])
def test_interleaved_order_bandwidth_full_3d(N):
    """Full 3D ring, no symmetry: neighbours are at most 2 interleaved positions apart.

    So an unknown couples only to unknowns of particles within 2 positions, 3 per
    particle: |row - col| <= 2 * 3 + 2 = 8, independent of N (the natural order
    1..N would give N - 1 particles apart through the periodic link).
    """
    dm = DofMap.build(ring_chain(N=N), "none")
    assert dm.n == 3 * N
    ml, mu = dm.bandwidths()
    assert ml <= 8 and mu <= 8
    # The pattern must hold every nonzero of S J A (else the banded solvers drop entries).
    r = np.random.default_rng(N).standard_normal((N, 3))
    J = full_jacobian(ring_chain(N=N, K=1.0, P=0.5, K_prime=25.0, twist=True), r)
    Jy = (J[dm.rows] @ dm.A).tocoo()
    pat = dm.pattern.tocsr()
    assert np.all(pat[Jy.row, Jy.col] != 0)
    d = Jy.row - Jy.col
    assert d.max() <= ml and -d.min() <= mu


@pytest.mark.parametrize(
    "symmetry,planar,bound",
    [
        # quarter (m = 0..N/4) and half (m = 0..N/2): the representatives are consecutive
        # in the interleaved order and each couples only to its chain neighbours (the
        # periodic neighbour of m = 0 is the image of m = 1, that of m = N/4 or N/2 the
        # image of its other neighbour), so with c unknowns per particle
        # |row - col| <= 2c - 1: 5 in 3D, 3 planar.  The planar full ring: 2 * 2 + 1 = 5.
        ("quarter", False, 5),
        ("quarter", True, 3),
        ("half", False, 5),
        ("half", True, 3),
        ("none", True, 5),
    ],
)
def test_symmetric_bandwidths_small(symmetry, planar, bound):
    N = 64
    mask = np.zeros((N, 3), bool)
    if planar:
        mask[:, 2] = True
    dm = DofMap.build(ring_chain(N=N), symmetry, mask)
    ml, mu = dm.bandwidths()
    assert max(ml, mu) <= bound


def test_unknowns_in_interleaved_order():
    N = 64
    pos = interleaved_position(N)
    # 1, N, 2, N-1, ... (1-based)  ->  0, N-1, 1, N-2, ... (0-based) at positions 0, 1, 2, 3, ...
    order = np.argsort(pos)
    assert np.array_equal(order[:6], [0, N - 1, 1, N - 2, 2, N - 3])
    assert np.array_equal(np.sort(pos), np.arange(N))
    for symmetry in ("quarter", "half", "none"):
        dm = DofMap.build(ring_chain(N=N), symmetry)
        p = pos[dm.rows // 3]
        assert np.all(np.diff(p) >= 0)


@pytest.mark.parametrize("symmetry", ["quarter", "half", "none"])
def test_full_free_roundtrip(symmetry):
    N = 64
    rng = np.random.default_rng(7)
    dm = DofMap.build(ring_chain(N=N), symmetry)
    r = symmetrize(rng.standard_normal((N, 3)), symmetry)
    assert np.allclose(dm.full(dm.free(r)), r, rtol=0, atol=1e-15)
    y = rng.standard_normal(dm.n)
    assert np.array_equal(dm.free(dm.full(y)), y)
    # A state without the symmetry is NOT reproduced (the map really is a restriction).
    if symmetry != "none":
        r_bad = rng.standard_normal((N, 3))
        assert not np.allclose(dm.full(dm.free(r_bad)), r_bad)


@pytest.mark.parametrize("symmetry", ["quarter", "half"])
def test_mirror_images_signs(symmetry):
    N = 64
    dm = DofMap.build(ring_chain(N=N), symmetry)
    y = np.arange(1.0, dm.n + 1.0)  # all distinct, nonzero
    r = dm.full(y)
    for img, sgn in group(N, symmetry):
        assert np.array_equal(r[img], r * sgn)
    # Coordinates a symmetry maps to minus themselves vanish: y_1 = z_1 = 0 and
    # y_{N/2+1} = z_{N/2+1} = 0 (S1), x and z of i = N/4 + 1, 3N/4 + 1 (S2, quarter).
    assert r[0, 1] == r[0, 2] == 0.0
    assert r[N // 2, 1] == r[N // 2, 2] == 0.0
    assert r[0, 0] != 0.0 and r[N // 2, 0] != 0.0
    if symmetry == "quarter":
        assert r[N // 4, 0] == r[N // 4, 2] == 0.0
        assert r[3 * N // 4, 0] == r[3 * N // 4, 2] == 0.0
        assert r[N // 2, 0] == -r[0, 0]
        # Unknowns: i = 1..N/4+1 with 3, 3, ..., 3 minus the forced zeros.
        assert dm.n == 3 * (N // 4 + 1) - 4
    else:
        assert dm.n == 3 * (N // 2 + 1) - 4


@pytest.mark.parametrize("symmetry", ["quarter", "half", "none"])
def test_pins_hold_their_values(symmetry):
    N = 64
    rng = np.random.default_rng(3)
    mask = np.zeros((N, 3), bool)
    vals = np.zeros((N, 3))
    mask[:, 2] = True  # planar
    vals[:, 2] = 0.0
    mask[5] = True
    vals[5] = [0.3, 0.4, 0.0]
    mask[0, 0] = True
    vals[0, 0] = 0.25
    # Pins must respect the symmetry: write the images' values too.
    for img, sgn in group(N, symmetry):
        mask[img[[0, 5]]] |= mask[[0, 5]]
        vals[img[[0, 5]]] = vals[[0, 5]] * sgn
    dm = DofMap.build(ring_chain(N=N), symmetry, mask, vals)
    want = vals.copy()
    vals[:] = 7.0  # the caller reuses its array: the map keeps the values it was built with
    for _ in range(3):
        y = rng.standard_normal(dm.n)
        r = dm.full(y)
        assert np.array_equal(r[mask], want[mask])
        np.testing.assert_array_equal(r.reshape(-1), dm.A @ y + dm.b)  # r = A y + b, b built on first use
    # No pinned coordinate is an unknown.
    assert not np.any(mask.reshape(-1)[dm.rows])


def test_reduce_jacobian_is_S_J_A():
    """The precomputed CSC scatter equals the dense product S J A."""
    N = 32
    rng = np.random.default_rng(11)
    model = ring_chain(N=N, K=1.0, P=0.5, K_prime=25.0, twist=True)
    r = rng.standard_normal((N, 3))

    for symmetry in ("quarter", "half", "none"):
        dm = DofMap.build(ring_chain(N=N), symmetry)
        J = full_jacobian(model, r).toarray()
        dense = J[dm.rows] @ dm.A.toarray()
        M = dm.pattern.copy()
        M.data = dm.reduce_jacobian(model.jacobian_blocks(r))
        assert np.abs(M.toarray() - dense).max() < 1e-14 * np.abs(dense).max()


@pytest.mark.parametrize("twist", [False, True])
@pytest.mark.parametrize("symmetry", ["quarter", "half", "none"])
def test_fused_jacobian_equals_blocks_then_scatter(symmetry, twist):
    """The chain's fused kernel (``jacobian_into``) gives exactly the blocks' scatter, in any storage
    order (here: a reversed, spread-out one), with every other entry of the output zeroed."""
    N = 32
    rng = np.random.default_rng(5)
    model = ring_chain(N=N, K=1.0, P=0.5, K_prime=25.0, twist=twist)
    dm = DofMap.build(ring_chain(N=N), symmetry)
    r = rng.standard_normal((N, 3))
    ref = dm.reduce_jacobian(model.jacobian_blocks(r, dm.particles))
    nnz = dm.pattern.nnz
    dest = 2 * np.arange(nnz)[::-1].copy()
    out = np.full(2 * nnz, np.nan)
    model.jacobian_into(r, dm, out, dest)
    assert np.array_equal(out[dest], ref) and not out[1::2].any()
    J = full_jacobian(model, r).toarray()
    M = dm.pattern.copy()
    M.data = ref
    assert np.abs(M.toarray() - J[dm.rows] @ dm.A.toarray()).max() < 1e-14 * np.abs(J).max()


def test_state_buffer_holds_the_stencil():
    """``DofMap.state`` (the rhs's reused buffer) equals ``full`` wherever the forces read it."""
    N = 64
    dm = DofMap.build(ring_chain(N=N), "quarter")
    rng = np.random.default_rng(2)
    read = np.unique(ring_chain(N=N).neighbours()[:, dm.particles])
    for _ in range(3):
        y = rng.standard_normal(dm.n)
        assert np.array_equal(dm.state(y)[read], dm.full(y)[read])


def test_quarter_needs_N_divisible_by_4():
    with pytest.raises(ValueError, match="divisible by 4"):
        DofMap.build(ring_chain(N=18), "quarter")
    with pytest.raises(ParameterError, match="divisible by 4"):
        Problem(ring_chain(N=18), Constraints())
    # half and none are fine with N = 18
    assert DofMap.build(ring_chain(N=18), "half").n > 0
    assert Problem(ring_chain(N=18), Constraints(symmetry="none")).dofs.n == 2 * 18


def test_unknown_symmetry_rejected():
    with pytest.raises(ValueError, match="symmetry"):
        DofMap.build(ring_chain(N=16), "octant")


@pytest.mark.parametrize(
    "symmetry, sectors", [("s2", [(1, 1), (1, -1)]), ("s12", [(1, 1), (-1, 1)]), ("half", [(1, 1), (-1, 1)])]
)
def test_subgroup_spectrum_is_the_union_of_its_quarter_sectors(symmetry, sectors):
    """At a quarter-symmetric state, a subgroup's sector has exactly the eigenvalues of the quarter sectors
    that restrict to it (same characters on the subgroup's elements): the isotropy spaces of branch switching."""
    N = 32
    m = ring_chain(twist=True, N=N, K=1.0, P=0.5, K_prime=25.0, phi0=0.9)
    ref = circle(N, 1.0)
    ref[:, 0] *= 0.6
    c = Constraints(clamp_ref=ref)
    st = Problem(m, c)
    r = st.full(st.free(ref) + 0.01 * np.sin(np.arange(st.dofs.n)))
    for sec in sectors:
        sub = np.linalg.eigvals(Problem(m, c.with_(symmetry=symmetry, sector=sec)).jac_matrix_at(r).toarray())
        # the quarter sectors that restrict to this subgroup sector
        _, group = m.symmetry_group(symmetry)
        want = tuple(sec[0] ** a * sec[1] ** b for _, _, (a, b) in group)
        parts = []
        for q in m.sectors("quarter"):
            if tuple(q[0] ** a * q[1] ** b for _, _, (a, b) in group) == want:
                parts.append(np.linalg.eigvals(Problem(m, c.with_(sector=q)).jac_matrix_at(r).toarray()))
        union = np.concatenate(parts)
        assert sub.size == union.size
        # match the two multisets (degenerate pairs make any sort order fragile)
        i, j = linear_sum_assignment(np.abs(sub[:, None] - union[None, :]))
        assert np.abs(sub[i] - union[j]).max() < 1e-9 * np.abs(union).max()


def test_jacobian_matrices_share_the_pattern_not_the_entries() -> None:
    """``Problem.jac_matrix_at`` (``problem.on_pattern``): the pattern's index arrays, a fresh entry array,
    canonical (so scipy's in-place canonicalisation leaves the shared indices alone), equal to a validated
    CSC matrix, and changing one matrix's entries changes neither the other nor the pattern."""
    import scipy.sparse as sp

    from ringchain_ida import Problem, ring_chain

    pr = Problem(ring_chain(N=64, K=64.0, P=0.01, F=0.3))
    r = pr.model.initial_state()
    rng = np.random.default_rng(0)
    r2 = r + 0.01 * rng.standard_normal(r.shape)
    A, B = pr.jac_matrix_at(r), pr.jac_matrix_at(r2)
    pat = pr.pattern
    assert A.indices is pat.indices and A.indptr is pat.indptr and A.data is not B.data
    assert A.has_canonical_format and A.shape == pat.shape
    ref = sp.csc_matrix((pr.jac_at(r), pat.indices.copy(), pat.indptr.copy()), shape=pat.shape)
    assert abs(A - ref).max() == 0.0
    before = B.toarray()
    A.sum_duplicates()
    A.data *= 2.0
    np.testing.assert_array_equal(B.toarray(), before)
    assert np.all(pat.data == 1.0) and np.array_equal(pat.indices, ref.indices)
