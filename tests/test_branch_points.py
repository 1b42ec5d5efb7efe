"""Branch points, branch switching and fold / branch-point curves of the ring chain (``experiments.bifurcations``).

Every reference is independent of the method under test: the full-space stability labels of the
continuation (the leading rate's onset), the twist's symmetry phi0 -> pi - phi0 (twisting the ends by
phi0 or by -(pi - phi0) differ by a rigid half turn of one cell), one-parameter folds on fixed-X scans
and on continuations at fixed K', branch points located on one-parameter continuations, and the
bisection of the contact slope dF*/dX at X = 0 for where the hysteresis closes.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ringchain_ida import SteadySolver, ring_chain
from ringchain_ida.experiments import bifurcations as bf
from ringchain_ida.experiments.continuation import continue_model
from ringchain_ida.experiments.states import start_state
from ringchain_ida.experiments.studies import critical_study
from ringchain_ida.model.chain import mirror_group
from ringchain_ida.model.dofs import full_jacobian
from ringchain_ida.solvers.stability import label as stability_label
from ringchain_ida.solvers.testfunctions import SingularityTest, probe_dependence

N_TWIST = 128


def _continued(model, parameter: str, **kw):
    sol = SteadySolver()
    r0, c = start_state(model, sol, "quarter")
    st = sol.solve(model, r0, c)
    return continue_model(model, parameter, st, **kw), c, sol


@pytest.fixture(scope="module")
def twist():
    """N = 128, K' = K: the symmetric twisted branch from phi0 = 0 and its singular points."""
    model = ring_chain(N=N_TWIST, K=64.0, P=0.01, K_prime=64.0, twist=True)
    cont, c, sol = _continued(model, "phi0", p_range=(0.0, math.pi), labels=False, contact=False, max_steps=60)
    return model, cont, bf.branch_points(cont)


def test_isotropy_of_the_sectors() -> None:
    m = ring_chain(N=64, K=64.0, P=0.01)
    got = {s: bf.isotropy_symmetry(m, "quarter", s) for s in m.sectors("quarter")}
    assert got == {(1, 1): "quarter", (-1, 1): "s2", (1, -1): "half", (-1, -1): "s12"}


def test_sector_dependence_from_the_stencil_contains_the_probed_one(twist) -> None:
    _, cont, _ = twist
    seg = cont.segments[0]
    blk = bf.SectorBlock(seg.family, (-1, 1))
    b = seg.branch
    probed = probe_dependence(blk, b.states[5], (b.p[5],))
    structural = blk.dependence()
    assert probed.shape == structural.shape
    assert (probed.astype(int) - probed.multiply(structural).astype(int)).nnz == 0
    assert structural.nnz <= 2 * probed.nnz  # not much more than needed (all 3 coordinates of each site)
    # the gradient of w.M v from two full-space Jacobians equals the coloured difference over the pattern
    test = SingularityTest(blk, grad="dependence", dependence=structural, y_scale=seg.family.model.length_scale)
    test.initialize(b.states[5], (b.p[5],))
    tv = test.value(b.states[5], (b.p[5],))
    ref, _ = test.gradient(b.states[5], (b.p[5],), tv)
    got = -blk.gradient(b.states[5], b.p[5], tv.v, tv.w)
    assert np.max(np.abs(got - ref)) < 1e-6 * np.max(np.abs(ref))


def test_sector_gradient_from_its_rows_is_the_full_sparse_product_bit_for_bit(twist) -> None:
    """``SectorBlock.gradient`` computes only the sector's rows of the two Jacobians (``_RowsTransposed``):
    it must equal (J(r+) - J(r-))^T W of the two full sparse Jacobians exactly, in every sector."""
    model, cont, _ = twist
    seg = cont.segments[0]
    b = seg.branch
    y, p = b.states[5], b.p[5]
    rng = np.random.default_rng(3)
    for sec in model.sectors("quarter")[1:]:
        blk = bf.SectorBlock(seg.family, sec)
        d = blk.problem(p).dofs
        v, w = rng.standard_normal(d.n), rng.standard_normal(d.n)
        r = seg.family.full(y, p)
        V = d.A @ v
        W = np.zeros(V.size)
        W[d.rows] = w
        h = 1e-6 * model.length_scale / np.max(np.abs(V))
        dJ = full_jacobian(model, r + h * V.reshape(r.shape)) - full_jacobian(model, r - h * V.reshape(r.shape))
        ref = seg.family.ref.dofs.A.T @ (dJ.T @ W) / (2.0 * h)
        assert np.array_equal(blk.gradient(y, p, v, w), ref), sec


