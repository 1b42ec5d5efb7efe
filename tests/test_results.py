"""The results folder (atomic writes, partial results, CSV, summary) and the checks."""

from __future__ import annotations

import json
import math
import os
import time
from pathlib import Path

import numpy as np
import pytest

from ringchain_ida.experiments.base import ExperimentResult, Table
from ringchain_ida.runner import checks as checks_mod
from ringchain_ida.runner import results as results_mod
from ringchain_ida.runner.checks import evaluate, failed, format_table, lookup
from ringchain_ida.runner.results import (
    atomic_write_bytes,
    atomic_write_text,
    git_info,
    jsonable,
    provenance,
    table_csv,
    write_results,
)
from ringchain_ida.runner.schema import Config


def make_config(expect=(), name: str = "demo") -> Config:
    return Config.model_validate(
        {
            "name": name,
            "title": "t",
            "model": {"N": 64},
            "panels": [{"kind": "radius_vs_P", "id": "radius", "P": [0.002, 0.01]}],
            "expect": list(expect),
        }
    )


def make_result(R: float = 1.0, partial: bool = False) -> ExperimentResult:
    t = Table("radius", ["P", "R", "R_theory"], ["1", "length", "length"])
    t.add(0.002, R, 1.0)
    t.add(0.01, 2.0 * R, np.float64(2.0))
    return ExperimentResult(
        results={"R": R, "radius": {"R": [R, 2 * R]}},
        tables=[t],
        stats={"rhs_evals": 120, "newton_iters": 7},
        partial=partial,
        reason="relax failed (flag -4): too much work" if partial else None,
    )


def leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.rglob("*") if p.name.endswith(".tmp"))


# ---------------------------------------------------------------------------------------------
# atomic files


def test_atomic_write_text_and_bytes(tmp_path):
    p = tmp_path / "a.txt"
    atomic_write_text(p, "héllo\n")
    assert p.read_text(encoding="utf-8") == "héllo\n"
    atomic_write_bytes(p, b"\x00\x01")
    assert p.read_bytes() == b"\x00\x01"
    assert leftovers(tmp_path) == []


def test_atomic_write_failure_keeps_old_file(tmp_path, monkeypatch):
    p = tmp_path / "summary.json"
    p.write_text("old complete summary")

    def boom(fd):
        raise OSError("disk full")

    monkeypatch.setattr(results_mod.os, "fsync", boom)
    with pytest.raises(OSError, match="disk full"):
        atomic_write_text(p, "new half-written summary")
    assert p.read_text() == "old complete summary"
    assert leftovers(tmp_path) == []


# ---------------------------------------------------------------------------------------------
# the results folder


def test_write_results_contents(tmp_path):
    cfg = make_config([{"quantity": "R", "value": 1.0, "tol": 0.1, "source": "Eq. 3"}])
    res = make_result()
    res.results["bad"] = float("nan")
    res.results["big"] = float("inf")
    res.results["arr"] = np.array([1.0, 2.0])
    res.results["n"] = np.int64(3)

    def figures(d: Path) -> list[Path]:
        (d / "demo.png").write_bytes(b"\x89PNG fake")
        return [d / "demo.png"]

    rows = evaluate(cfg, res.results)
    t0 = time.time()
    out = write_results(tmp_path / "demo", cfg, res, rows, t0, 1.2345, figures_from=figures)
    assert out == tmp_path / "demo"
    assert sorted(p.name for p in out.iterdir()) == ["demo.png", "radius.csv", "summary.json"]
    assert leftovers(tmp_path) == []

    text = (out / "summary.json").read_text()
    s = json.loads(text, parse_constant=lambda c: pytest.fail(f"non-strict JSON constant {c}"))
    assert set(s) >= {"name", "config", "results", "checks", "partial", "reason", "stats", "provenance", "files"}
    assert s["name"] == "demo" and s["partial"] is False and s["reason"] is None
    assert s["files"] == ["radius.csv", "demo.png"]
    # resolved config: defaults filled in
    assert s["config"]["model"] == {
        "N": 64,
        "K": 64.0,
        "P": 0.01,
        "K_prime": 0.0,
        "F": 0.0,
        "phi0": 0.0,
        "kind": "planar",
        "clamp_rule": "symmetric",
        "kappa": 0.0,
    }
    assert s["config"]["solver"]["symmetry"] == "quarter" and s["config"]["output"]["dpi"] == 120
    assert s["results"]["radius"]["R"] == [1.0, 2.0]
    assert s["results"]["bad"] is None and s["results"]["big"] == "inf"
    assert s["results"]["arr"] == [1.0, 2.0] and s["results"]["n"] == 3
    assert s["stats"] == {"rhs_evals": 120, "newton_iters": 7}
    assert s["checks"][0]["status"] == "pass" and s["checks"][0]["quantity"] == "R"
    prov = s["provenance"]
    for key in (
        "ringchain_ida",
        "git",
        "python",
        "numpy",
        "scipy",
        "scikit-sundae",
        "sundials4py",
        "platform",
        "machine",
        "start_time",
        "wall_time_s",
    ):
        assert key in prov, key
    assert prov["wall_time_s"] == pytest.approx(1.2345, abs=1e-3)
    assert prov["start_time"].endswith("+00:00") and prov["start_time"][:4].isdigit()
    assert prov["numpy"] == np.__version__


