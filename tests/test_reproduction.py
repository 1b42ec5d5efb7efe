"""Reproduction checks: every config in configs/ runs and passes its ``expect`` entries.

This is `python -m ringchain_ida check configs/*.yaml`, run config by config so a
failure names its figure.  Each config states its tolerances and their reasons;
known deviations from the paper are reported, not failed (see README).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from ringchain_ida.runner.cli import main

CONFIGS = sorted((Path(__file__).resolve().parent.parent / "configs").glob("*.yaml"))


@pytest.mark.slow
@pytest.mark.parametrize("config", CONFIGS, ids=[c.stem for c in CONFIGS])
def test_config_reproduces(config: Path, tmp_path: Path) -> None:
    code = main(["check", str(config), "--out", str(tmp_path), "--quiet"])
    summary = json.loads((tmp_path / config.stem / "summary.json").read_text())
    failing = [c for c in summary["checks"] if c["status"] in ("fail", "missing")]
    assert code == 0, f"{config.name}: failing checks {failing}"
    assert summary["checks"], "a reproduction config without checks checks nothing"
    assert not summary["partial"]