def test_rows_transposed_refuses_a_stencil_with_a_repeated_site() -> None:
    class Repeated:  # a stencil whose slots 1 and 2 are the same site (a ring of 2 sites)
        def structure_key(self):
            return ("repeated", 2)

        def neighbours(self):
            return np.array([[0, 1], [1, 0], [1, 0]])

    assert bf._RowsTransposed.of(Repeated(), np.arange(6)) is None
    assert bf._RowsTransposed.of(ring_chain(N=64, K=64.0, P=0.01), np.arange(6)) is not None


def test_twist_branch_point_sectors_mode_and_second_method(twist) -> None:
    model, cont, pts = twist
    bp = bf.primary(pts)
    assert bp is not None and not bp.at_fold
    assert bp.sectors == [(-1, 1), (-1, -1)]  # isospectral sectors: both vanish
    scale = model.rate_scale
    assert all(abs(bp.eigenvalues[s]) < 1e-9 * scale for s in bp.sectors)
    assert all(abs(bp.eigenvalues[s]) > 1e-3 * scale for s in ((1, 1), (1, -1)))
    assert bp.residual < 1e-12 and abs(bp.confirmed_by["difference"]) < 1e-9
    # the mode is odd under S1 and even under S2 (sector (-1, 1))
    _, group = mirror_group(model.N, "quarter")
    for img, sgn, (a, _) in group[1:]:
        mapped = np.empty_like(bp.mode_full)
        mapped[img] = bp.mode_full * sgn
        assert np.allclose(mapped, (-1) ** a * bp.mode_full, atol=1e-12)
    # the other singular points are the folds (sectors (1, 1) and (1, -1) are isospectral too)
    fps = [q for q in pts if q.at_fold]
    assert [q.sectors for q in fps] == [[(1, 1), (1, -1)]] * len(cont.folds)
    assert np.max(np.abs([q.p - f["phi0"] for q, f in zip(fps, cont.folds, strict=True)])) < 1e-8
    assert fps[0].p > bp.p  # the symmetric open branch loses full-space stability before its fold


def test_branch_point_is_the_onset_of_the_full_space_labels(twist) -> None:
    """A third method: the full-space labels of the continuation and the onset of their leading rate."""
    model, _, pts = twist
    bp = bf.primary(pts)
    cont, _, _ = _continued(model, "phi0", p_range=(0.0, bp.p + 0.2), contact=False, full_space=True, max_steps=40)
    (d,) = [x for x in cont.disagreements if x["onset"] is not None]
    assert abs(d["onset"]["phi0"] - bp.p) < 1e-6  # the onset's Brent stops at 1e-6 of a chord


