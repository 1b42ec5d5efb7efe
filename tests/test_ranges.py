"""Ranges in natural units, folds bracketed and confirmed, and null results with reasons (fast, small N)."""

from __future__ import annotations

import json

import pytest
import yaml

from ringchain_ida.experiments import fixed_x as fx
from ringchain_ida.experiments.base import ExperimentAborted
from ringchain_ida.experiments.studies import fixed_x_study, sweep_study
from ringchain_ida.model import make_model
from ringchain_ida.runner.checks import FAIL, NOT_APPLICABLE, PASS, evaluate, null_reason, nulls
from ringchain_ida.runner.cli import main
from ringchain_ida.runner.config import validate
from ringchain_ida.runner.execute import run_config
from ringchain_ida.solvers.steady import SteadySolver

SOLVER = SteadySolver()


@pytest.fixture(scope="module")
def planar():
    return make_model("planar", N=96, K=64.0, P=0.01)


@pytest.fixture(scope="module")
def default_fold(planar):
    """The fold of F at N = 96 with the default scan (0.005 X0 .. 0.98 X0)."""
    return fixed_x_study(planar, "F", [], None, None, 30, SOLVER, "quarter", labels=False).results


def test_default_fold_is_bracketed_and_confirmed(default_fold) -> None:
    r = default_fold
    assert r["fold_confirmed_by"] == "continuation" and r["subcritical"] is True
    conf = r["fold_confirmation"]
    assert abs(conf["difference"]) <= conf["tolerance"] and conf["tolerance"] == pytest.approx(1e-6 * r["fold_F"])
    (lo, hi), (p_lo, p_hi) = r["fold_bracket"]["X"], r["fold_bracket"]["F"]
    assert lo < r["fold_X"] < hi and max(p_lo, p_hi) <= r["fold_F"]
    assert r["fold_stationarity_residual"] < 1e-9 and "nulls" not in r


def test_scan_below_the_fold_extends_until_it_brackets_it(planar, default_fold) -> None:
    """fig6 at N = 2000 with X_max = 2.1: the scan ended below the fold's X; now it extends towards X0."""
    X_f = default_fold["fold_X"]
    r = fixed_x_study(planar, "F", [], 0.1 * X_f, 0.6 * X_f, 12, SOLVER, "quarter", labels=False).results
    assert r["fold_scan"]["extended"] >= 1 and r["fold_scan"]["X_range"][1] > X_f
    assert r["fold_F"] == pytest.approx(default_fold["fold_F"], rel=1e-9)
    assert r["subcritical"] is True and r["fold_confirmed_by"] == "continuation"


def test_scan_above_the_fold_is_bracketed_by_the_release_point(planar, default_fold) -> None:
    X_f = default_fold["fold_X"]
    r = fixed_x_study(planar, "F", [], 2.0 * X_f, 6.0 * X_f, 8, SOLVER, "quarter", labels=False).results
    assert r["fold_F"] == pytest.approx(default_fold["fold_F"], rel=1e-9)
    assert r["fold_bracket"]["X"][0] == 0.0  # the held state at X = 0 (the release point) bounds it


def test_x_in_units_of_x0(planar, default_fold) -> None:
    r = fixed_x_study(planar, "F", [], 0.005, 0.98, 30, SOLVER, "quarter", labels=False, X_unit="X0").results
    assert r["fold_F"] == default_fold["fold_F"] and r["X0"] == pytest.approx(planar.circle_radius, rel=1e-9)


def test_unconverged_points_next_to_the_maximum_make_the_fold_null(planar, default_fold, monkeypatch) -> None:
    """fig7 at P = 0.02: a maximum next to a gap of unconverged points was refined as a fold."""
    X_f = default_fold["fold_X"]
    real = fx.FixedXScanner.p_star

    def gappy(self, X, bracket, guess=None):
        return float("nan") if 0.5 * X_f < X < 1.5 * X_f else real(self, X, bracket, guess)

    monkeypatch.setattr(fx.FixedXScanner, "p_star", gappy)
    r = fixed_x_study(planar, "F", [], None, None, 30, SOLVER, "quarter", labels=False).results
    for k in ("fold_F", "fold_X", "subcritical", "hysteresis_width"):
        assert r[k] is None and r["nulls"][k], k
    assert "next to unconverged branch points" in r["nulls"]["fold_F"]
    assert r["branch_unconverged_X"]


