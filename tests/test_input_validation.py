"""Bad input: one line naming the field, exit 2, before any computation.

Non-finite and absurd numbers anywhere, P <= 0, a bad ``--out``, a YAML alias bomb, a too
large N, and ``--set model.KEY`` against the panels' own values.
"""

from __future__ import annotations

import copy
import os
import resource
import subprocess
import sys
import time
import types
import typing
from pathlib import Path

import pytest
import yaml

from ringchain_ida.model import ring_chain
from ringchain_ida.runner import cost
from ringchain_ida.runner.cli import main
from ringchain_ida.runner.config import MAX_NODES, ConfigError, load_config, override_warnings, validate
from ringchain_ida.runner.schema import (
    MODEL_SECTIONS,
    Config,
    ContinuationPanel,
    CriticalPanel,
    Expect,
    FixedXPanel,
    MoviePanel,
    ProfilesPanel,
    RadiusPanel,
    SolverSection,
    SweepPanel,
)

ROOT = Path(__file__).resolve().parent.parent

PANELS = {  # one valid panel of each kind, with every optional number set
    "radius_vs_P": {"kind": "radius_vs_P", "id": "a", "P": [0.01]},
    "profiles": {"kind": "profiles", "id": "b", "parameter": "F", "values": [0.0, 1.0]},
    "sweep": {"kind": "sweep", "id": "c", "parameter": "F", "start": 0.0, "stop": 1.0, "step": 0.1, "back_to": 0.5},
    "fixed_x": {
        "kind": "fixed_x",
        "id": "d",
        "parameter": "F",
        "curves": [1.0],
        "X_min": 0.1,
        "X_max": 1.0,
        "p_max": 4.0,
    },
    "critical_vs": {"kind": "critical_vs", "id": "e", "parameter": "P", "values": [0.01], "p_max": 4.0},
    "movie": {
        "kind": "movie",
        "id": "f",
        "parameter": "F",
        "from_value": 1.0,
        "to_value": 1.7,
        "t_max": 100.0,
        "ramp_step": 0.05,
    },
    "continuation": {
        "kind": "continuation",
        "id": "g",
        "parameter": "F",
        "p_max": 2.0,
        "ds_max": 0.05,
        "compare_at": [1.0],
    },
}
BASE = {
    "name": "demo",
    "model": {"N": 64, "K": 64.0, "P": 0.01, "K_prime": 0.0, "F": 0.0, "phi0": 0.0},
    "solver": {"relax_tol": 1e-4, "tol": 1e-10, "rtol": 1e-8},
    "panels": list(PANELS.values()),
    "expect": [{"quantity": "x", "value": 1.0, "tol": 0.1, "source": "s"}],
}
CLASSES = {
    "model": MODEL_SECTIONS["planar"],
    "solver": SolverSection,
    "expect": Expect,
    "radius_vs_P": RadiusPanel,
    "profiles": ProfilesPanel,
    "sweep": SweepPanel,
    "fixed_x": FixedXPanel,
    "critical_vs": CriticalPanel,
    "movie": MoviePanel,
    "continuation": ContinuationPanel,
}


def _has_float(ann) -> bool:
    if typing.get_origin(ann) is dict:
        return False  # a mapping of floats (applies_at) is checked by its own test
    return ann is float or any(_has_float(a) for a in typing.get_args(ann))


def float_fields() -> list[tuple[str, list]]:
    """(dotted field, path into BASE) of every float field of the schema (lists: their first item)."""
    out = []
    for section, cls in CLASSES.items():
        for name, f in cls.model_fields.items():
            if not _has_float(f.annotation):
                continue
            if section in ("model", "solver"):
                path, field = [section, name], f"{section}.{name}"
            elif section == "expect":
                path, field = ["expect", 0, name], f"expect[0].{name}"
            else:
                i = list(PANELS).index(section)
                path, field = ["panels", i, name], f"panels[{i}].{name}"
            if typing.get_origin(f.annotation) is list:
                path, field = [*path, 0], f"{field}[0]"
            out.append((field, path))
    return out


FLOATS = float_fields()


def edited(path: list, value):
    d = copy.deepcopy(BASE)
    node = d
    for k in path[:-1]:
        node = node[k]
    node[path[-1]] = value
    return d


def test_base_is_valid_and_every_float_field_is_covered():
    validate(BASE)
    names = {f for f, _ in FLOATS}
    assert {
        "model.P",
        "model.F",
        "panels[3].curves[0]",
        "panels[2].stop",
        "solver.tol",
        "expect[0].tol",
        "panels[5].t_max",
        "panels[6].compare_at[0]",
    } <= names
    assert len(FLOATS) == 33  # a new float field is covered automatically; this counts them