def test_csv_header_and_values(tmp_path):
    t = Table("curve", ["F", "X", "stable"], ["force", "length", ""])
    t.add(0.1, 1.0 / 3.0, 1)
    t.add(0.2, float("nan"), 0)
    text = table_csv(t)
    lines = text.splitlines()
    assert lines[0] == "F [force],X [length],stable"
    assert lines[1] == f"0.1,{1.0 / 3.0!r},1.0"
    assert lines[2] == "0.2,nan,0.0"
    p = tmp_path / "c.csv"
    p.write_text(text)
    a = np.genfromtxt(p, delimiter=",", skip_header=1)
    assert a.shape == (2, 3) and a[0, 1] == 1.0 / 3.0 and math.isnan(a[1, 1])


def test_table_file_names_are_safe_and_unique(tmp_path):
    res = ExperimentResult(tables=[Table("a/b", ["x"], [""]), Table("a/b", ["x"], [""]), Table("summary", ["x"], [""])])
    out = write_results(tmp_path / "demo", make_config(), res, [], time.time(), 0.0)
    assert sorted(p.name for p in out.iterdir()) == ["a_b-2.csv", "a_b.csv", "summary-2.csv", "summary.json"]


def test_complete_result_replaces_complete(tmp_path):
    cfg = make_config()
    out = tmp_path / "demo"
    write_results(out, cfg, make_result(1.0), [], time.time(), 0.0)
    (out / "stale.csv").write_text("from an old version")
    write_results(out, cfg, make_result(5.0), [], time.time(), 0.0)
    assert json.loads((out / "summary.json").read_text())["results"]["R"] == 5.0
    assert not (out / "stale.csv").exists()
    assert leftovers(tmp_path) == []


