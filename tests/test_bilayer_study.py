"""The bilayer study (docs/bilayer.md, README "The bilayer ring chain"): fast checks at N <= 200.

* The fixed-X scanner uses the affine shortcut v(X, p) = v(X, 0) + p dv/dp only where dG/dp lives on
  pinned coordinates (the single chain's F); the bilayer's F acts on the outer pair while the inner
  pair is pinned, so its release is a root in F per X and must equal the continuation's release.
"""

from __future__ import annotations

import numpy as np
import pytest

from ringchain_ida.experiments.fixed_x import FixedXScanner
from ringchain_ida.experiments.states import start_state
from ringchain_ida.experiments.studies import continuation_study, fixed_x_study
from ringchain_ida.model import make_model, ring_chain
from ringchain_ida.solvers.steady import SteadySolver

SMOKE = dict(N=128, K=64.0, P=0.01, K_h=64.0, h=0.02)


@pytest.fixture(scope="module")
def solver() -> SteadySolver:
    return SteadySolver()


# --- the fixed-X condition -------------------------------------------------------------


def test_fixed_x_shortcut_only_where_the_parameter_acts_on_pinned_coordinates(solver):
    chain = ring_chain(N=64, K=64.0, P=0.01)
    bil = make_model("bilayer", **{**SMOKE, "N": 64, "h": 0.005})
    for model, expect in ((chain, True), (bil, False)):
        r0, c = start_state(model, solver, "quarter")
        assert FixedXScanner(model, "F", c, solver, r0).shortcut is expect
        assert not FixedXScanner(model, "phi0", c, solver, r0).shortcut


def test_bilayer_fixed_x_release_equals_continuation(solver):
    """N = 128, K = 64, P = 0.01, K_h = 64, h = 0.02 (the smoke test): before the fix the fixed-X release
    was 0.24798 (the shortcut v(X, 0) - F), the continuation's 0.25420; now both agree to ~1e-12."""
    model = make_model("bilayer", **SMOKE)
    fx = fixed_x_study(model, "F", [], None, None, 11, solver, "quarter", fold=False, labels=False).results
    co = continuation_study(model, "F", solver, "quarter").results
    assert fx["release_F"] == pytest.approx(co["release_F"], rel=1e-9, abs=0.0)
    assert fx["release_F"] == pytest.approx(0.254202010089, rel=1e-9)


def test_single_chain_fixed_x_release_unchanged(solver):
    """The single chain keeps the shortcut: its release is the closed form P (cot(2 pi/N) + 1) (Eq. 5)."""
    model = ring_chain(N=128, K=64.0, P=0.01)
    fx = fixed_x_study(model, "F", [], None, None, 11, solver, "quarter", fold=False, labels=False).results
    assert fx["release_F"] == pytest.approx(0.01 * (1.0 / np.tan(2 * np.pi / 128) + 1.0), rel=1e-9)
    assert fx["release_F"] == pytest.approx(fx["release_theory"], rel=1e-9)


def test_bilayer_config_keeps_its_twist_parameter():
    """``twist`` is a parameter of the bilayer (not the legacy ``twist: true`` = ``kind: twist``)."""
    from ringchain_ida.runner.schema import Config

    panel = dict(id="p", kind="continuation", parameter="F")
    cfg = Config(
        name="b",
        model=dict(kind="bilayer", N=64, h=0.005, twist=False),
        panels=[panel, {**panel, "id": "q", "model": {"twist": True, "K_prime": 64.0}}],
    )
    assert cfg.panel_model(cfg.panels[0]).kind == "bilayer" and not cfg.panel_model(cfg.panels[0]).twist
    assert cfg.panel_model(cfg.panels[1]).kind == "bilayer" and cfg.panel_model(cfg.panels[1]).twist
    legacy = Config(name="c", model=dict(N=64, twist=True), panels=[panel])
    assert legacy.model.kind == "twist"


# --- the single chain's bending term ---------------------------------------------------------