@pytest.mark.parametrize(
    "value, problem",
    [(float("nan"), "finite"), (float("inf"), "finite"), (float("-inf"), "finite"), (1e308, "beyond 1e+09")],
)
@pytest.mark.parametrize("field, path", FLOATS, ids=[f for f, _ in FLOATS])
def test_every_float_must_be_finite_and_sane(field, path, value, problem):
    with pytest.raises(ConfigError) as info:
        validate(edited(path, value))
    e = info.value
    assert e.field == field, str(e)
    assert problem in str(e) or (value == 1e308 and " than " in str(e))  # some fields have tighter bounds
    assert "\n" not in str(e)


@pytest.mark.parametrize(
    "path, value, field, needle",
    [
        (["model", "P"], 0, "model.P", "P must be positive, got 0: the circle radius R = P / (4 K sin^2(pi/N))"),
        (["model", "P"], -0.01, "model.P", "P must be positive"),
        (["panels", 0, "P", 0], 0.0, "panels[0].P", "P[0] = 0 is not a valid P: P must be positive"),
        (["panels", 1, "model"], {"P": 0}, "panels[1].model.P", "P must be positive"),
        (["panels", 4, "values", 0], 0.0, "panels[4]", "values[0] = 0 is not a valid P"),
        (["panels", 3, "curves", 0], -1.0, "panels[3]", "curves[0] = -1 is not a valid F: F must be non-negative"),
        (["panels", 1, "values", 1], -0.5, "panels[1].values", "values[1] = -0.5 is not a valid F"),
        (["panels", 2, "stop"], -1.0, "panels[2]", "stop = -1 is not a valid F"),
        (["panels", 5, "to_value"], -1.0, "panels[5]", "to_value = -1 is not a valid F"),
        (["panels", 6, "compare_at", 0], -2.0, "panels[6]", "compare_at[0] = -2 is not a valid F"),
        (["model", "phi0"], 120.0, "model.phi0", "phi0 is in radians (degrees?)"),
        (["model", "K"], 0.0, "model.K", "K must be positive"),
        (["model", "K_prime"], -1.0, "model.K_prime", "K_prime must be non-negative"),
        (["model", "F"], -1.0, "model.F", "F must be non-negative"),
        (["model", "N"], 10**9, "model.N", "more than 1e+08 particles"),
        (["panels", 2, "step"], 0.0, "panels[2]", "step must not be 0"),
    ],
)
def test_physical_constraints(path, value, field, needle):
    with pytest.raises(ConfigError) as info:
        validate(edited(path, value))
    assert info.value.field == field and needle in str(info.value), str(info.value)


def test_radius_vs_P_never_needs_P_zero():
    """No shipped config uses P <= 0 anywhere (so rejecting it costs nothing)."""
    for f in sorted((ROOT / "configs").glob("*.yaml")):
        load_config(f)


# ---------------------------------------------------------------------------------------------
# the command line: one line, exit 2, nothing computed


@pytest.fixture
def nothing_runs(monkeypatch):
    """execute.run_config replaced by one that fails the test if anything is computed."""
    calls: list[str] = []

    def run_config(config, progress, *a):
        calls.append(config.name)
        raise AssertionError("computed although the input is bad")

    execute = types.ModuleType("ringchain_ida.runner.execute")
    execute.run_config = run_config
    monkeypatch.setitem(sys.modules, "ringchain_ida.runner.execute", execute)
    return calls