@pytest.mark.parametrize("where", ["figures", "csv", "summary", "swap"])
def test_failure_mid_write_keeps_old_result(tmp_path, monkeypatch, where):
    cfg = make_config()
    out = tmp_path / "demo"
    write_results(out, cfg, make_result(1.0), [], time.time(), 0.0)
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    figures = None
    if where == "figures":

        def figures(d: Path) -> list[Path]:
            (d / "half.png").write_bytes(b"half")
            raise RuntimeError("matplotlib exploded")
    elif where == "csv":
        monkeypatch.setattr(results_mod, "table_csv", lambda t: (_ for _ in ()).throw(RuntimeError("boom")))
    elif where == "summary":
        real = results_mod.atomic_write_text

        def fail_summary(path, text):
            if Path(path).name == "summary.json":
                Path(path).write_text(text[: len(text) // 2])  # a torn write ...
                raise OSError("disk full")  # ... then the failure
            real(path, text)

        monkeypatch.setattr(results_mod, "atomic_write_text", fail_summary)
    else:
        real_replace = os.replace

        def fail_swap(src, dst):
            if Path(dst) == out and Path(src).name != "demo":
                raise OSError("rename failed")
            real_replace(src, dst)

        monkeypatch.setattr(results_mod.os, "replace", fail_swap)

    with pytest.raises((RuntimeError, OSError)):
        write_results(out, cfg, make_result(9.0), [], time.time(), 0.0, figures_from=figures)
    after = {p.name: p.read_bytes() for p in out.iterdir()}
    assert after == before
    assert json.loads((out / "summary.json").read_text())["results"]["R"] == 1.0
    assert leftovers(tmp_path) == []


def test_partial_goes_to_partial_and_keeps_complete(tmp_path):
    cfg = make_config()
    out = tmp_path / "demo"
    write_results(out, cfg, make_result(1.0), [], time.time(), 0.0)
    complete = (out / "summary.json").read_bytes()

    folder = write_results(out, cfg, make_result(7.0, partial=True), [], time.time(), 0.0)
    assert folder == out / "partial"
    assert (out / "summary.json").read_bytes() == complete
    s = json.loads((folder / "summary.json").read_text())
    assert s["partial"] is True and s["reason"] == "relax failed (flag -4): too much work"
    assert s["results"]["R"] == 7.0
    assert (folder / "radius.csv").read_text().startswith("P [1],R [length],R_theory [length]\n")

    # a second partial replaces the first; a complete result removes the stale partial
    write_results(out, cfg, ExperimentResult(partial=True, reason="interrupted"), [], time.time(), 0.0)
    assert json.loads((folder / "summary.json").read_text())["reason"] == "interrupted"
    assert not (folder / "radius.csv").exists()
    write_results(out, cfg, make_result(2.0), [], time.time(), 0.0)
    assert not folder.exists()
    assert leftovers(tmp_path) == []


def test_partial_without_earlier_result(tmp_path):
    folder = write_results(tmp_path / "demo", make_config(), make_result(partial=True), [], time.time(), 0.0)
    assert (folder / "summary.json").exists() and not (tmp_path / "demo" / "summary.json").exists()


def test_default_outdir(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    out = write_results(None, make_config(name="xyz"), make_result(), [], time.time(), 0.0)
    assert out == Path("runs") / "xyz" and (tmp_path / "runs" / "xyz" / "summary.json").exists()


# ---------------------------------------------------------------------------------------------
# provenance


def test_git_info_in_this_repo():
    info = git_info()
    if info is None:
        pytest.skip("package not in a git checkout")
    assert len(info["commit"]) == 40 and int(info["commit"], 16) >= 0
    assert isinstance(info["dirty"], bool)


def test_provenance_without_git(monkeypatch):
    def no_git(*a, **k):
        raise FileNotFoundError("git")

    monkeypatch.setattr(results_mod.subprocess, "run", no_git)
    p = provenance(0.0, 2.0)
    assert p["git"] is None and p["start_time"] == "1970-01-01T00:00:00+00:00" and p["wall_time_s"] == 2.0


def test_git_info_outside_a_repo(tmp_path, monkeypatch):
    monkeypatch.setenv("GIT_CEILING_DIRECTORIES", str(tmp_path.parent))
    assert git_info(tmp_path) is None


def test_jsonable():
    assert jsonable({"a": (np.float32(1.5), np.bool_(True)), 1: {float("-inf")}}) == {"a": [1.5, True], "1": ["-inf"]}


# ---------------------------------------------------------------------------------------------
# checks


RESULTS = {
    "R": 1.02,
    "R_theory": 1.0,
    "fold": {"F": [0.5, 1.25], "X": 3.0},
    "by_P": {"0.002": {"R": 2.0}},
    "label": "split",
    "nan": float("nan"),
    "np": np.float64(4.0),
}


def ex(quantity, value, tol=0.05, deviation=None):
    return {
        "quantity": quantity,
        "value": value,
        "tol": tol,
        "source": "paper",
        "tol_reason": "why",
        "deviation": deviation,
    }


def test_lookup_paths():
    assert lookup(RESULTS, "fold.F.1") == 1.25
    assert lookup(RESULTS, "fold.F[0]") == 0.5
    assert lookup(RESULTS, "fold.F.-1") == 1.25
    assert lookup(RESULTS, "by_P.0.002.R") == 2.0
    for bad, msg in [
        ("fold.G", "no key 'G' in fold"),
        ("fold.F.2", "has 2 entries"),
        ("fold.F.x", "not an index"),
        ("R.x", "is a float"),
        ("zzz", "no key 'zzz'"),
    ]:
        with pytest.raises(LookupError, match=msg):
            lookup(RESULTS, bad)


def test_check_statuses():
    cfg = make_config(
        [
            ex("R", 1.0),  # pass
            ex("R", 1.5),  # fail
            ex("R", 1.5, deviation="the paper reads the radius off the figure"),  # known deviation
            ex("R", 1.0, deviation="listed, but passes"),  # pass, noted
            ex("fold.F.1", 1.25, tol=0.0),  # pass, list index, tol 0
            ex("R", "R_theory"),  # pass, value is a path
            ex("R", "R_missing"),  # missing reference
            ex("fold.G", 1.0),  # missing quantity
            ex("label", 1.0),  # not a number -> missing
            ex("nan", 1.0),  # not finite -> fail
            ex("np", "1e-3", tol=5.0),  # numpy value; '1e-3' is a number, not a path
            ex("by_P.0.002.R", 2.0),  # key with dots
        ]
    )
    rows = evaluate(cfg, RESULTS)
    assert [r["status"] for r in rows] == [
        "pass",
        "fail",
        "known deviation",
        "pass",
        "pass",
        "pass",
        "missing",
        "missing",
        "missing",
        "fail",
        "pass",
        "pass",
    ]
    assert rows[0]["measured"] == 1.02 and rows[0]["difference"] == pytest.approx(0.02)
    assert rows[0]["expected"] == 1.0 and rows[0]["tol"] == 0.05
    assert rows[0]["source"] == "paper" and rows[0]["tol_reason"] == "why"
    assert rows[2]["deviation"] == rows[2]["note"] == "the paper reads the radius off the figure"
    assert rows[5]["expected"] == 1.0 and rows[5]["reference"] == "R_theory"
    assert "R_missing" in rows[6]["note"] and "not found" in rows[6]["note"]
    assert "no key 'G' in fold" in rows[7]["note"]
    assert "not a number" in rows[8]["note"]
    assert rows[10]["expected"] == 1e-3
    assert [(r["quantity"], r["status"]) for r in failed(rows)] == [
        ("R", "fail"),
        ("R", "missing"),
        ("fold.G", "missing"),
        ("label", "missing"),
        ("nan", "fail"),
    ]
    for r in rows:
        assert set(r) >= {
            "quantity",
            "expected",
            "tol",
            "measured",
            "difference",
            "status",
            "source",
            "tol_reason",
            "deviation",
        }


def test_format_table():
    cfg = make_config([ex("R", 1.0), ex("R", 1.5, deviation="figure reading"), ex("fold.G", 1.0)])
    text = format_table(evaluate(cfg, RESULTS))
    lines = text.splitlines()
    assert lines[0].split() == ["quantity", "expected", "tolerance", "measured", "status"]
    assert lines[2].split() == ["R", "1", "±0.05", "1.02", "pass"]
    assert "known deviation [1]" in lines[3] and "missing [2]" in lines[4]
    assert lines[5] == "[1] figure reading" and lines[6].startswith("[2] quantity 'fold.G' not found")
    assert lines[-1] == "1 pass, 1 known deviation, 1 missing"
    # aligned: the status column starts at the same offset on every row
    col = lines[0].index("status")
    assert all(line[col - 2 : col] == "  " and line[col] != " " for line in lines[2:5])
    assert format_table([]) == "(no checks)"


def test_checks_module_statuses():
    assert checks_mod.FAILING == ("fail", "missing")
