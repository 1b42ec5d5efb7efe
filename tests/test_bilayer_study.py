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
    cfg = Config(name="b", model=dict(kind="bilayer", N=64, h=0.005, twist=False),
                 panels=[panel, {**panel, "id": "q", "model": {"twist": True, "K_prime": 64.0}}])
    assert cfg.panel_model(cfg.panels[0]).kind == "bilayer" and not cfg.panel_model(cfg.panels[0]).twist
    assert cfg.panel_model(cfg.panels[1]).kind == "bilayer" and cfg.panel_model(cfg.panels[1]).twist
    legacy = Config(name="c", model=dict(N=64, twist=True), panels=[panel])
    assert legacy.model.kind == "twist"