def cli(capsys, *argv) -> tuple[int, str, str]:
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def one_line(err: str, *needles: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in err, err
    for n in needles:
        assert n in lines[0], (n, lines[0])
    assert len(lines[0]) < 700
    return lines[0]


def write(tmp_path: Path, data, name: str = "c.yaml") -> Path:
    p = tmp_path / name
    p.write_text(data if isinstance(data, str) else yaml.safe_dump(data), encoding="utf-8")
    return p


SMALL = {"name": "small", "model": {"N": 64}, "panels": [PANELS["sweep"]]}


@pytest.mark.parametrize(
    "data, needle",
    [
        (edited(["model", "P"], 0), "model.P: P must be positive"),
        ({**SMALL, "panels": [PANELS["fixed_x"] | {"curves": [float("nan")]}]}, "panels[0].curves[0]"),
        ({**SMALL, "panels": [PANELS["fixed_x"] | {"curves": [-1.0]}]}, "curves[0] = -1 is not a valid F"),
        ({**SMALL, "panels": [PANELS["fixed_x"] | {"curves": [1e308]}]}, "panels[0].curves[0]: 1e+308 is beyond 1e+09"),
        ({**SMALL, "panels": [PANELS["sweep"] | {"stop": float("inf"), "step": float("inf")}]}, "panels[0].stop"),
    ],
)
def test_bad_numbers_exit_2_before_computing(tmp_path, capsys, nothing_runs, data, needle):
    code, _, err = cli(capsys, "run", write(tmp_path, data), "--out", tmp_path / "out")
    assert code == 2
    one_line(err, needle)
    assert nothing_runs == [] and not (tmp_path / "out").exists()


def test_bad_out(tmp_path, capsys, nothing_runs):
    cfg = write(tmp_path, SMALL)
    (tmp_path / "file").write_text("x")
    (tmp_path / "out" / "small").parent.mkdir()
    (tmp_path / "out" / "small").write_text("a file where the results folder goes")
    cases = [
        ("", "--out is empty"),
        (tmp_path / "file", "is a file, not a folder"),
        (tmp_path / "file" / "sub", "is a file, not a folder"),
        (tmp_path / "out", "small is a file, not a results folder"),
    ]
    if Path("/proc/self").is_dir():
        cases.append(("/proc/ringchain-ida-results", "/proc is not writable"))
    for out, needle in cases:
        code, _, err = cli(capsys, "run", cfg, "--out", out)
        assert code == 2, (out, err)
        one_line(err, needle)
        code, _, err = cli(capsys, "check", cfg, "--out", out)
        assert code == 2, (out, err)
    assert nothing_runs == []


def test_out_is_checked_before_the_config(tmp_path, capsys, nothing_runs):
    code, _, err = cli(capsys, "run", tmp_path / "missing.yaml", "--out", "")
    assert code == 2
    one_line(err, "--out is empty")


# ---------------------------------------------------------------------------------------------
# YAML alias bomb


def bomb(levels: int = 9, width: int = 10) -> str:
    """'Billion laughs': 10 strings, each level 10 aliases of the one below: 10^levels values."""
    lines = ["name: bomb", "model: {N: 64}", "a0: &a0 [" + ", ".join(['"lol"'] * width) + "]"]
    for i in range(1, levels):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * width) + "]")
    lines += [f"title: *a{levels - 1}", "panels: [{id: r, kind: radius_vs_P, P: [0.01]}]"]
    return "\n".join(lines) + "\n"


def test_alias_bomb_is_refused_quickly_with_bounded_memory(tmp_path):
    """10^9 values from a 500-byte file: exit 2 in a few seconds, under 1 GB of address space."""
    path = write(tmp_path, bomb(), "bomb.yaml")
    assert path.stat().st_size < 1000
    limit = 1 << 30

    def cap() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))  # a blow-up fails here instead of the machine

    t0 = time.monotonic()
    # The child's own peak RSS (os.wait4 on its pid), not RUSAGE_CHILDREN: that is the largest of every child
    # the test process has waited for, earlier tests' subprocesses included.
    with open(tmp_path / "stdout", "w") as out, open(tmp_path / "stderr", "w") as err:
        child = subprocess.Popen(
            [sys.executable, "-m", "ringchain_ida", "run", str(path), "--out", str(tmp_path / "o")],
            cwd=ROOT,
            stdout=out,
            stderr=err,
            text=True,
            preexec_fn=cap,
            env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin", "OMP_NUM_THREADS": "1"},
        )
        while True:
            pid, status, usage = os.wait4(child.pid, os.WNOHANG)
            if pid:
                break
            if time.monotonic() - t0 > 60:
                child.kill()
                os.wait4(child.pid, 0)
                raise AssertionError("the alias bomb ran for over 60 s")
            time.sleep(0.01)
    child.returncode = os.waitstatus_to_exitcode(status)  # reaped here: Popen must not wait again
    wall = time.monotonic() - t0
    peak_mb = usage.ru_maxrss / 1024
    proc = subprocess.CompletedProcess(child.args, child.returncode, "", (tmp_path / "stderr").read_text())
    assert proc.returncode == 2, proc.stderr
    line = one_line(proc.stderr, "bomb.yaml", f"more than {MAX_NODES} values once its aliases are expanded")
    assert "lol" not in line
    assert wall < 20
    assert 0 < peak_mb < 400, f"peak RSS {peak_mb:.0f} MB"
    print(f"alias bomb: exit 2 in {wall:.2f} s, peak RSS {peak_mb:.0f} MB")


