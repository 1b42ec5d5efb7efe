"""Faults: Ctrl-C and SIGTERM keep the points computed so far, never replace a complete result,
leave no temporary folder; stale ones of a killed run are removed at the next start.

The signal tests run the command line as a subprocess on small configs (N = 200, 400) and
send the signal once the progress lines on stderr show that points were computed.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
import types
from pathlib import Path

import pytest
import yaml

from ringchain_ida import SolverError
from ringchain_ida.experiments.base import ExperimentAborted
from ringchain_ida.runner import signals
from ringchain_ida.runner.cli import main
from ringchain_ida.runner.results import clean_stale

ROOT = Path(__file__).resolve().parent.parent

SWEEP = {  # ~4 ms a point at N = 200: 1001 + 751 points take ~7 s, the signal comes after ~100
    "name": "sweep",
    "units": "absolute",  # F values as written (the fault handling is under test, not the units)
    "model": {"N": 200},
    "panels": [
        {"id": "s", "kind": "sweep", "parameter": "F", "start": 0.0, "stop": 2.0, "step": 0.002, "back_to": 0.5}
    ],
}
PROFILES = {  # a short sweep (to know when it is done), then a profiles panel ramping F in 0.05 steps
    "name": "prof",
    "units": "absolute",
    "model": {"N": 400},
    "panels": [
        {"id": "s", "kind": "sweep", "parameter": "F", "start": 0.0, "stop": 0.3, "step": 0.01},
        # fine ramp steps: the compiled kernels made the 0.05 ramp end before the signal lands in it
        {"id": "p", "kind": "profiles", "parameter": "F", "values": [0.0, 1.6, 0.0, 1.6, 0.0], "step": 0.001},
    ],
}


def write(tmp_path: Path, data: dict, name: str = "c.yaml") -> Path:
    p = tmp_path / name
    p.write_text(yaml.safe_dump(data), encoding="utf-8")
    return p


def tmp_leftovers(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.name.endswith(".tmp"))


def cli(*argv: str | Path) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=str(ROOT), OMP_NUM_THREADS="1")
    env.pop("CI", None)
    return subprocess.Popen(
        [sys.executable, "-m", "ringchain_ida", "run", *map(str, argv)],
        cwd=ROOT,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def signal_after(
    proc: subprocess.Popen, needle: str, sig: int, delay: float = 0.0, timeout: float = 60.0
) -> tuple[int, str]:
    """Send ``sig`` once a stderr line contains ``needle`` (plus ``delay``); (exit code, stderr)."""
    lines = []
    t0 = time.monotonic()
    assert proc.stderr is not None
    for line in proc.stderr:
        lines.append(line)
        if needle in line:
            time.sleep(delay)
            proc.send_signal(sig)
            break
        assert time.monotonic() - t0 < timeout, "".join(lines)
    else:
        proc.wait(timeout)
        pytest.fail(f"the run ended before {needle!r}: {''.join(lines)}")
    rest = proc.stderr.read()
    proc.wait(timeout)
    proc.stdout.close()  # type: ignore[union-attr]
    proc.stderr.close()
    return proc.returncode, "".join(lines) + rest


@pytest.fixture(scope="module")
def complete(tmp_path_factory) -> Path:
    """A complete earlier result of SWEEP (a short range), to be left untouched by the interrupted runs."""
    d = tmp_path_factory.mktemp("complete")
    cfg = write(d, SWEEP)
    proc = cli(cfg, "--out", d / "out", "--quiet", "--set", "panels.s.stop=0.01", "--set", "panels.s.back_to=0")
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    assert json.loads((d / "out" / "sweep" / "summary.json").read_text())["partial"] is False
    return d / "out"


@pytest.mark.parametrize(
    "sig, code, what", [(signal.SIGINT, 130, "interrupted (Ctrl-C)"), (signal.SIGTERM, 143, "terminated (SIGTERM)")]
)
def test_signal_in_a_sweep_keeps_the_points(tmp_path, complete, sig, code, what):
    out = tmp_path / "out"
    shutil.copytree(complete, out)
    before = {p.name: p.read_bytes() for p in (out / "sweep").iterdir() if p.is_file()}
    got, err = signal_after(cli(write(tmp_path, SWEEP), "--out", out), "F sweep: 101/1001", sig)
    assert got == code, err
    partial = out / "sweep" / "partial"
    assert f"error: panel s: {what} after F = " in err and f"partial result in {partial}" in err
    assert "Traceback" not in err
    s = json.loads((partial / "summary.json").read_text())
    assert s["partial"] is True and what in s["reason"]
    rows = (partial / "s_sweep_aborted.csv").read_text().splitlines()[1:]
    assert len(rows) >= 101  # every point computed before the signal
    assert [float(r.split(",")[0]) for r in rows[:3]] == [0.0, 0.002, 0.004]
    assert {p.name: p.read_bytes() for p in (out / "sweep").iterdir() if p.is_file()} == before  # not replaced
    assert tmp_leftovers(tmp_path) == []


def test_ctrl_c_in_a_profiles_panel(tmp_path):
    """The profiles panel's ramp used to leak LegAborted: exit 1, 'internal error', an empty partial."""
    out = tmp_path / "out"
    got, err = signal_after(cli(write(tmp_path, PROFILES), "--out", out), "F sweep: 31/31", signal.SIGINT, delay=0.5)
    assert got == 130, err
    assert "internal error" not in err and "error: panel p: interrupted (Ctrl-C) after F = " in err
    partial = out / "prof" / "partial"
    s = json.loads((partial / "summary.json").read_text())
    assert s["partial"] is True and s["files"] == ["s_sweep_up.csv", "p_aborted_leg.csv"]
    assert len((partial / "s_sweep_up.csv").read_text().splitlines()) == 32  # the finished panel
    assert len((partial / "p_aborted_leg.csv").read_text().splitlines()) >= 2  # the ramp's points so far
    assert tmp_leftovers(tmp_path) == []


