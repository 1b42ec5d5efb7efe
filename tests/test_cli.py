"""The command line, with fakes of ``execute.run_config`` and ``plots.render`` (fast, no solver)."""

from __future__ import annotations

import io
import json
import sys
import types
from pathlib import Path

import pytest
import yaml

from ringchain_ida import ParameterError, SolverError
from ringchain_ida.experiments.base import ExperimentAborted, ExperimentResult, Table, no_progress
from ringchain_ida.runner import progress as progress_mod
from ringchain_ida.runner.cli import main
from ringchain_ida.runner.progress import BarProgress, PlainProgress, make_progress

CONFIG = {
    "name": "demo",
    "title": "Fig. 1: radius versus P",
    "model": {"N": 64},
    "panels": [
        {"kind": "radius_vs_P", "id": "radius", "P": [0.002, 0.01]},
        {"kind": "sweep", "id": "sweep", "parameter": "F", "start": 0.0, "stop": 1.0, "step": 0.1},
    ],
    "expect": [
        {"quantity": "radius.R.0", "value": "radius.R_theory.0", "tol": 0.01, "source": "Eq. (3)"},
        {"quantity": "F_c", "value": 1.23, "tol": 0.05, "source": "paper, p. 2"},
    ],
}


class Backend:
    """Fakes of run_config / render; ``behaviour`` picks what run_config does."""

    def __init__(self) -> None:
        self.behaviour = "ok"
        self.calls: list[str] = []
        self.F_c = 1.25

    def result(self) -> ExperimentResult:
        t = Table("radius", ["P", "R"], ["1", "length"])
        t.add(0.002, 25.0)
        return ExperimentResult(
            results={"radius": {"R": [25.0], "R_theory": [25.001]}, "F_c": self.F_c}, tables=[t], stats={"steps": 3}
        )

    def run_config(self, config, progress):
        self.calls.append(config.name)
        assert list(progress(range(3), total=3, desc="points")) == [0, 1, 2]
        b = self.behaviour
        if b == "solver":
            raise SolverError("relax", -4, "too much work before reaching tout")
        if b == "aborted":
            r = self.result()
            raise ExperimentAborted(str(SolverError("polish", -11, "linear solver setup failed")), r)
        if b == "aborted_cause":
            try:
                raise SolverError("polish", -6, "the maximum number of iterations was reached")
            except SolverError as e:
                raise ExperimentAborted("sweep stopped", self.result()) from e
        if b == "execute_style":  # what execute.run_config does: nested aborts, the panel named
            try:
                try:
                    raise SolverError("relax", -4, "too much work")
                except SolverError as e:
                    raise ExperimentAborted(f"panel sweep: {e}", self.result()) from e
            except ExperimentAborted as e:
                raise ExperimentAborted(f"panel outer: {e.reason}", e.result) from e
        if b == "execute_ctrl_c":
            try:
                raise KeyboardInterrupt
            except KeyboardInterrupt as e:
                raise ExperimentAborted("panel sweep: interrupted (Ctrl-C)", self.result()) from e
        if b == "interrupted":
            raise ExperimentAborted("interrupted", self.result())
        if b == "ctrl-c":
            raise KeyboardInterrupt
        if b == "parameter":
            raise ParameterError("P = 5 makes the ring explode (need P < 1)")
        if b == "bug":
            raise ZeroDivisionError("division by zero")
        if b == "partial_return":
            r = self.result()
            r.partial, r.reason = True, "ran out of points"
            return r
        return self.result()

    def render(self, config, result, outdir: Path) -> list[Path]:
        if self.behaviour == "render_fails":
            raise RuntimeError("no display")
        p = outdir / f"{config.name}.png"
        p.write_bytes(b"\x89PNG fake")
        out = [p]
        if config.output.pdf:
            (outdir / f"{config.name}.pdf").write_bytes(b"%PDF fake")
            out.append(outdir / f"{config.name}.pdf")
        return out