def test_branch_switching_gives_a_subcritical_closed_loop(twist) -> None:
    _, _, pts = twist
    bp = bf.primary(pts)
    sw = bf.switch(bp, max_steps=80, ds_max=0.08)
    r = sw.result
    assert sw.symmetry == "s2" and sw.label == "subcritical" and r.unstable_side == 1
    assert r.a2 < 0 and abs(r.a2_normal_form - r.a2) < 1e-3 * abs(r.a2)
    assert abs(r.coeffs[0]) < 1e-8 * abs(r.a2) and r.message == ""
    # the loop's far vertex is the image of the branch point under phi0 -> pi - phi0
    assert len(sw.folds) == 2 and all(abs(f["phi0"] - (math.pi - bp.p)) < 1e-8 for f in sw.folds)
    assert {b.status for b in r.branches.values()} == {"event:return"} and len(sw.returns) == 2
    fam = sw.family
    for b in r.branches.values():
        res = max(np.max(np.abs(fam.G(y, p))) for y, p in zip(b.states, b.p, strict=True))
        assert res < 1e-9 * fam.model.force_scale
        assert not np.all(b.stable == 1)  # the subcritical branch is unstable near the point
        # each half's labels are warm (from the previous point): the verdicts of cold labels at every point
        cold = [
            stability_label(q, q.full(y), full_space=True).stable_full
            for y, p in zip(b.states, b.p, strict=True)
            for q in [fam.shape_problem(p)]
        ]
        np.testing.assert_array_equal(b.stable == 1, cold)
    # states off the symmetric space: not invariant under S1
    y, p = r.branches[1].states[5], r.branches[1].p[5]
    rr = fam.full(y, p)
    img, sgn, _ = mirror_group(N_TWIST, "quarter")[1][1]
    mapped = np.empty_like(rr)
    mapped[img] = rr * sgn
    assert np.max(np.abs(mapped - rr)) > 1e-3 * fam.model.length_scale


def test_planar_fold_curve_against_grid_folds_and_the_closing_bisection() -> None:
    """N = 64 constriction: the fold continued in K' equals one-parameter folds (fixed-X maxima) at the grid
    and ends on the contact boundary where the bisection of the contact slope puts the closing."""
    model = ring_chain(N=64, K=64.0, P=0.01)
    sol = SteadySolver()
    grid = [0.0, 32.0, 64.0, 96.0, 128.0]  # the hysteresis closes between 96 and 128
    res = bf.fold_curve_study(model, "F", "K_prime", (0.0, 640.0), sol, "quarter", grid=grid).results
    assert res["fold_curve"]["status"] == "EVENT" and res["grid_consistent"]
    assert res["grid_points_compared"] == 4 and res["grid_max_difference"] < 1e-8
    assert abs(res["cusp_X"]) < 1e-10 * model.length_scale
    kc = res["cusp_K_prime"]
    lo, hi = 64.0 * math.floor(kc / 64.0), 64.0 * math.ceil(kc / 64.0)
    cl = critical_study(model, "K_prime", [lo, hi], "F", sol, "quarter", refine_closing=True).results
    assert abs(cl["closing_K_prime"] - kc) < 1e-6 * model.K


def test_twist_curves_follow_the_clamp_reference_in_K_prime() -> None:
    """N = 96 twist, K' in [0, 192]: the fold and the branch point continued in K' (the clamps of each K''s
    own spheroid) against one-parameter folds and branch points located at fixed K'."""
    model = ring_chain(N=96, K=64.0, P=0.01, twist=True)
    sol = SteadySolver()
    res = bf.fold_curve_study(
        model,
        "phi0",
        "K_prime",
        (0.0, 192.0),
        sol,
        "quarter",
        p_max=4.5,
        grid=[0.0, 192.0],
        branch_point=True,
        branch_point_check=[192.0],
    ).results
    assert res["fold_curve"]["status"] == "SUCCESS" and res["grid_max_difference"] < 1e-8
    assert res["branch_point_curve"]["status"] == "SUCCESS" and res["branch_point_check_max_difference"] < 1e-8
    assert res["references_solved"] > 0
    for row in res["branch_point_check"]:  # below the fold at the same K'
        fold = [g for g in res["grid"] if g["K_prime"] == row["K_prime"]]
        assert not fold or row["located"] < fold[0]["grid"]


def test_a_model_whose_pins_ignore_the_reference_does_not_follow_it() -> None:
    model = ring_chain(N=64, K=64.0, P=0.01)
    _, c = start_state(model, SteadySolver(), "quarter")
    assert not bf.TwoParameterFamily(model, "F", "K_prime", c).follows
    tw = ring_chain(N=64, K=64.0, P=0.01, twist=True)
    _, ct = start_state(tw, SteadySolver(), "quarter")
    assert bf.TwoParameterFamily(tw, "phi0", "K_prime", ct).follows


