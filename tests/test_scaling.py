"""The exact scaling laws, checked on every numeric result of the figure configs run off the paper.

r -> (P/K) r maps the steady states of (N, K, P, K', F, phi0) onto those of (N, cK, cP, cK', cF, phi0)
with time scaled by 1/c' (c' the factor on K): every force term is then proportional to P, so

* P -> 2P:             every F and every X doubles, every phi0 (and every rate) is unchanged;
* K, K' -> 2K, 2K':    every F (and phi0) is unchanged, every X halves, every rate doubles.

The shipped configs are in natural units (F in the force scale ~ N P / 2 pi, X in X0, K' in K), so
the SAME config run at the transformed parameters must give exactly the transformed numbers.  Each
config runs at a reduced N (where the physics of the figure is the same as at the paper's N: fig3's
curves must lie between the release and the fold, which needs N >= 400), three times: as shipped,
P doubled, K and K' doubled.  Every numeric result must map by its unit's factor (the unit of a
result is read from its key below: a key this test does not know fails it), no result may be null,
and no check may fail or be missing.  The paper's numbers are marked in the configs by the parameters
(and ratios) they hold at (``applies_at``: an F at {N, P, K'/K}, a length at {N, P/K, K'/K}, an angle at
{N, K'/K}), so at the reduced N they are 'not applicable', and a transformation that keeps a number's
invariants would keep it applicable at the paper's N.
"""

from __future__ import annotations

import math
import re
import time
from pathlib import Path

import pytest

from ringchain_ida.runner.checks import FAILING, evaluate, nulls
from ringchain_ida.runner.config import load_config
from ringchain_ida.runner.execute import run_config

CONFIGS = Path(__file__).resolve().parent.parent / "configs"

# config, reduced N (the shipped configs' figure physics holds there), slow? (fast: ~20 s together)
CASES = [
    ("fig1", 200, False),
    ("fig2", 200, True),
    ("fig3", 400, False),
    ("fig4", 200, True),
    ("fig5", 200, True),
    ("fig6", 200, True),
    ("fig7", 200, True),
    ("movie_split", 200, False),
    ("movie_neck", 200, True),
]

# unit -> (exponent of the P factor, exponent of the K factor); a result scales by c_P^a c_K^b
UNITS = {
    "force": (1, 0),
    "length": (1, -1),
    "area": (2, -2),
    "angle": (0, 0),
    "1": (0, 0),
    "force/length": (0, 1),
    "angle/length": (-1, 1),
    "rate": (0, 1),
    "time": (0, -1),
    "P": (1, 0),
    "K": (0, 1),
}

SKIP = re.compile(
    r"(^|\.)(nulls|newton_accepted|points|steps|frames|extended|refined|fold_stationarity_residual|"
    r"max_relative_error|\w*scaling_spread|residual_end|status|located|segment|kind|leg|method|"
    r"parameter|spacing|sector|sectors|iters|holds_after|holds|hold|element)(\.|$)"
)
"""Counts and solver diagnostics: not physics (they need not be invariant), or numerical noise ~1e-15."""


def unit_of(path: str, driven: str) -> str:
    """The unit of the result at ``path`` (``driven``: the panel's parameter, F or phi0)."""
    keys = [k for k in path.split(".") if not re.fullmatch(r"-?\d+(\.\d+)?(e-?\d+)?", k)]
    last = keys[-1]
    par = "force" if driven == "F" else "angle"
    if (
        last
        in (
            "X",
            "r",
            "X0",
            "fold_X",
            "half_distance",
            "X_from",
            "X_to",
            "X_before",
            "X_after",
            "r_before",
            "r_after",
            "X_start",
            "X_end",
            "r_start",
            "r_end",
            "cell_radius",
            "cell_radius_theory",
            "X_range",
            "radius",
            "radius_theory",
            "radius_continuum",
            "branch_unconverged_X",
            "necks_after",
            "necks",
            "necks_end",
        )
        or re.fullmatch(
            r"X_(up|down|aborted|before_split|after_merge|at|unstable_at)|r_(before_split|after_merge)", last
        )
        or last == "zeros"
        or (keys[-2:-1] == ["fold_bracket"] and last == "X")
    ):
        return "length"
    if last == "area":
        return "area"
    if last in (
        "aspect_ratio",
        "held",
        "stable",
        "stable_full",
        "subcritical",
        "held_start",
        "held_end",
        "upper_over_P",
        "lower_over_P",
        "closing_K_prime_over_K",
    ):
        return "1"
    if last in ("leading", "leading_full"):
        return "rate"
    if last in ("t_contact", "t_end", "t", "t_release"):
        return "time"
    if last == "contact_slope":
        return f"{par}/length" if driven == "F" else "angle/length"
    if last in ("theory_NP_2pi", "remerging_eq5", "remerging_continuum", "outward_force", "F") or last.endswith("_F"):
        return "force"
    if last == "phi0" or last.endswith("_phi0"):
        return "angle"
    if last == "P":
        return "P"
    if last in ("K_prime", "closing_K_prime"):
        return "K"
    if last in (
        "upper",
        "lower",
        "width",
        "hysteresis_width",
        "release_theory",
        "p",
        "difference",
        "tolerance",
        "value",
        "from",
        "to",
        "p_first",
        "p_last",
        "from_value",
        "to_value",
        "onset_between",
    ):
        return par
    raise AssertionError(f"no unit known for the result {path!r}: add it to tests/test_scaling.py")