def test_a_fold_the_continuation_contradicts_aborts_the_run(planar, monkeypatch) -> None:
    real = fx.pseudo_arclength

    def shifted(*a, **k):
        br = real(*a, **k)
        for f in br.folds:
            f.p *= 1 + 1e-4
        return br

    monkeypatch.setattr(fx, "pseudo_arclength", shifted)
    with pytest.raises(ExperimentAborted, match="differ by .* more than the tolerance"):
        fixed_x_study(planar, "F", [], None, None, 20, SOLVER, "quarter", labels=False)


def test_supercritical_branch_has_no_fold_but_a_computed_subcritical_false() -> None:
    m = make_model("planar", N=96, K=64.0, P=0.01, K_prime=16 * 64.0)  # hysteresis closes at K' ~ 8.7 K
    r = fixed_x_study(m, "F", [], None, None, 30, SOLVER, "quarter", labels=False).results
    assert r["subcritical"] is False and r["fold_F"] is None
    assert "supercritical" in r["nulls"]["fold_F"] and r["hysteresis_width"] is None
    assert r["contact_slope"] < 0 and r["release_F"] is not None


def test_fixed_x_states_that_are_not_steady_states_give_no_fold() -> None:
    """Integer clamps break the mirror symmetry: the fixed-X pins then hold the pair against a force."""
    m = make_model("twist", N=96, K=64.0, P=0.01, clamp_rule="integer")
    r = fixed_x_study(m, "phi0", [], None, None, 16, SteadySolver(symmetry="none"), "none", labels=False).results
    assert r["fold_phi0"] is None and "not steady states" in r["nulls"]["fold_phi0"]
    assert r["release_phi0"] is None and "not a steady state" in r["nulls"]["release_phi0"]
    assert r["fold_stationarity_residual"] > 1e-3


def test_sweep_starting_beyond_the_fold_reports_nulls(planar, default_fold) -> None:
    F = 1.2 * default_fold["fold_F"]
    r = sweep_study(planar, "F", F, F + 0.02, 0.01, None, SOLVER, "quarter").results
    for k in ("X_zero_F", "upper_critical_F", "r_before_split"):
        assert r[k] is None and "starts beyond the fold" in r["nulls"][k], k


def test_nulls_are_listed_with_their_reasons() -> None:
    res = {
        "a": None,
        "b": {"c": [1.0, None], "nulls": {"c.1": "why c"}},
        "d": float("nan"),
        "nulls": {"a": "why a"},
        "e": {"f": None},
    }
    assert nulls(res) == [("a", "why a"), ("b.c.1", "why c"), ("d", "no reason given"), ("e.f", "no reason given")]
    assert null_reason(res, "b.c.1") == "why c" and null_reason(res, "a") == "why a"


def _config(expect: list[dict], model: dict | None = None) -> object:
    return validate(
        {
            "name": "t",
            "model": model or {"N": 1000, "K": 64, "P": 0.01},
            "panels": [{"kind": "radius_vs_P", "id": "r", "P": [1.0]}],
            "expect": expect,
        }
    )


def test_a_check_against_a_null_fails_with_its_reason() -> None:
    c = _config(
        [
            {"quantity": "fold_F", "value": 1.0, "tol": 1.0, "source": "s", "deviation": "known"},
            {"quantity": "x", "value": "fold_F", "tol": 1.0, "source": "s"},
        ]
    )
    rows = evaluate(c, {"fold_F": None, "x": 1.0, "nulls": {"fold_F": "no maximum bracketed"}})
    assert [r["status"] for r in rows] == [FAIL, FAIL]
    assert all("no maximum bracketed" in r["note"] for r in rows)