def _fd(model, r: np.ndarray, h: float) -> np.ndarray:
    cols = []
    for j in range(r.size):
        e = np.zeros(r.size)
        e[j] = h
        e = e.reshape(r.shape)
        cols.append(((model.forces(r + e) - model.forces(r - e)) / (2 * h)).ravel())
    return np.stack(cols, axis=1)


@pytest.mark.parametrize("twist", [False, True])
def test_chain_bending_jacobian_matches_fd(twist, rng):
    """All terms with bending (5-slot stencil): the FD error of an exact Jacobian (~1e-9 at h = 1e-6) and
    the h^2 truncation of the nonlinear pressure term (e(1e-2)/e(1e-3) ~ 100)."""
    from ringchain_ida.model.dofs import full_jacobian

    N = 64
    model = ring_chain(N=N, K=1.0, P=0.5, K_prime=3.0, F=0.3, kappa=0.02, twist=twist)
    r = model.initial_state() + 0.05 * rng.standard_normal((N, 3))
    r[:, 2] += 0.5
    J = full_jacobian(model, r).toarray()
    err = {h: np.abs(_fd(model, r, h) - J).max() / np.abs(J).max() for h in (1e-6, 1e-2, 1e-3)}
    assert err[1e-6] < 1e-7
    assert 70.0 < err[1e-2] / err[1e-3] < 130.0
    assert model.neighbours().shape == (5, N) and model.jacobian_blocks(r).shape == (5, N, 3, 3)
    rows = np.array([0, 3, N // 2, N - 1])
    assert np.array_equal(model.forces(r, rows), model.forces(r)[rows])
    assert np.array_equal(model.jacobian_blocks(r, rows), model.jacobian_blocks(r)[:, rows])


def test_chain_without_bending_is_unchanged(rng):
    """kappa = 0: the 3-slot stencil, the structure key of before, and forces without a bending term."""
    N = 64
    plain, bent = ring_chain(N=N, K=1.0, P=0.5), ring_chain(N=N, K=1.0, P=0.5, kappa=0.01)
    assert plain.neighbours().shape == (3, N) and plain.bending_modulus is None
    assert plain.structure_key() != bent.structure_key()
    assert plain.circle_radius == 0.5 / (4 * np.sin(np.pi / N) ** 2)
    r = plain.initial_state() + 0.05 * rng.standard_normal((N, 3))
    from ringchain_ida.model.bending import bending_forces

    assert np.abs(bent.forces(r) - plain.forces(r) - bending_forces(r, 0.01, bent.bond_ref)).max() < 1e-15


def test_chain_bending_circle_band_and_modes():
    """The circle of radius P / (4 K s^2 + 16 kappa s^4 / a0^3) is an exact equilibrium; the 3N x 3N Jacobian
    has band 14 in the interleaved order (m +/- 2 are up to 4 positions away: 3 x 4 + 2); the spectrum at the
    circle equals the exact 2 x 2 mode matrix of ``bending.ring_mode_matrix``."""
    from ringchain_ida.model.dofs import full_jacobian
    from ringchain_ida.model.modes import static_mode_stiffness

    N = 128
    model = ring_chain(N=N, K=2.0, P=1.0, kappa=0.0)
    model = model.with_(kappa=0.01 * model.bending_scale)
    r = model.initial_state()
    assert np.abs(model.forces(r)).max() / model.force_scale < 1e-12
    assert model.bond_ref == pytest.approx(2 * (1.0 / (8 * np.sin(np.pi / N) ** 2)) * np.sin(np.pi / N))
    J = full_jacobian(model, r).tocoo()
    pos = model.band_position()
    unknown = (3 * pos[:, None] + np.arange(3)[None, :]).ravel()
    assert np.abs(unknown[J.row] - unknown[J.col]).max() == 14
    q = np.arange(2, 21)
    th = model.circle_mode_theory(q, model.bending_modulus)
    assert np.abs(static_mode_stiffness(model.circle_modes(r, q)) / th["static"] - 1).max() < 1e-10


# --- the shape-mode spectrum (kappa_eff) ------------------------------------------------------


@pytest.mark.parametrize("K_h", [1.0, 100.0])
def test_mode_spectrum_kappa_eff_matches_the_formula(K_h):
    """``spectra.mode_spectrum`` (N = 128, h = 2 a): kappa fitted to the static stiffness of q = 8..20 within 2 %
    of K a h^2 / 2 (measured -1.0 % and +0.5 %; the ring's O(1/q^2) correction, 1/8^2 = 1.6 %), while the
    slowest rate at q = 20 moves < 1 % (K_h = 100 K) from the thin bilayer's where the static stiffness
    doubles; the single chain with kappa = kappa_eff: exact, and its rates do show the bending."""
    from ringchain_ida.experiments.spectra import mode_spectrum

    N, K, P = 128, 1.0, 1.0
    s = np.sin(np.pi / N)
    a = 2 * (P / (8 * K * s * s)) * s
    model = make_model("bilayer", N=N, K=K, P=P, K_h=K_h, h=2 * a)
    res = mode_spectrum(model).results
    assert res["kappa_eff_theory"] == pytest.approx(0.5 * K * a * (2 * a) ** 2)
    assert abs(res["kappa_eff_relative_error"]) < 0.02
    if K_h == 100.0:
        assert res["rate_shift_at_q_max"] < 0.01 and res["static_shift_at_q_max"] > 1.0
    chain = ring_chain(N=N, K=2 * K, P=P, kappa=model.kappa_eff)
    rc = mode_spectrum(chain).results
    assert abs(rc["kappa_eff_relative_error"]) < 1e-9
    assert rc["rate_shift_at_q_max"] > 0.5 * rc["static_shift_at_q_max"]


def test_panel_may_switch_the_model_kind():
    """A panel's ``model: {kind: planar, ...}`` in a bilayer config: the shared parameters carry over."""
    from ringchain_ida.runner.schema import Config

    cfg = Config(
        name="b",
        model=dict(kind="bilayer", N=64, K=32.0, h=0.005),
        panels=[dict(id="p", kind="mode_spectrum", model=dict(kind="planar", K=64.0, kappa=1e-4))],
    )
    m = cfg.panel_model(cfg.panels[0])
    assert m.kind == "planar" and m.N == 64 and m.K == 64.0 and m.kappa == 1e-4


# --- the thin limit and the equivalent single chain (N = 200) ----------------------------------


N_THIN = 200
R_THIN = 0.01 / (4 * 64 * np.sin(np.pi / N_THIN) ** 2)  # the single chain's (K = 64) = the bilayer's mid radius


@pytest.fixture(scope="module")
def thin_rows(solver):
    """Bilayer (K = 32 per leaflet, K_h = 8) at h = 0.1 R and 0.07 R, the single chain with 2K and with the
    equivalent bending term kappa = kappa_eff, and that chain's p*(X = h/2) (the contact of the mid-surface).

    The bilayer's fold and release from the continuation of its branch from F = 0 (its first fold on the
    open segment): at N = 200 the fixed-X study's fold confirmation stops short of it (a null)."""
    from ringchain_ida.experiments.studies import critical_point

    out = {"chain": critical_point(ring_chain(N=N_THIN, K=64.0, P=0.01), "K_prime", 0.0, "F", solver, "quarter")}
    for hr in (0.1, 0.07):
        b = make_model("bilayer", N=N_THIN, K=32.0, P=0.01, K_h=8.0, h=hr * R_THIN)
        c = ring_chain(N=N_THIN, K=64.0, P=0.01, kappa=b.kappa_eff)
        r0, cc = start_state(c, solver, "quarter")
        co = continuation_study(b, "F", solver, "quarter").results  # the branch from F = 0, followed
        free = [f["F"] for f in co["summary"]["folds"] if f["segment"] == "free"]
        out[hr] = {
            "bilayer": {"upper": free[0], "lower": co["release_F"]},
            "chain": critical_point(c, "kappa", c.kappa, "F", solver, "quarter"),
            "p_half": FixedXScanner(c, "F", cc, solver, r0).p_star(b.h / 2, (0.0, 2.0)),
        }
    return out


def test_thin_limit_approaches_the_single_chain(thin_rows):
    """h -> 0 (kappa_eff / (T R^2) = 0.0025 -> 0.0012): the bilayer's fold and release approach the single chain's
    with 2K (0.343188, 0.328205).  At N = 200 the neck at the fold is 3 bonds wide (X = 0.1 R), so h cannot go
    below ~2 a = 0.06 R here: the fold is within 4 % at h = 0.07 R (measured 3.2 %, 5.1 % at 0.1 R); N = 1000 in
    configs/bilayer_constriction.yaml (thin) reaches 1.4e-4 at h = 0.0125 R.  The release carries the
    thickness's first-order offset (the inner leaflets touch when the mid-surface is at X = h/2)."""
    ch = thin_rows["chain"]
    assert ch["upper"] == pytest.approx(0.3431877, rel=1e-6) and ch["lower"] == pytest.approx(0.3282052, rel=1e-6)
    dev = {hr: thin_rows[hr]["bilayer"]["upper"] / ch["upper"] - 1 for hr in (0.1, 0.07)}
    assert 0 < dev[0.07] < dev[0.1] and dev[0.07] < 0.04
    rel = {hr: thin_rows[hr]["bilayer"]["lower"] / ch["lower"] - 1 for hr in (0.1, 0.07)}
    assert 0 < rel[0.07] < rel[0.1] and rel[0.07] < 0.04


def test_bilayer_against_the_chain_with_the_equivalent_bending(thin_rows):
    """The bilayer and the single chain with kappa = kappa_eff (2K per site): the folds within 1.5 % (measured
    1.1 % and 1.0 %), the bilayer's higher (predicted: its diagonals stiffen the bonds by K_h a^2/(K d0^2) and its
    kappa scales as the stretch a/a0, the chain's fixed-a0 term as (a/a0)^3, in the contracted states); the
    bilayer's release equals the chain's stationary F at the mid-surface's contact X = h/2 within 0.5 %
    (measured 0.24 % and 0.15 %), not the chain's own release (7 %: the thickness's contact offset)."""
    for hr in (0.1, 0.07):
        row = thin_rows[hr]
        assert 0 < row["bilayer"]["upper"] / row["chain"]["upper"] - 1 < 0.015
        assert abs(row["bilayer"]["lower"] / row["p_half"] - 1) < 0.005
        assert row["bilayer"]["lower"] / row["chain"]["lower"] - 1 > 0.04


def test_bilayer_band_in_the_solvers():
    """The band the solvers use (``DofMap.bandwidths``) for the bilayer's free unknowns, symmetry 'none': 11 in the
    planar problem (x, y per site: 2 x 5 + 1), 17 with z (twist: 3 x 5 + 2), the farthest partner 5 sites away in
    the interleaved order; the single chain's are 5 and 8 (14 in 3D with the bending stencil)."""
    from ringchain_ida.model.problem import Constraints, Problem

    bil = make_model("bilayer", N=64, K=1.0, P=0.5, K_h=1.3, h=0.3)
    r = bil.initial_state()
    assert Problem(bil, Constraints(symmetry="none")).dofs.bandwidths() == (11, 11)
    tw = bil.with_(twist=True)
    assert Problem(tw, Constraints(symmetry="none", clamp_ref=r)).dofs.bandwidths() == (17, 17)
    assert Problem(ring_chain(N=64, K=1.0, P=0.5), Constraints(symmetry="none")).dofs.bandwidths() == (5, 5)
    bent = ring_chain(N=64, K=1.0, P=0.5, kappa=0.01, twist=True)
    assert Problem(bent, Constraints(symmetry="none", clamp_ref=bent.initial_state())).dofs.bandwidths() == (14, 14)


def test_bilayer_memory_benchmark_runs_quick():
    """``benchmarks/bilayer_memory.py --quick`` (N = 400, 800) runs and prints its table (no sizes checked)."""
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    res = subprocess.run(
        [sys.executable, str(root / "benchmarks" / "bilayer_memory.py"), "--quick"],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=root,
    )
    assert res.returncode == 0, res.stderr[-3000:]
    assert "tracemalloc peak" in res.stdout and "ratios N 800 / 400" in res.stdout
