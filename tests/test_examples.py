"""The scripts in examples/ run at small N and agree with each other and with the closed forms."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
N = "64"


def _load(name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def test_every_example_is_tested() -> None:
    assert sorted(p.stem for p in EXAMPLES.glob("*.py")) == ["fold", "steady_state", "sweep"]


def test_steady_state_and_stability(capsys) -> None:
    out = _load("steady_state").main(["--N", N])
    assert 0 < out["X"] < out["R"] and out["residual"] <= 1e-10
    assert out["symmetric"]["stable"] and not out["full"]["stable"]  # the rigid-rotation instability
    assert "neck radius X" in capsys.readouterr().out


@pytest.fixture(scope="module")
def fold() -> dict:
    return _load("fold").main(["--N", N, "--points", "20"])


def test_fold_and_release(fold) -> None:
    assert fold["F_release"] == pytest.approx(fold["release_theory"], abs=1e-8)
    assert fold["F_fold"] > fold["F_release"]  # subcritical: a hysteresis loop
    assert fold["F_fold"] >= fold["branch"][:, 1].max() - 1e-12  # the fold is the branch maximum


def test_sweep_jumps_within_one_step_of_the_exact_values(fold, capsys) -> None:
    out = _load("sweep").main(["--N", N])
    step = out["step"]
    assert out["upper_critical_F"] <= fold["F_fold"] < out["upper_critical_F"] + step
    assert out["lower_critical_F"] <= fold["F_release"] < out["lower_critical_F"] + step
    assert [j["kind"] for j in out["jumps"]] == ["contact", "release"]
    assert "contact" in capsys.readouterr().out
