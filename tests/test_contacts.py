"""The geometric contact rule (solvers/contacts.py) in the full space.

The twist problem runs at N = 248 (K' = K, P = 0.01, K = 64): the physics of phi0 = 1.9 is
that of N = 1000 (the open branch is unstable in the full space in the degenerate sectors
(-1, 1), (-1, -1) at ~0.15 x the rate scale, and the escape necks off centre at 0.6 R from
the equator, particle 32 of 46 between the equator and the clamp); each trajectory takes ~1 s.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ringchain_ida.experiments.dynamics import leading_mode, prepare
from ringchain_ida.model import make_model
from ringchain_ida.model.dofs import DofMap
from ringchain_ida.model.planar import self_intersection
from ringchain_ida.model.problem import Constraints, Contact, Problem
from ringchain_ida.solvers import contacts
from ringchain_ida.solvers.relax import relax
from ringchain_ida.solvers.stability import label
from ringchain_ida.solvers.steady import SteadySolver

N = 248
PHI = 1.9
TWIST = make_model("twist", N=N, K=64.0, P=0.01, K_prime=64.0)
R = TWIST.length_scale


@pytest.fixture(scope="module")
def symmetric_state():
    """The open, mirror-symmetric twist state at phi0 = 1.9 (quarter unknowns)."""
    return prepare(TWIST, "phi0", PHI, SteadySolver(), "quarter", step=0.1)


@pytest.fixture(scope="module")
def perturbed(symmetric_state):
    """That state displaced by 1e-3 R along its leading full-space eigenmode, and the full-space constraints."""
    st = symmetric_state
    m = TWIST.with_(phi0=PHI)
    v, rate, sector = leading_mode(m, st.r, st.problem.constraints)
    c = st.problem.constraints.with_(symmetry="none")
    return m, st.r + 1e-3 * R * v, c, rate


def axis_distance(r: np.ndarray, constraints: Constraints) -> float:
    """The distance of the unclamped chain (particles and bonds) from the y axis."""
    mask, _ = TWIST.pins(constraints.with_(contacts=(), hold=False))
    free = ~(mask[:, 0] & mask[:, 2])
    a = np.flatnonzero(free | np.roll(free, -1))  # bonds a -> a + 1 with a free end
    p, q = r[a][:, [0, 2]], r[(a + 1) % N][:, [0, 2]]
    d = q - p
    s = np.clip(-np.einsum("ij,ij->i", p, d) / np.maximum(np.einsum("ij,ij->i", d, d), 1e-300), 0.0, 1.0)
    return float(np.hypot(*(p + s[:, None] * d).T).min())


def test_escape_declares_contacts_only_on_the_axis_and_keeps_the_winding(perturbed):
    m, r0, c, rate = perturbed
    assert rate > 0.1 * m.rate_scale  # the symmetric state is unstable in the full space
    w0 = m.winding(r0, c)
    log = []

    def run(problem, r):
        windings = []

        def obs(t, y):
            windings.append(m.winding(problem.full(y), problem.constraints))

        rr = relax(problem, problem.free(r), tol=1e-9, t_max=1e7, observer=obs)
        end = problem.full(rr.y)
        log.append((rr.status, axis_distance(end, problem.constraints), np.array(windings)))
        return rr.status, end

    status, problem, r = contacts.follow(m, r0, c, run)
    assert status == "steady"
    kinds = [str(s) for s, _, _ in log[:-1]]
    assert kinds.count("contact") == 2 and kinds.count("slide") == 2  # one neck per arc
    for s, dist, _ in log[:-1]:
        if str(s) == "contact":  # declared only where the chain reaches the axis
            assert dist <= 1e-6 * R
    for s, _, ws in log:  # at every accepted step of every segment (but the located crossing that ends one)
        ws = ws[:-1] if str(s) == "contact" else ws
        assert ws.size == 0 or np.abs(ws - w0).max() < 1e-9
    # the end: two site holds off centre, on the axis exactly; no bond passes through it
    holds = problem.constraints.contacts
    assert [h.kind for h in holds] == ["site", "site"]
    for h in holds:
        assert r[h.sites[0], 0] == 0.0 and r[h.sites[0], 2] == 0.0
        assert 0.4 * R < abs(r[h.sites[0], 1]) < 0.8 * R
    assert np.allclose(m.winding(r, problem.constraints), w0, atol=1e-9)
    assert np.allclose(w0, [2 * PHI, -2 * PHI])


def test_full_space_steady_solve_without_spurious_contact(perturbed):
    m, r0, c, _ = perturbed
    st = SteadySolver(symmetry="none").solve(m, r0, c)
    stages = [s["stage"] for s in st.stages]
    assert "unstable" in stages  # Newton first returned to the symmetric saddle, rejected
    assert stages.count("contact") == 2 and stages.count("slide") == 2
    assert st.residual <= 1e-10 and st.held
    assert label(st.problem, st.r).stable
    necks = m.neck_positions(st.r, st.problem.constraints)
    assert len(necks) == 2 and min(abs(y) for y in necks) > 0.4 * R
    assert st.X > 0.05 * R  # the central neck never closes
    assert np.allclose(m.winding(st.r, st.problem.constraints), [2 * PHI, -2 * PHI], atol=1e-9)


def test_rates_of_the_degenerate_twist_sectors(symmetric_state):
    lab = label(symmetric_state.problem, symmetric_state.r, full_space=True)
    assert set(lab.sectors) == {(-1, 1), (-1, -1)}  # the clamps decouple the two arcs: degenerate
    assert lab.leading_full == pytest.approx(0.149 * TWIST.rate_scale, rel=0.02)


@pytest.fixture(scope="module")
def necked(perturbed):
    """The escaped state at phi0 = 1.9: two site holds off the forced pair (full space)."""
    m, r0, c, _ = perturbed
    return SteadySolver(symmetry="none").solve(m, r0, c)


def _release_force(st) -> float:
    t = contacts.Tracker(st.problem, st.r)
    _, rel, _, _ = t.parts(st.problem.free(st.r))
    return float(rel.max())


def test_held_particle_on_both_sides_of_its_release_threshold(necked):
    from scipy.optimize import brentq

    solver = SteadySolver(symmetry="none")
    c = necked.problem.constraints
    assert all(h.kind == "site" and h.sites[0] not in (0, N // 2) for h in c.contacts)

    def force(phi):  # the held state at phi (Newton from the necked one) and its largest release force
        return _release_force(solver.polish_only(TWIST.with_(phi0=phi), necked.r, c))

    assert force(PHI) < 0
    thr = brentq(force, 1.3, PHI, xtol=1e-10)
    assert 1.55 < thr < 1.6  # near pi/2, like the symmetric neck's release
    above = solver.solve(TWIST.with_(phi0=thr + 0.005), necked.r, c)
    assert [h.sites for h in above.problem.constraints.contacts] == [h.sites for h in c.contacts]
    sites = {h.sites[0] for h in c.contacts}
    below = solver.solve(TWIST.with_(phi0=thr - 0.005), above.r, above.problem.constraints)
    stages = [s["stage"] for s in below.stages]
    assert stages[:4] == ["relax", "release", "relax", "release"]  # released by their own outward force ...
    held = below.problem.constraints.contacts
    assert not any(h.kind == "site" for h in held)
    # ... into the sector that keeps the winding: the chain swings onto the axis at the next bond and is
    # held there by the bond's link (the reaction still pushes it out), never passing through
    assert held and all(h.kind == "bond" and set(h.sites) & sites for h in held)
    phi = thr - 0.005
    assert np.allclose(TWIST.winding(below.r, below.problem.constraints), [2 * phi, -2 * phi], atol=1e-9)
    free = solver.solve(TWIST.with_(phi0=thr - 0.02), below.r, below.problem.constraints)
    assert not free.held  # lower still the bond holds end too: the neck opens
    phi = thr - 0.02
    assert np.allclose(TWIST.winding(free.r, free.problem.constraints), [2 * phi, -2 * phi], atol=1e-9)


def test_link_jacobian_matches_finite_differences():
    m = make_model("twist", N=64, K=64.0, P=0.01, K_prime=64.0, phi0=1.2)
    rng = np.random.default_rng(5)
    ref = m.reference_model().initial_state()
    r = ref + 0.02 * m.length_scale * rng.standard_normal(ref.shape)
    for sym in ("none", "quarter"):
        holds = (Contact("bond", (9, 10), 1.0), Contact("site", (5,), 0.0))
        c = Constraints(symmetry=sym, clamp_ref=ref, contacts=holds)
        p = Problem(m, c)
        y = p.free(contacts.snap(p, r))
        assert abs(p.link_values(y)).max() < 1e-12 * m.length_scale**2
        J = p.jac_matrix(y).toarray()
        h = 1e-6 * m.length_scale
        fd = np.stack([(p.rhs(y + h * e) - p.rhs(y - h * e)) / (2 * h) for e in np.eye(y.size)], axis=1)
        assert np.abs(J - fd).max() < 1e-6 * np.abs(J).max()


def test_shared_coordinates_move_with_the_mean_force():
    m = make_model("planar", N=64, K=64.0, P=0.01, F=0.3)
    c = Constraints(symmetry="none", hold=True)
    d = DofMap.build(m, "none", *m.pins(c), shares=m.shares(c))
    r = m.initial_state()
    r[32, :2] = r[0, :2] = (0.1, 0.02)
    y = d.free(r)
    assert np.array_equal(d.full(y)[32], d.full(y)[0])
    f = m.forces(d.full(y))
    k = np.flatnonzero(d.rows == 0)[0]
    assert d.reduce_forces(f)[k] == pytest.approx(0.5 * (f[0, 0] + f[32, 0]))


# --- the planar ring --------------------------------------------------------------------


def test_self_intersection_is_found_and_named():
    th = np.linspace(0.0, 2.0 * np.pi, 400, endpoint=False)
    circle = np.stack([np.cos(th), np.sin(th), 0 * th], axis=1)
    assert self_intersection(circle) is None
    t8 = th + np.pi / 400  # a figure eight crossing itself at the origin, in the middle of two bonds
    eight = np.stack([np.sin(2 * t8), np.sin(t8), 0 * t8], axis=1)
    a, b = self_intersection(eight)
    assert (a, b) == (199, 399)  # bonds (200, 201) and (400, 1)
    m = make_model("planar", N=400, K=64.0, P=0.01)
    problem = Problem(m, Constraints(symmetry="none"))
    with pytest.raises(contacts.TopologyError, match=r"the ring crosses itself: bond \(\d+, \d+\) crosses bond"):
        relax(problem, problem.free(eight * m.length_scale), tol=1e-9)


def test_planar_pair_passes_far_apart_and_the_ring_stays_simple():
    m = make_model("planar", N=N, K=64.0, P=0.01, K_prime=64.0)
    F = 0.3
    st = prepare(m, "F", F, SteadySolver(), "quarter", step=0.1)
    v, rate, sector = leading_mode(m.with_(F=F), st.r, st.problem.constraints)
    assert sector == (-1, -1) and rate > 0
    c = st.problem.constraints.with_(symmetry="none")
    out = SteadySolver(symmetry="none").solve(m.with_(F=F), st.r + 1e-3 * R * v, c)
    assert not out.held  # the pair's x-gap closed 0.3 R apart in y: a pass, not a contact
    assert out.r[0, 0] < out.r[N // 2, 0]  # the ring turned: the force now stretches it
    assert self_intersection(out.r) is None


def test_planar_pair_meets_and_is_glued_off_the_mirrors():
    m = make_model("planar", N=N, K=64.0, P=0.01, F=0.5)  # past the fold (0.42 at N = 248)
    st = prepare(m, "F", 0.3, SteadySolver(), "half", step=0.1)
    out = SteadySolver(symmetry="half").solve(m, st.r, st.problem.constraints)
    assert out.held and out.problem.dofs.share_k.size == 1
    assert out.r[0, 0] == out.r[N // 2, 0] and out.r[0, 1] == out.r[N // 2, 1] == 0.0
    assert math.isfinite(out.residual) and out.residual <= 1e-10


def _segment_distance_brute(p: np.ndarray, a: int, b: int, k: int = 400) -> float:
    s = np.linspace(0.0, 1.0, k)[:, None]
    N = p.shape[0]
    A = p[a] + s * (p[(a + 1) % N] - p[a])
    B = p[b] + s * (p[(b + 1) % N] - p[b])
    return float(np.min(np.linalg.norm(A[:, None, :] - B[None, :, :], axis=2)))


def test_bond_clearance_is_the_nearest_non_adjacent_bonds_distance():
    from ringchain_ida.model.planar import bond_clearance

    rng = np.random.default_rng(3)
    N = 40
    th = np.linspace(0.0, 2.0 * np.pi, N, endpoint=False)
    rad = 1.0 + 0.25 * np.cos(2 * th) + 0.02 * rng.standard_normal(N)  # a pinched, simple ring
    p = np.stack([rad * np.cos(th), 0.35 * rad * np.sin(th)], axis=1)
    brute = min(
        _segment_distance_brute(p, a, b) for a in range(N) for b in range(a + 2, N) if not (a == 0 and b == N - 1)
    )
    c = bond_clearance(p)
    assert c <= brute + 1e-12  # a lower bound ...
    assert c >= brute - 5e-3 * brute  # ... and the distance itself (the brute force samples 400 points a bond)


def test_topology_check_skips_only_what_cannot_cross(monkeypatch):
    """Along a trajectory the full check runs only once a particle has moved half the bond clearance away
    from the last state known simple; a crossing is still found."""
    from ringchain_ida.model import planar

    calls = []
    full = planar.self_intersection
    monkeypatch.setattr(planar, "self_intersection", lambda r: calls.append(1) or full(r))
    m = make_model("planar", N=400, K=64.0, P=0.01)
    geo = m.contact_geometry(Constraints(symmetry="none"))
    th = np.linspace(0.0, 2.0 * np.pi, 400, endpoint=False)
    circle = np.stack([np.cos(th), np.sin(th), 0 * th], axis=1)
    assert geo.topology_error(circle) is None and len(calls) == 1
    c = planar.bond_clearance(circle[:, :2])
    nudged = circle.copy()
    nudged[7, :2] += 0.49 * c / np.sqrt(2.0)  # moved less than c / 2: cannot cross
    assert geo.topology_error(nudged) is None and len(calls) == 1
    t8 = th + np.pi / 400
    eight = np.stack([np.sin(2 * t8), np.sin(t8), 0 * t8], axis=1)  # far away, and crossing itself
    assert "crosses itself" in geo.topology_error(eight) and len(calls) == 2
    nudged[7, :2] += 0.02 * c  # now beyond c / 2 of the simple circle: checked again
    assert geo.topology_error(nudged) is None and len(calls) == 3
    # that clearance saved one check only: no new one is computed (it costs about two), so the next state is
    # checked in full; after CLEARANCE_RETRY such checks a clearance is tried again and skips again
    clear = planar.bond_clearance
    tries = []
    monkeypatch.setattr(planar, "bond_clearance", lambda p: tries.append(1) or clear(p))
    for k in range(planar.CLEARANCE_RETRY):
        assert geo.topology_error(circle) is None and len(calls) == 4 + k
    assert tries == [1]
    assert geo.topology_error(nudged * 0 + circle) is None and len(calls) == 3 + planar.CLEARANCE_RETRY