def _driven(config, path: str) -> str:
    """The driven parameter (F or phi0) of the panels whose results hold ``path``."""
    for panel in config.panels:
        par = getattr(panel, "driven", None) or getattr(panel, "parameter", None)
        if par in ("F", "phi0") and (panel.key is None or path.split(".")[0] == panel.key):
            return par
    return "F"


def compare(config, base, other, cP: float, cK: float, path: str = "", bad: list | None = None) -> list[str]:
    """Every numeric leaf of ``other`` against ``base`` times its unit's factor; the mismatches."""
    bad = [] if bad is None else bad
    if path and SKIP.search(path):
        return bad
    if isinstance(base, dict):
        if set(base) - {"nulls"} != set(other) - {"nulls"}:
            bad.append(f"{path}: keys differ: {sorted(set(base) ^ set(other))}")
            return bad
        for k in base:
            compare(config, base[k], other[k], cP, cK, f"{path}.{k}" if path else k, bad)
    elif isinstance(base, (list, tuple)):
        if len(base) != len(other):
            bad.append(f"{path}: {len(base)} entries, transformed {len(other)}")
            return bad
        for i, (a, b) in enumerate(zip(base, other, strict=True)):
            compare(config, a, b, cP, cK, f"{path}.{i}", bad)
    elif isinstance(base, bool) or isinstance(base, str) or base is None:
        if base != other:
            bad.append(f"{path}: {base!r} -> {other!r}")
    elif isinstance(base, (int, float)):
        a, b = UNITS[unit_of(path, _driven(config, path))]
        f = cP**a * cK**b
        want = base * f
        rel = 1e-3 if unit_of(path, _driven(config, path)) in ("time", "rate") else 1e-6
        # 1e-9 absolute: solver noise on quantities that vanish (a confirmation's difference ~1e-15)
        if not (math.isfinite(other) and abs(other - want) <= rel * abs(want) + 1e-9 * abs(f)):
            bad.append(f"{path}: {base!r} x {f:g} = {want!r}, transformed {other!r}")
    return bad


def _run(name: str, overrides: list[str]):
    config = load_config(CONFIGS / f"{name}.yaml", overrides)
    res = run_config(config)
    return config, res.results, evaluate(config, res.results)


def _statuses(checks) -> list[str]:
    return [f"{c['quantity']}: {c['status']} ({c.get('note')})" for c in checks if c["status"] in FAILING]


def _k_overrides(name: str, c: float) -> list[str]:
    config = load_config(CONFIGS / f"{name}.yaml")
    out = [f"model.K={config.model.K * c}"]
    if config.model.K_prime:
        out.append(f"model.K_prime={config.model.K_prime * c}")
    return out


@pytest.mark.parametrize(
    "name,N", [pytest.param(n, N, marks=[pytest.mark.slow] if slow else [], id=n) for n, N, slow in CASES]
)
def test_scaling_laws_on_every_result(name: str, N: int) -> None:
    t0 = time.perf_counter()
    config, base, checks = _run(name, [f"model.N={N}"])
    assert not _statuses(checks), f"{name} at N = {N}: {_statuses(checks)}"
    assert not nulls(base), f"{name} at N = {N}: null results {nulls(base)}"
    for label, over, cP, cK in (
        ("P -> 2P", [f"model.P={config.model.P * 2}"], 2.0, 1.0),
        ("K, K' -> 2K, 2K'", _k_overrides(name, 2.0), 1.0, 2.0),
    ):
        cfg, other, chk = _run(name, [f"model.N={N}", *over])
        assert not _statuses(chk), f"{name}, {label}: {_statuses(chk)}"
        assert not nulls(other), f"{name}, {label}: null results {nulls(other)}"
        bad = compare(config, base, other, cP, cK)
        assert not bad, f"{name}, {label}: {len(bad)} results break the scaling law:\n" + "\n".join(bad[:20])
    print(f"{name} at N = {N}: 3 runs in {time.perf_counter() - t0:.1f} s")