@pytest.fixture
def backend(monkeypatch) -> Backend:
    b = Backend()
    execute = types.ModuleType("ringchain_ida.runner.execute")
    execute.run_config = b.run_config
    plots = types.ModuleType("ringchain_ida.runner.plots")
    plots.render = b.render
    monkeypatch.setitem(sys.modules, "ringchain_ida.runner.execute", execute)
    monkeypatch.setitem(sys.modules, "ringchain_ida.runner.plots", plots)
    monkeypatch.delenv("CI", raising=False)
    return b


def write(tmp_path: Path, data=None, name: str = "demo.yaml") -> Path:
    data = CONFIG if data is None else data
    p = tmp_path / name
    p.write_text(data if isinstance(data, str) else yaml.safe_dump(data), encoding="utf-8")
    return p


def edited(path: str, value) -> dict:
    import copy

    d = copy.deepcopy(CONFIG)
    keys = path.split(".")
    node = d
    for k in keys[:-1]:
        node = node[int(k)] if isinstance(node, list) else node.setdefault(k, {})
    last = int(keys[-1]) if isinstance(node, list) else keys[-1]
    if value is None:
        del node[last]
    else:
        node[last] = value
    return d


def run(capsys, *argv) -> tuple[int, str, str]:
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_error_line(err: str, *needles: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("error: "), err
    assert "Traceback" not in err
    for n in needles:
        assert n in lines[0], (n, lines[0])
    return lines[0]


# ---------------------------------------------------------------------------------------------
# run


def test_run_writes_results(tmp_path, capsys, backend):
    out = tmp_path / "out"
    code, stdout, err = run(capsys, "run", write(tmp_path), "--out", out, "--quiet")
    assert code == 0, err
    folder = out / "demo"
    assert sorted(p.name for p in folder.iterdir()) == ["demo.png", "radius.csv", "summary.json"]
    s = json.loads((folder / "summary.json").read_text())
    assert s["files"] == ["radius.csv", "demo.png"] and s["partial"] is False
    assert [c["status"] for c in s["checks"]] == ["pass", "pass"]
    assert (folder / "radius.csv").read_text().splitlines()[0] == "P [1],R [length]"
    assert f"results in {folder}/" in stdout and "wall time" in stdout
    assert "radius.R.0" in stdout and "2 pass" in stdout
    assert err == ""  # --quiet: no progress at all
    assert backend.calls == ["demo"]

    code, _, err = run(capsys, "run", write(tmp_path), "--out", out)
    assert code == 0 and err.splitlines()[-1].startswith("points: 3/3 (100%)")  # not a terminal: plain lines


def test_run_with_set_and_pdf(tmp_path, capsys, backend):
    out = tmp_path / "out"
    code, _, err = run(
        capsys,
        "run",
        write(tmp_path),
        "--out",
        out,
        "--set",
        "model.P=0.006",
        "--set",
        "output.pdf=true",
        "--set",
        "name=other",
        "--quiet",
    )
    assert code == 0, err
    s = json.loads((out / "other" / "summary.json").read_text())
    assert s["config"]["model"]["P"] == 0.006 and s["config"]["output"]["pdf"] is True
    assert (out / "other" / "other.pdf").exists()


def test_default_out_is_runs_not_the_gallery(tmp_path, capsys, backend, monkeypatch):
    cfg = write(tmp_path)
    monkeypatch.chdir(tmp_path)
    for command in ("run", "check"):
        code, stdout, err = run(capsys, command, cfg, "--quiet")
        assert code == 0, err
        assert "results in runs/demo/" in stdout
    assert (tmp_path / "runs" / "demo" / "summary.json").exists() and not (tmp_path / "results").exists()


def test_gallery_writes_results_and_its_page(tmp_path, capsys, backend, monkeypatch):
    d = tmp_path / "configs"
    d.mkdir()
    write(d, dict(CONFIG, name="a"), "a.yaml")
    write(d, dict(CONFIG, name="b"), "b.yaml")
    monkeypatch.chdir(tmp_path)
    code, stdout, err = run(capsys, "gallery", "--quiet")
    assert code == 0, err
    assert backend.calls == ["a", "b"] and "wrote results/README.md (2 configs)" in stdout
    s = json.loads((tmp_path / "results" / "a" / "summary.json").read_text())
    assert s["provenance"]["config_file"] == "a.yaml" and len(s["provenance"]["source_hash"]) == 64
    assert not (tmp_path / "runs").exists()
    code, stdout, _ = run(capsys, "gallery", "configs/b.yaml", "--quiet")  # one config: the page lists all
    assert code == 0 and backend.calls == ["a", "b", "b"] and "(2 configs)" in stdout
    with pytest.raises(SystemExit):
        main(["gallery", "--set", "model.P=0.02"])  # the gallery runs the configs as they are
    assert capsys.readouterr().err.count("unrecognized arguments") == 1


def test_failed_checks_still_exit_0_for_run(tmp_path, capsys, backend):
    backend.F_c = 2.0
    code, stdout, _ = run(capsys, "run", write(tmp_path), "--out", tmp_path / "out", "--quiet")
    assert code == 0 and "fail" in stdout


BAD_CONFIGS = [
    ("unknown top-level key", edited("colour", "red"), "colour"),
    ("unknown nested key", edited("model.Kp", 1.0), "model.Kp"),
    ("wrong type", edited("model.K", "soft"), "model.K"),
    ("missing field", edited("panels.0.P", None), "panels[0].P"),
    ("missing name", edited("name", None), "name"),
    ("N < 16", edited("model.N", 12), "model.N"),
    ("N not divisible by 4", edited("model.N", 30), "model.N"),
    ("K = 0", edited("model.K", 0.0), "model.K"),
    ("K < 0", edited("model.K", -64.0), "model.K"),
    ("negative P", edited("model.P", -0.01), "model.P"),
    ("step of wrong sign", edited("panels.1.step", -0.1), "panels[1]: sweep: step"),
    ("millions of points", edited("panels.1.step", 1e-7), "more than 100000"),
    ("name with /", edited("name", "a/b"), "name"),
    ("name ..", edited("name", ".."), "name"),
    ("not YAML", "name: [demo\npanels: {\n", "not valid YAML"),
    ("not a mapping", "- name: demo\n", "not a mapping"),
    ("empty", "", "empty file"),
]


@pytest.mark.parametrize("what, data, needle", BAD_CONFIGS, ids=[b[0] for b in BAD_CONFIGS])
@pytest.mark.parametrize("command", ["run", "check"])
def test_bad_config_exit_2(tmp_path, capsys, backend, what, data, needle, command):
    code, stdout, err = run(capsys, command, write(tmp_path, data), "--out", tmp_path / "out")
    assert code == 2
    assert_one_error_line(err, needle, str(tmp_path / "demo.yaml"))
    assert backend.calls == [] and not (tmp_path / "out").exists()


def test_missing_file_exit_2(tmp_path, capsys, backend):
    code, _, err = run(capsys, "run", tmp_path / "nope.yaml", "--out", tmp_path / "out")
    assert code == 2
    assert_one_error_line(err, "nope.yaml", "no such file")


@pytest.mark.parametrize(
    "override, needle",
    [
        ("model.Kp=1", "model.Kp: unknown key"),
        ("model.N=sixty-four", "model.N: Input should be a valid integer"),
        ("model.N=63", "model.N: N must be even"),
        ("solver.symmetry=octant", "solver.symmetry"),
        ("panels.7.step=1", "panels has 2 entries"),
        ("model.P", "expected key=value"),
    ],
)
def test_bad_set_exit_2(tmp_path, capsys, backend, override, needle):
    code, _, err = run(capsys, "run", write(tmp_path), "--set", override, "--out", tmp_path / "out")
    assert code == 2
    assert_one_error_line(err, needle)
    assert backend.calls == []


def test_parameter_error_exit_2(tmp_path, capsys, backend):
    backend.behaviour = "parameter"
    code, _, err = run(capsys, "run", write(tmp_path), "--out", tmp_path / "out", "--quiet")
    assert code == 2
    assert _error_lines(err) == [f"error: demo: {ParameterError('P = 5 makes the ring explode (need P < 1)')}"]
    assert not (tmp_path / "out").exists()


def _error_lines(err: str) -> list[str]:
    return [line for line in err.splitlines() if not line.startswith("points:")]


@pytest.mark.parametrize(
    "behaviour, code, message",
    [
        ("solver", 1, "relax failed (flag -4): too much work before reaching tout"),
        ("aborted", 1, "polish failed (flag -11): linear solver setup failed"),
        ("aborted_cause", 1, "sweep stopped: polish failed (flag -6): the maximum number of iterations was reached"),
        ("execute_style", 1, "panel outer: panel sweep: relax failed (flag -4): too much work"),
        ("execute_ctrl_c", 130, "panel sweep: interrupted (Ctrl-C)"),
        ("bug", 1, "internal error: ZeroDivisionError: division by zero"),
        ("partial_return", 1, "ran out of points"),
        ("render_fails", 1, "writing the results failed: RuntimeError: no display"),
        ("interrupted", 130, "interrupted"),
        ("ctrl-c", 130, "interrupted"),
    ],
)
def test_failure_writes_partial_and_keeps_complete(tmp_path, capsys, backend, behaviour, code, message):
    out = tmp_path / "out"
    cfg = write(tmp_path)
    assert run(capsys, "run", cfg, "--out", out, "--quiet")[0] == 0
    complete = (out / "demo" / "summary.json").read_bytes()

    backend.behaviour = behaviour
    got, _, err = run(capsys, "run", cfg, "--out", out, "--quiet")
    assert got == code
    lines = _error_lines(err)
    assert len(lines) == 1 and "Traceback" not in err, err
    assert lines[0] == f"error: {message}; partial result in {out / 'demo' / 'partial'}" or (
        behaviour == "bug" and lines[0].startswith(f"error: {message}")
    )
    assert (out / "demo" / "summary.json").read_bytes() == complete
    s = json.loads((out / "demo" / "partial" / "summary.json").read_text())
    assert s["partial"] is True and message in s["reason"]
    if behaviour not in ("solver", "bug", "ctrl-c"):
        assert (out / "demo" / "partial" / "radius.csv").exists()  # what was computed so far
    assert not (out / "demo" / "partial" / "demo.png").exists()


def test_debug_prints_traceback(tmp_path, capsys, backend):
    backend.behaviour = "bug"
    code, _, err = run(capsys, "run", write(tmp_path), "--out", tmp_path / "out", "--quiet", "--debug")
    assert code == 1 and "Traceback" in err and "ZeroDivisionError" in err
    code, _, err = run(capsys, "--debug", "run", write(tmp_path, edited("model.N", 8)), "--out", tmp_path / "o")
    assert code == 2 and "model.N" in err


# ---------------------------------------------------------------------------------------------
# check


def _expect(*rows) -> dict:
    return dict(CONFIG, expect=list(rows))


PASS = {"quantity": "F_c", "value": 1.25, "tol": 0.01, "source": "s"}
FAIL = {"quantity": "F_c", "value": 2.0, "tol": 0.01, "source": "s"}
DEVIATION = dict(FAIL, deviation="the paper's value is read off Fig. 3")
MISSING = {"quantity": "F_upper", "value": 2.0, "tol": 0.01, "source": "s"}


@pytest.mark.parametrize(
    "rows, code, status",
    [
        ((PASS,), 0, "1 pass"),
        ((PASS, DEVIATION), 0, "1 known deviation"),
        ((PASS, FAIL), 1, "1 fail"),
        ((PASS, MISSING), 1, "1 missing"),
        ((), 0, "(no checks)"),
    ],
)
def test_check_exit_code(tmp_path, capsys, backend, rows, code, status):
    got, stdout, err = run(capsys, "check", write(tmp_path, _expect(*rows)), "--out", tmp_path / "out", "--quiet")
    assert got == code, stdout + err
    assert status in stdout
    assert ("FAILED: demo" in stdout) == bool(code)
    assert (tmp_path / "out" / "demo" / "summary.json").exists()


def test_check_several_configs(tmp_path, capsys, backend):
    a = write(tmp_path, dict(_expect(PASS), name="a"), "a.yaml")
    b = write(tmp_path, dict(_expect(FAIL), name="b"), "b.yaml")
    code, stdout, _ = run(capsys, "check", a, b, "--out", tmp_path / "out", "--quiet")
    assert code == 1 and backend.calls == ["a", "b"] and "FAILED: b (1 failed)" in stdout
    code, stdout, _ = run(capsys, "check", a, a, "--out", tmp_path / "out", "--quiet")
    assert code == 0 and "all checks passed (2 configs)" in stdout


def test_check_validates_all_before_running(tmp_path, capsys, backend):
    a = write(tmp_path, dict(_expect(PASS), name="a"), "a.yaml")
    b = write(tmp_path, edited("model.K", -1.0), "b.yaml")
    code, _, err = run(capsys, "check", a, b, "--out", tmp_path / "out")
    assert code == 2 and backend.calls == []
    assert_one_error_line(err, "b.yaml", "model.K")


def test_check_run_failure_is_a_failure(tmp_path, capsys, backend):
    backend.behaviour = "solver"
    code, stdout, err = run(capsys, "check", write(tmp_path, _expect(PASS)), "--out", tmp_path / "out", "--quiet")
    assert code == 1 and "FAILED: demo (run failed)" in stdout and "relax failed" in err


# ---------------------------------------------------------------------------------------------
# list and help


def test_list(tmp_path, capsys):
    d = tmp_path / "configs"
    d.mkdir()
    write(d, CONFIG, "fig1.yaml")
    write(d, edited("model.N", 10), "broken.yml")
    write(d, "not: [yaml", "garbage.yaml")
    (d / "notes.txt").write_text("ignored")
    code, stdout, _ = run(capsys, "list", "--configs-dir", d)
    assert code == 0
    lines = stdout.splitlines()
    assert len(lines) == 3
    assert lines[0].split()[:2] == ["broken.yml", "(invalid)"] and "model.N: N must be at least 16" in lines[0]
    assert lines[1].split()[:3] == ["fig1.yaml", "demo", "Fig."] and lines[1].endswith("radius versus P")
    assert lines[2].startswith("garbage.yaml") and "not valid YAML" in lines[2]


def test_list_missing_dir(tmp_path, capsys):
    code, _, err = run(capsys, "list", "--configs-dir", tmp_path / "none")
    assert code == 2 and assert_one_error_line(err, "no such folder")


@pytest.mark.parametrize("argv", [["--help"], ["run", "--help"], ["check", "--help"], ["list", "--help"]])
def test_help(capsys, argv):
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 0
    assert "usage: ringchain-ida" in capsys.readouterr().out


def test_no_command_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as info:
        main([])
    assert info.value.code == 2


# ---------------------------------------------------------------------------------------------
# progress


def test_plain_progress_lines():
    buf = io.StringIO()
    p = PlainProgress(buf)
    assert list(p(range(400), desc="sweep")) == list(range(400))
    lines = buf.getvalue().splitlines()
    assert len(lines) == 10
    assert lines[0].startswith("sweep: 40/400 (10%) ") and lines[0].endswith(" s")
    assert lines[-1].startswith("sweep: 400/400 (100%)")

    buf = io.StringIO()
    assert list(PlainProgress(buf)(iter(range(100)), desc="scan")) == list(range(100))
    lines = buf.getvalue().splitlines()
    assert 3 <= len(lines) <= 12 and lines[-1].startswith("scan: 100 done")

    buf = io.StringIO()
    assert list(PlainProgress(buf)(iter(range(5)), total=5)) == list(range(5))
    assert buf.getvalue().splitlines()[-1].startswith("5/5 (100%)")


def test_make_progress_picks_mode(monkeypatch):
    class TTY(io.StringIO):
        def isatty(self) -> bool:
            return True

    monkeypatch.setattr(sys, "stderr", TTY())
    monkeypatch.setenv("CI", "true")
    assert isinstance(make_progress(), PlainProgress)
    monkeypatch.setenv("CI", "false")
    assert isinstance(make_progress(), BarProgress)
    monkeypatch.delenv("CI")
    assert isinstance(make_progress(), BarProgress)
    assert make_progress(quiet=True) is no_progress  # --quiet: nothing, even on a terminal
    monkeypatch.setattr(sys, "stderr", io.StringIO())
    assert isinstance(make_progress(), PlainProgress)
    assert isinstance(make_progress(bars=True), BarProgress)
    assert make_progress(quiet=True, bars=True) is no_progress
    assert progress_mod.in_ci() is False


def test_bar_progress_nested(monkeypatch):
    monkeypatch.setattr(sys, "stderr", io.StringIO())
    p = BarProgress()
    got = [(i, list(p(range(3), desc="inner"))) for i in p(range(2), desc="outer")]
    assert got == [(0, [0, 1, 2]), (1, [0, 1, 2])] and p.depth == 0
    assert "outer" in sys.stderr.getvalue()


# ---------------------------------------------------------------------------------------------
# with the real execute.run_config (the cheap radius panel at N = 64); figures faked


REAL = {
    "name": "radius",
    "title": "Fig. 1(b)",
    "model": {"N": 64},
    "panels": [{"kind": "radius_vs_P", "id": "radius", "P": [0.002, 0.01]}],
    "expect": [{"quantity": "radius.0.002", "value": "radius_theory.0.002", "tol": 1e-6, "source": "Eq. (3)"}],
}


@pytest.fixture
def real_execute(monkeypatch):
    execute = pytest.importorskip("ringchain_ida.runner.execute")
    b = Backend()
    plots = types.ModuleType("ringchain_ida.runner.plots")
    plots.render = b.render
    monkeypatch.setitem(sys.modules, "ringchain_ida.runner.plots", plots)
    return execute


def test_real_radius_run(tmp_path, capsys, real_execute):
    code, stdout, err = run(capsys, "check", write(tmp_path, REAL), "--out", tmp_path / "out", "--quiet")
    assert code == 0, stdout + err
    s = json.loads((tmp_path / "out" / "radius" / "summary.json").read_text())
    assert s["checks"][0]["status"] == "pass" and s["partial"] is False
    assert any(f.endswith(".csv") for f in s["files"]) and "radius.png" in s["files"]


def test_real_interrupt_and_solver_failure(tmp_path, capsys, real_execute, monkeypatch):
    from ringchain_ida.solvers.steady import SteadySolver

    out = tmp_path / "out"
    cfg = write(tmp_path, REAL)
    assert run(capsys, "run", cfg, "--out", out, "--quiet")[0] == 0
    complete = (out / "radius" / "summary.json").read_bytes()
    for exc, code in [(KeyboardInterrupt(), 130), (SolverError("relax", -4, "too much work"), 1)]:

        def fail(*a, _exc=exc, **k):
            raise _exc

        monkeypatch.setattr(SteadySolver, "solve", fail)
        got, _, err = run(capsys, "run", cfg, "--out", out, "--quiet")
        assert got == code and "Traceback" not in err
        assert err.strip().endswith(f"; partial result in {out / 'radius' / 'partial'}")
        assert json.loads((out / "radius" / "partial" / "summary.json").read_text())["partial"] is True
        assert (out / "radius" / "summary.json").read_bytes() == complete
    assert "relax failed (flag -4): too much work" in err


def _python(code: str, env_drop: tuple[str, ...] = ()) -> str:
    import os
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k not in env_drop}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert out.returncode == 0, out.stderr
    return out.stdout.strip()