# ---------------------------------------------------------------------------------------------
# in-process: the real radius panel at N = 64 (fast), figures faked


RADIUS = {"name": "radius", "model": {"N": 64}, "panels": [{"kind": "radius_vs_P", "id": "r", "P": [0.002, 0.01]}]}


@pytest.fixture
def fake_plots(monkeypatch):
    """plots.render replaced; ``state.hook`` runs inside it (while the results are being written)."""
    state = types.SimpleNamespace(hook=None)

    def render(config, result, outdir: Path) -> list[Path]:
        p = outdir / f"{config.name}.png"
        p.write_bytes(b"\x89PNG fake")
        if state.hook is not None:
            state.hook()
        return [p]

    plots = types.ModuleType("ringchain_ida.runner.plots")
    plots.render = render
    monkeypatch.setitem(sys.modules, "ringchain_ida.runner.plots", plots)
    return state


def test_sigterm_while_writing_leaves_no_temp_folder(tmp_path, capsys, fake_plots):
    out = tmp_path / "out"
    cfg = write(tmp_path, RADIUS)
    assert main(["run", str(cfg), "--out", str(out), "--quiet"]) == 0
    before = {p.name: p.read_bytes() for p in (out / "radius").iterdir()}
    capsys.readouterr()

    def sigterm() -> None:
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(1.0)  # the handler raises here
        raise AssertionError("SIGTERM did not stop the run")

    fake_plots.hook = sigterm
    assert main(["run", str(cfg), "--out", str(out), "--quiet"]) == 143
    err = capsys.readouterr().err
    assert err.strip() == (
        f"error: terminated (SIGTERM) while writing the results; partial result in {out / 'radius' / 'partial'}"
    )
    assert {p.name: p.read_bytes() for p in (out / "radius").iterdir() if p.is_file()} == {
        k: v for k, v in before.items() if k != "partial"
    }
    assert tmp_leftovers(tmp_path) == []
    s = json.loads((out / "radius" / "partial" / "summary.json").read_text())
    assert s["partial"] is True and "r_radius.csv" in s["files"]  # the data computed is kept
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # main() put the default back


def test_stale_temp_folders_are_removed_at_start(tmp_path, capsys, fake_plots):
    out = tmp_path / "out"
    (out / "radius").mkdir(parents=True)
    dead = 2**22 + 12345  # above Linux's largest pid: no such process
    stale = [
        out / f".radius.{dead}.k2j3h4.tmp",
        out / f".radius.{dead}.x1y2.old.tmp",
        out / ".radius.abcd12.tmp",
        out / "radius" / f".partial.{dead}.qwerty.tmp",
    ]
    for p in stale:
        (p / "half").mkdir(parents=True)
    live = out / f".radius.{os.getpid()}.zzz.tmp"  # a writer that still runs: kept
    other = out / f".radius2.{dead}.abc.tmp"  # another config's: kept
    for p in (live, other):
        p.mkdir()
    assert main(["run", str(write(tmp_path, RADIUS)), "--out", str(out), "--quiet"]) == 0
    assert [p for p in stale if p.exists()] == []
    assert live.exists() and other.exists()
    assert clean_stale(out / "radius") == []


def test_signal_recorded_when_a_library_turns_it_into_a_failure(tmp_path, capsys, monkeypatch, fake_plots):
    """A solver whose callback swallows the KeyboardInterrupt into a failure flag still gives exit 130."""
    import ringchain_ida.runner.execute as execute

    def run_config(config, progress):
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(1.0)
        except KeyboardInterrupt:
            err = SolverError("relax", -8, "the right-hand side failed unrecoverably")
            from ringchain_ida.experiments.base import ExperimentResult

            raise ExperimentAborted(f"panel r: {err}", ExperimentResult()) from None
        raise AssertionError("no SIGINT")

    monkeypatch.setattr(execute, "run_config", run_config)
    assert main(["run", str(write(tmp_path, RADIUS)), "--out", str(tmp_path / "out"), "--quiet"]) == 130
    assert "partial result in" in capsys.readouterr().err
    assert signals.exit_code(signal.SIGTERM) == 143 and signals.exit_code(signal.SIGINT) == 130


def test_ctrl_c_in_profiles_ramp_in_process(monkeypatch):
    """execute.run_config turns the sweep's LegAborted into the partial-result path (deterministic)."""
    from ringchain_ida.runner.config import validate
    from ringchain_ida.runner.execute import run_config
    from ringchain_ida.solvers.steady import SteadySolver

    config = validate(
        {
            "name": "p",
            "model": {"N": 64},
            "panels": [
                {"id": "r", "kind": "radius_vs_P", "P": [0.01]},
                {"id": "p", "kind": "profiles", "parameter": "F", "values": [0.0, 1.0]},
            ],
        }
    )
    real, calls = SteadySolver.polish_only, []

    def polish(self, *a, **k):  # Newton steps of the ramp: Ctrl-C on the 6th
        calls.append(1)
        if len(calls) == 6:
            raise KeyboardInterrupt
        return real(self, *a, **k)

    monkeypatch.setattr(SteadySolver, "polish_only", polish)
    with pytest.raises(ExperimentAborted) as info:
        run_config(config)
    res = info.value.result
    assert info.value.reason.startswith("panel p: interrupted (Ctrl-C) after F = ")
    assert res.partial and [t.name for t in res.tables] == ["r_radius", "p_aborted_leg"]
    assert len(res.tables[1].rows) == 5  # the five ramp points before the interrupt
    assert isinstance(info.value.__cause__.__cause__, KeyboardInterrupt)
