"""The committed gallery ``results/`` is in step with the code and the configs.

Each ``results/<name>/summary.json`` records ``provenance.source_hash``, the sha256 of the
package's ``.py`` files and the config file it was run from (``runner/results.py``,
:func:`source_hash`).  A change to the code or to a config without regenerating the gallery
fails here, naming the config and the command that regenerates it:

    python -m ringchain_ida gallery                      # every config, then results/README.md
    python -m ringchain_ida gallery configs/<name>.yaml  # one config, then results/README.md

While changing code locally, ``RINGCHAIN_SKIP_GALLERY=1`` skips these tests; CI (``CI`` set)
runs them regardless.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from ringchain_ida.runner.progress import in_ci
from ringchain_ida.runner.results import source_hash

ROOT = Path(__file__).resolve().parent.parent
GALLERY = ROOT / "results"
CONFIGS = sorted((ROOT / "configs").glob("*.yaml"))
SUMMARIES = sorted(GALLERY.glob("*/summary.json"))

if os.environ.get("RINGCHAIN_SKIP_GALLERY", "").strip() not in ("", "0") and not in_ci():
    pytest.skip(
        "RINGCHAIN_SKIP_GALLERY is set (local development only; CI runs the gallery check)", allow_module_level=True
    )


def _regenerate(name: str) -> str:
    return f"python -m ringchain_ida gallery configs/{name}.yaml (then commit results/)"


def test_every_config_is_in_the_gallery():
    missing = [c.stem for c in CONFIGS if not (GALLERY / c.stem / "summary.json").is_file()]
    assert not missing, f"no gallery result for {missing}: run {_regenerate(missing[0])}"


@pytest.mark.parametrize("summary", SUMMARIES, ids=[s.parent.name for s in SUMMARIES])
def test_gallery_result_is_current(summary: Path):
    name = summary.parent.name
    s = json.loads(summary.read_text(encoding="utf-8"))
    prov = s.get("provenance") or {}
    config = ROOT / "configs" / (prov.get("config_file") or f"{name}.yaml")
    assert config.is_file(), f"results/{name}: its config {config.name} is gone: remove results/{name}/"
    assert not s.get("partial"), f"results/{name} is a partial result: {_regenerate(name)}"
    assert not prov.get("overrides"), f"results/{name} was run with --set {prov['overrides']}: {_regenerate(name)}"
    recorded, current = prov.get("source_hash"), source_hash(config)
    assert recorded == current, (
        f"results/{name} is stale: its source_hash {str(recorded)[:12]} is not the current code's and "
        f"configs/{config.name}'s {current[:12]}; regenerate with {_regenerate(name)}"
    )


@pytest.mark.parametrize("summary", SUMMARIES, ids=[s.parent.name for s in SUMMARIES])
def test_every_gallery_null_has_its_reason(summary: Path):
    """A quantity not computed is null *with its reason* (``experiments.base.set_null``), in every shipped result."""
    from ringchain_ida.runner.checks import NO_REASON, nulls

    results = json.loads(summary.read_text(encoding="utf-8"))["results"]
    bare = [path for path, why in nulls(results) if why == NO_REASON]
    assert not bare, f"results/{summary.parent.name}: null without a reason at {bare[:5]}"


def test_source_hash_follows_code_and_config(tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("name: a\n")
    h = source_hash(cfg)
    assert h == source_hash(cfg) and len(h) == 64
    cfg.write_text("name: b\n")
    assert source_hash(cfg) != h
    assert source_hash(cfg, ["model.N=64"]) != source_hash(cfg)
    copy = tmp_path / "elsewhere.yaml"  # contents only: the file's name and place do not count
    copy.write_text("name: b\n")
    assert source_hash(copy) == source_hash(cfg)