def test_import_is_lazy_and_the_api_resolves() -> None:
    """``import ringchain_ida`` loads no numpy (so the command line can set BLAS threads first); every public
    name still resolves."""
    code = (
        "import sys, ringchain_ida as r\n"
        "print('numpy' in sys.modules)\n"
        "print(all(getattr(r, n) is not None for n in r.__all__))\n"
        "print('numpy' in sys.modules)"
    )
    assert _python(code).split() == ["False", "True", "True"]


def test_command_line_runs_blas_single_threaded_by_default() -> None:
    """``python -m ringchain_ida`` sets OPENBLAS/OMP/MKL_NUM_THREADS=1 unless the caller set them (a
    multi-threaded BLAS on a busy 2-core machine made fig6 2x slower)."""
    code = (
        "import os, runpy, sys\n"
        "sys.argv = ['ringchain_ida', 'list']\n"
        "try:\n    runpy.run_module('ringchain_ida', run_name='__main__', alter_sys=True)\n"
        "except SystemExit:\n    pass\n"
        "print(os.environ['OPENBLAS_NUM_THREADS'], os.environ['OMP_NUM_THREADS'])"
    )
    drop = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
    assert _python(code, drop).split()[-2:] == ["1", "1"]
    assert _python("import os; os.environ['OMP_NUM_THREADS'] = '2'\n" + code).split()[-1] == "2"