def test_applies_at_and_tol_unit() -> None:
    e = {
        "quantity": "x",
        "value": 1.685,
        "tol": 0.005,
        "source": "paper",
        "applies_at": {"N": 1000, "P": 0.01, "K_prime/K": 0},
    }
    res = {"x": 1.687}
    assert evaluate(_config([e]), res)[0]["status"] == PASS
    assert evaluate(_config([e], {"N": 1000, "K": 128, "P": 0.01}), res)[0]["status"] == PASS  # F invariant in K
    for model in (
        {"N": 2000, "K": 64, "P": 0.01},
        {"N": 1000, "K": 64, "P": 0.02},
        {"N": 1000, "K": 64, "P": 0.01, "K_prime": 64},
    ):
        row = evaluate(_config([e], model), res)[0]
        assert row["status"] == NOT_APPLICABLE and "holds at" in row["note"]
    t = {"quantity": "x", "value": 1.685, "tol": 0.0015, "tol_unit": "F", "source": "one step"}
    row = evaluate(_config([t]), res)[0]  # 0.0015 force scales = 0.00239 > 0.002
    assert row["status"] == PASS and row["tol"] == pytest.approx(0.0015 * 1.5915546669, rel=1e-9)
    t["tol"] = 0.001  # 0.00159 < 0.002
    assert evaluate(_config([t]), res)[0]["status"] == FAIL


def _sweep_config(units: str, start: float, stop: float, step: float, N: int = 64) -> dict:
    return {
        "name": "s",
        "units": units,
        "model": {"N": N, "K": 64, "P": 0.01},
        "panels": [{"kind": "sweep", "id": "sw", "parameter": "F", "start": start, "stop": stop, "step": step}],
    }


def test_natural_and_absolute_units_give_the_same_sweep() -> None:
    Fs = make_model("planar", N=64).force_scale
    nat = run_config(validate(_sweep_config("natural", 0.9, 1.0, 0.05))).results
    ab = run_config(validate(_sweep_config("absolute", 0.9 * Fs, 1.0 * Fs, 0.05 * Fs))).results
    assert list(nat["X_up"]) == ["0.9", "0.95", "1"]  # keyed in the panel's units
    assert [ab["X_up"][k] for k in ab["X_up"]] == pytest.approx(list(nat["X_up"].values()), rel=1e-9)


def test_panel_overrides_scale_in_natural_units() -> None:
    c = validate(
        {
            "name": "o",
            "model": {"N": 64, "K": 32, "P": 0.02},
            "panels": [
                {"kind": "profiles", "id": "p", "parameter": "F", "values": [0.0], "model": {"K_prime": 2, "P": 0.5}}
            ],
        }
    )
    m = c.panel_model(c.panels[0])
    assert m.K_prime == 64 and m.P == 0.01
    c.panels[0].units = "absolute"
    assert c.panel_model(c.panels[0]).K_prime == 2


def test_units_fold_needs_a_driven_parameter() -> None:
    from ringchain_ida.runner.config import ConfigError

    bad = {
        "name": "b",
        "model": {"N": 64},
        "panels": [{"kind": "critical_vs", "id": "c", "parameter": "P", "values": [1.0], "units": "fold"}],
    }
    with pytest.raises(ConfigError, match="fold"):
        validate(bad)


def test_run_names_each_null_on_stderr(tmp_path, capsys) -> None:
    cfg = _sweep_config("natural", 1.3, 1.32, 0.01)  # beyond the fold (~1.07 force scales at N = 64)
    cfg["expect"] = [{"quantity": "X_zero_F", "value": 1.0, "tol": 1.0, "source": "s"}]
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(cfg))
    assert main(["run", str(path), "--out", str(tmp_path), "--quiet"]) == 0
    err = capsys.readouterr().err
    line = next(x for x in err.splitlines() if x.startswith("null: X_zero_F: "))
    assert "starts beyond the fold" in line
    summary = json.loads((tmp_path / "s" / "summary.json").read_text())
    assert summary["results"]["X_zero_F"] is None and summary["checks"][0]["status"] == FAIL
    assert main(["check", str(path), "--out", str(tmp_path), "--quiet"]) == 1


def test_fold_disagreement_exits_1(tmp_path, monkeypatch, capsys) -> None:
    real = fx.pseudo_arclength

    def shifted(*a, **k):
        br = real(*a, **k)
        for f in br.folds:
            f.p += 0.01
        return br

    monkeypatch.setattr(fx, "pseudo_arclength", shifted)
    path = tmp_path / "f.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "name": "f",
                "model": {"N": 64},
                "panels": [{"kind": "fixed_x", "id": "x", "parameter": "F", "X_points": 12}],
            }
        )
    )
    assert main(["run", str(path), "--out", str(tmp_path), "--quiet"]) == 1
    assert "more than the tolerance" in capsys.readouterr().err