@pytest.mark.slow
def test_twist_branch_point_converges_in_N() -> None:
    """K' = K, N = 504, 1000, 2008 (N = 8 mod 16): the branch point's phi0 converges like 1/N."""
    out = {}
    for N in (504, 1000, 2008):
        model = ring_chain(N=N, K=64.0, P=0.01, K_prime=64.0, twist=True)
        r = bf.branch_point_study(model, "phi0", SteadySolver(), "quarter", p_max=math.pi, switch_branches=False)
        out[N] = r.results
        assert r.results["branch_point_sectors"] == [[-1, 1], [-1, -1]]
        assert abs(r.results["branch_point_confirmed_by"]["difference"]) < 1e-8
    p = np.array([out[N]["branch_point_phi0"] for N in (504, 1000, 2008)])
    d1, d2 = p[1] - p[0], p[2] - p[1]
    assert abs(d2) < abs(d1)  # the differences shrink


def test_start_keeps_the_first_segment_when_it_holds_what_is_sought() -> None:
    """``_start(until=...)``: the first segment alone (equal to the whole continuation's first, bit for bit) when
    ``until`` holds on it, with the same primary branch point; the whole continuation when it does not."""
    model = ring_chain(N=96, K=64.0, P=0.01, K_prime=64.0, twist=True)
    sol = SteadySolver()
    kw = dict(ds_max=0.05, labels=False)
    whole, _, _ = bf._start(model, "phi0", sol, "quarter", 4.5, **kw)
    seen = []
    first, _, _ = bf._start(
        model, "phi0", sol, "quarter", 4.5, until=lambda c: seen.append(len(c.segments)) or True, **kw
    )
    assert len(whole.segments) > 1 and len(first.segments) == 1 and seen == [1]
    a, b = first.segments[0].branch, whole.segments[0].branch
    assert np.array_equal(a.p, b.p) and np.array_equal(np.array(a.states), np.array(b.states))
    assert first.folds and [f["phi0"] for f in first.folds] == [f["phi0"] for f in whole.folds[: len(first.folds)]]
    p1, p2 = bf.primary(bf.branch_points(first, [(-1, 1)])), bf.primary(bf.branch_points(whole, [(-1, 1)]))
    assert p1 is not None and p1.p == p2.p and np.array_equal(p1.y, p2.y)
    again, _, _ = bf._start(model, "phi0", sol, "quarter", 4.5, until=lambda c: False, **kw)
    assert len(again.segments) == len(whole.segments)


def test_confirm_point_later_is_the_confirmation_in_branch_points(twist) -> None:
    """``branch_points(confirm=False)`` then ``confirm_point``: the same second method, number for number."""
    _, cont, pts = twist
    bare = bf.branch_points(cont, confirm=False)
    assert [q.p for q in bare] == [q.p for q in pts] and all(not q.confirmed_by for q in bare)
    for q, ref in zip(bare, pts, strict=True):
        bf.confirm_point(q)
        assert q.confirmed_by == ref.confirmed_by and q.confirmed_by["evaluations"] > 0
    with pytest.raises(bf.SolverError, match="differ by"):
        bf.confirm_point(bare[0], confirm_tol=0.0)


def test_branch_points_first_ends_at_the_primary_point(twist, monkeypatch) -> None:
    """``first=True`` in one sector: the scan ends at the primary point, which is the whole scan's."""
    _, cont, _ = twist
    calls = {"M": 0}
    block_call = bf.SectorBlock.__call__

    def counted(self, y, p):
        calls["M"] += 1
        return block_call(self, y, p)

    monkeypatch.setattr(bf.SectorBlock, "__call__", counted)
    whole = bf.branch_points(cont, [(-1, 1)], confirm=False)
    m_whole, calls["M"] = calls["M"], 0
    first = bf.branch_points(cont, [(-1, 1)], confirm=False, first=True)
    p_w, p_f = bf.primary(whole), bf.primary(first)
    assert p_f is not None and p_f.p == p_w.p and np.array_equal(p_f.y, p_w.y) and p_f.index == p_w.index
    assert first[-1] is p_f and len(first) <= len(whole)
    n_states = len(cont.segments[0].branch.p)
    assert p_f.index + 2 < n_states and calls["M"] <= m_whole - (n_states - p_f.index - 2)  # the rest not scanned
