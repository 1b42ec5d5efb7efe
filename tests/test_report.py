"""The gallery page (``report``): built from summaries written in a temporary results folder."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from ringchain_ida.experiments.base import ExperimentResult, Table
from ringchain_ida.runner.checks import evaluate
from ringchain_ida.runner.cli import main
from ringchain_ida.runner.config import validate
from ringchain_ida.runner.report import render_report, write_report
from ringchain_ida.runner.results import write_results

DEVIATION = "our release threshold is the exact closed form, one step above the paper's"


def _config(name: str, expect: list[dict]) -> dict:
    return {
        "name": name,
        "title": f"Figure {name}: a test",
        "model": {"N": 64},
        "panels": [{"kind": "sweep", "id": "b_sweep", "parameter": "F", "start": 0.0, "stop": 1.0, "step": 0.1}],
        "expect": expect,
    }


def _write(
    root: Path, name: str, results: dict, expect: list[dict], partial: bool = False, figures: tuple[str, ...] = ()
) -> Path:
    config = validate(_config(name, expect))
    t = Table("b_sweep_up", ["F", "X"], ["force", "length"])
    t.add(0.0, 1.0)
    res = ExperimentResult(results=results, tables=[t], partial=partial, reason="interrupted" if partial else None)

    def figs(d: Path) -> list[Path]:
        for f in figures:
            (d / f).write_bytes(b"\x89PNG\r\n\x1a\n")
        return [d / f for f in figures]

    return write_results(
        root / name, config, res, evaluate(config, results), 0.0, 1.5, figures_from=figs if figures else None
    )


@pytest.fixture
def results(tmp_path: Path) -> Path:
    root = tmp_path / "results"
    _write(
        root,
        "fig10",
        {"fold_F": 1.689},
        [{"quantity": "fold_F", "value": 1.685, "tol": 0.005, "source": "Sec. II, F = 1.685"}],
        figures=("fig10.png",),
    )
    _write(
        root,
        "fig2",
        {"upper_critical_F": 1.685, "exact": {"release_F": 1.6015, "release_theory": 1.6015}},
        [
            {"quantity": "upper_critical_F", "value": 1.685, "tol": 0.005, "source": "Sec. II | grid"},
            {"quantity": "exact.release_F", "value": 1.595, "tol": 0.005, "source": "Sec. II", "deviation": DEVIATION},
            {"quantity": "exact.release_F", "value": "exact.release_theory", "tol": 1e-8, "source": "closed form"},
            {"quantity": "r_before_split", "value": 0.503, "tol": 0.03, "source": "Sec. II"},
            {"quantity": "exact.fold_F", "value": 1.0, "tol": 0.1, "relation": "greater", "source": "x"},
        ],
        figures=("fig2.png", "a_strip.png", "movie.gif"),
    )
    _write(root, "cut", {}, [], partial=True)
    (root / ".fig2.abc.tmp").mkdir()  # a staging folder is not a result
    (root / "notes").mkdir()  # nor a folder without a summary
    return root


def test_page_lists_every_config_in_natural_order(results: Path) -> None:
    text, warnings = render_report(results)
    assert warnings == []
    heads = re.findall(r"^## (\S+)", text, flags=re.M)
    assert heads == ["cut", "fig2", "fig10"]
    assert "generated" in text.lower().splitlines()[0] and "do not edit" in text
    assert "| [fig2](#fig2) | Figure fig2: a test | 2 pass, 1 known deviation, 2 missing | 1.5 s |" in text


def test_checks_table_rows(results: Path) -> None:
    text, _ = render_report(results)
    fig2 = text.split("## fig2")[1].split("## fig10")[0]
    rows = [line for line in fig2.splitlines() if line.startswith("| `")]
    assert len(rows) == 5
    up, dev, ref, missing, greater = rows
    assert "sweep grid" in up and "1.685" in up and "±0.005" in up and "| pass |" in up
    assert "Sec. II \\| grid" in up  # pipes escaped
    assert "exact" in dev and "known deviation [1]" in dev and "1.595" in dev and "1.6015" in dev
    assert "`exact.release_theory` = 1.6015" in ref and "| pass |" in ref
    assert "**MISSING**" in missing
    assert "**MISSING**" in greater and "> +0.1" in greater
    notes = re.findall(r"^(\d+)\. (.*)$", fig2, flags=re.M)
    assert notes[0] == ("1", DEVIATION)
    assert any("r_before_split" in n for _, n in notes)
    assert "Checks: 2 pass, 1 known deviation, 2 missing." in fig2


def test_figures_and_data_links_resolve(results: Path, tmp_path: Path) -> None:
    for page in (results / "README.md", tmp_path / "docs" / "gallery.md"):
        path, n, warnings = write_report(results, page)
        assert path == page and n == 3 and warnings == []
        text = page.read_text()
        links = re.findall(r"\]\(([^)#]+)\)", text)
        assert links, text
        for link in links:
            assert (page.parent / link).resolve().is_file(), link
        figs = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
        assert [Path(f).name for f in figs] == ["fig2.png", "a_strip.png", "movie.gif", "fig10.png"]
        assert any(link.endswith("fig2/b_sweep_up.csv") for link in links)


def test_partial_result_is_marked(results: Path) -> None:
    text, _ = render_report(results)
    cut = text.split("## cut")[1].split("## fig2")[0]
    assert "**PARTIAL result** (interrupted)" in cut and "partial/summary.json" in cut
    assert "| [cut](#cut) (partial) |" in text


def test_unreadable_summary_is_a_warning(results: Path) -> None:
    (results / "broken").mkdir()
    (results / "broken" / "summary.json").write_text("{not json")
    text, warnings = render_report(results)
    assert len(warnings) == 1 and "broken" in warnings[0]
    assert "## broken" not in text and "## fig2" in text


def test_regenerated_from_summaries_only(results: Path) -> None:
    first, _ = render_report(results)
    s = json.loads((results / "fig10" / "summary.json").read_text())
    s["checks"][0]["status"] = "fail"
    (results / "fig10" / "summary.json").write_text(json.dumps(s))
    second, _ = render_report(results)
    assert first != second and "**FAIL**" in second.split("## fig10")[1]


def test_cli_report(results: Path, tmp_path: Path, capsys) -> None:
    assert main(["report", "--results", str(results)]) == 0
    assert "wrote" in capsys.readouterr().out and (results / "README.md").is_file()
    out = tmp_path / "page.md"
    assert main(["report", "--results", str(results), "--out", str(out)]) == 0 and out.is_file()
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["report", "--results", str(empty)]) == 1
    assert "no " in capsys.readouterr().err
    assert main(["report", "--results", str(tmp_path / "nope")]) == 2