def _module_run(tmp_path: Path, *argv: str):
    import os
    import subprocess

    return subprocess.run(
        [sys.executable, "-m", "ringchain_ida", *argv],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=tmp_path,
        env=dict(os.environ),
    )


def test_python_m_exit_codes_files_and_messages(tmp_path) -> None:
    """``python -m ringchain_ida`` (whose exit skips the teardown's garbage collection) returns the command's
    exit code with every file written and every message printed: 0 and the results, 2 and one error line."""
    cfg = write(tmp_path, REAL)
    out = tmp_path / "out"
    ok = _module_run(tmp_path, "run", str(cfg), "--quiet", "--out", str(out))
    assert ok.returncode == 0, ok.stderr
    assert ok.stdout.rstrip().splitlines()[-1].startswith("wall time ")  # the report, printed in full
    folder = out / "radius"
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["partial"] is False and summary["checks"][0]["status"] == "pass"
    assert sorted(summary["files"]) == sorted(
        p.name for p in folder.iterdir() if p.is_file() and p.name != "summary.json"
    )
    assert (folder / "radius.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    bad = _module_run(tmp_path, "run", str(tmp_path / "missing.yaml"), "--quiet", "--out", str(out))
    assert bad.returncode == 2 and bad.stdout == ""
    assert_one_error_line(bad.stderr, "missing.yaml")


def test_python_m_freezes_the_gc_only_after_the_command() -> None:
    """The command runs with the garbage collector on; only its exit switches it off (and atexit still runs)."""
    code = (
        "import atexit, gc, runpy, sys\n"
        "import ringchain_ida.runner.cli as cli\n"
        "real = cli.main\n"
        "def main(argv=None):\n"
        "    print('during', gc.isenabled())\n"
        "    return 3\n"
        "cli.main = main\n"
        "atexit.register(lambda: print('atexit ran'))\n"
        "sys.argv = ['ringchain_ida', 'list']\n"
        "try:\n    runpy.run_module('ringchain_ida', run_name='__main__', alter_sys=True)\n"
        "except SystemExit as e:\n    print('code', e.code, gc.isenabled(), gc.get_freeze_count() > 0)\n"
    )
    assert _python(code).split("\n") == ["during True", "code 3 False True", "atexit ran"]