def test_alias_bomb_in_set_and_recursive_alias(tmp_path, capsys, nothing_runs):
    cfg = write(tmp_path, SMALL)
    small_bomb = "&a [" + ",".join(["x"] * 10) + "]"  # a --set value cannot hold the levels; recursion it can
    code, _, err = cli(capsys, "run", cfg, "--set", f"title={small_bomb}", "--out", tmp_path / "o")
    assert code == 2 and "title" in err  # a list is not a string: an ordinary type error, one line
    one_line(err)
    code, _, err = cli(capsys, "run", cfg, "--set", "title=&a [*a]", "--out", tmp_path / "o")
    assert code == 2
    one_line(err, "recursive alias")
    code, _, err = cli(capsys, "run", write(tmp_path, "name: r\ntitle: &a [*a, 1]\n", "r.yaml"))
    assert code == 2
    one_line(err, "recursive alias")


def test_errors_quote_only_an_excerpt(tmp_path, capsys, nothing_runs):
    huge = {**SMALL, "model": {"N": 64, "K": "x" * 100_000}}
    code, _, err = cli(capsys, "run", write(tmp_path, huge), "--out", tmp_path / "o")
    assert code == 2
    line = one_line(err, "model.K", "valid number")
    assert len(line) < 400 and "xxx..." in line
    code, _, err = cli(capsys, "run", write(tmp_path, SMALL), "--set", "model.P" + "=" * 0 + "x" * 5000)
    assert code == 2 and len(one_line(err, "expected key=value")) < 400


def test_a_huge_file_is_refused_unread(tmp_path, capsys, nothing_runs):
    p = tmp_path / "big.yaml"
    p.write_text("name: big\ntitle: " + "x" * 2_000_000 + "\n")
    code, _, err = cli(capsys, "run", p, "--out", tmp_path / "o")
    assert code == 2
    one_line(err, "too large for a config")


# ---------------------------------------------------------------------------------------------
# large N: stated before it starts; beyond the machine, refused


def test_cost_model_is_linear_and_calibrated():
    planar, twist = ring_chain(N=100_000), ring_chain(N=100_000, twist=True)
    small, big = cost.estimate(planar), cost.estimate(planar, N=1_000_000)
    assert big.seconds == pytest.approx(10 * small.seconds)  # planar: linear in N
    assert 5 < big.seconds < 30 and 0.8e9 < big.bytes < 2e9  # measured: 11 s, 0.86 GB (planar, quarter)
    assert cost.estimate(twist).seconds > small.seconds
    assert cost.estimate(planar, symmetry="none").bytes > small.bytes


def test_large_N_states_its_cost(tmp_path, capsys, nothing_runs, monkeypatch):
    cfg = write(tmp_path, {**SMALL, "model": {"N": 1_000_000}})
    monkeypatch.setattr("ringchain_ida.runner.cli.run_one", lambda *a, **k: types.SimpleNamespace(code=0))
    monkeypatch.setattr("ringchain_ida.runner.cli._report", lambda *a: None)
    code, _, err = cli(capsys, "run", cfg, "--out", tmp_path / "o")
    assert code == 0
    assert err.strip().splitlines() == [
        f"note: {cfg}: model.N = 1000000: expected ~11 s and ~1.2 GB per steady state "
        "(cost model in ringchain_ida/runner/cost.py)"
    ]
    code, _, err = cli(capsys, "run", cfg, "--out", tmp_path / "o", "--quiet")
    assert code == 0 and err == ""


@pytest.mark.parametrize(
    "data, field",
    [
        ({**SMALL, "model": {"N": 40_000_000}}, "model.N"),
        ({**SMALL, "panels": [PANELS["sweep"] | {"model": {"N": 40_000_000}}]}, "panels[0].model.N"),
        (
            {**SMALL, "panels": [{"kind": "critical_vs", "id": "n", "parameter": "N", "values": [64, 40_000_000]}]},
            "panels[0].values",
        ),
    ],
)
def test_too_large_N_is_refused(tmp_path, capsys, nothing_runs, data, field):
    code, _, err = cli(capsys, "run", write(tmp_path, data), "--out", tmp_path / "o")
    assert code == 2
    one_line(err, f"{field}: N = 40000000 needs ~", "GB per steady state, more than this machine's")


# ---------------------------------------------------------------------------------------------
# --set model.KEY against the panels' own values


FIG2, FIG7 = ROOT / "configs" / "fig2.yaml", ROOT / "configs" / "fig7.yaml"


def test_set_model_key_that_reaches_no_panel_is_an_error():
    with pytest.raises(ConfigError) as info:
        load_config(FIG7, ["model.K_prime=320"])
    e = str(info.value)
    assert info.value.field == "model.K_prime" and "--set model.K_prime=320 reaches no panel" in e
    assert "a_profiles_K0 sets K_prime itself" in e and "d_exact_K1280 sets K_prime itself" in e
    assert "use --set panels.<id>.model.K_prime=320 (e.g. panels.a_profiles_K0.model.K_prime=320)" in e
    with pytest.raises(ConfigError) as info:
        load_config(FIG2, ["model.F=1"])
    assert "b_sweep (sweep) varies F" in str(info.value) and "c_critical (critical_vs) varies F" in str(info.value)
    with pytest.raises(ConfigError) as info:
        load_config(FIG2, ["model.phi0=1"])
    assert "phi0 plays no role there" in str(info.value)


def test_set_model_key_that_some_panels_override_warns(tmp_path):
    # natural units: P values and overrides are multiples of the config's P, so --set model.P reaches them all
    c = load_config(FIG2, ["model.P=0.02"])
    assert c.model.P == 0.02 and c.panels[0].model == {"P": 0.6} and override_warnings(c, ["model.P=0.02"]) == []
    cfg = write(
        tmp_path,
        {
            "name": "w",
            "model": {"N": 64},
            "panels": [PANELS["sweep"] | {"id": "a", "model": {"K_prime": 1.0}}, PANELS["sweep"] | {"id": "b"}],
        },
    )
    c = load_config(cfg, ["model.K_prime=2"])
    (w,) = override_warnings(c, ["model.K_prime=2"])
    assert "a sets K_prime itself" in w and "panels.a.model.K_prime=2" in w
    assert override_warnings(c, ["model.K=32"]) == []


def test_set_panels_by_id():
    c = load_config(FIG7, ["panels.b_loop_K0.model.K_prime=320", "panels.a_profiles_K0.values=[0, 1.5]"])
    assert c.panels[1].model == {"K_prime": 320} and c.panels[0].values == [0.0, 1.5]
    c = load_config(FIG2, ["panels.a_profiles.model.P=0.02"])
    assert c.panels[0].model == {"P": 0.02} and c.model.P == 0.01
    with pytest.raises(ConfigError) as info:
        load_config(FIG2, ["panels.b_sweep.step=-0.005"])
    assert info.value.field == "panels[1]" and "(from --set panels.b_sweep.step=-0.005)" in str(info.value)
    with pytest.raises(ConfigError) as info:
        load_config(FIG2, ["panels.nope.step=1"])
    assert "panels has no entry with id 'nope' (ids: a_profiles, b_sweep, b_exact, c_critical)" in str(info.value)


def test_set_reach_on_the_command_line(tmp_path, capsys, nothing_runs):
    code, _, err = cli(capsys, "run", FIG7, "--set", "model.K_prime=320", "--out", tmp_path / "o")
    assert code == 2
    one_line(err, "fig7.yaml: model.K_prime: --set model.K_prime=320 reaches no panel")


def test_quiet_means_quiet(tmp_path, capsys):
    """--quiet: nothing on stderr for a real (tiny) run; plain progress lines without it (not a terminal)."""
    plots = types.ModuleType("ringchain_ida.runner.plots")
    plots.render = lambda config, result, d: []
    sys.modules["ringchain_ida.runner.plots"], saved = plots, sys.modules.get("ringchain_ida.runner.plots")
    try:
        # F in force scales: through the fold (~1.06) to the contact, so that no result is null
        cfg = write(tmp_path, {**SMALL, "panels": [PANELS["sweep"] | {"start": 0.5, "stop": 1.5, "back_to": None}]})
        code, out, err = cli(capsys, "run", cfg, "--out", tmp_path / "o", "--quiet")
        assert code == 0 and err == "" and "results in" in out
        code, out, err = cli(capsys, "run", cfg, "--out", tmp_path / "o")
        assert code == 0 and "F sweep: 11/11 (100%)" in err
    finally:
        if saved is not None:
            sys.modules["ringchain_ida.runner.plots"] = saved
        else:
            del sys.modules["ringchain_ida.runner.plots"]


def test_config_class_is_the_schema():
    assert Config.model_config["allow_inf_nan"] is False
