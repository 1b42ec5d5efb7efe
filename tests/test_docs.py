"""The config reference is generated from the schema: the committed file must be up to date."""

from __future__ import annotations

from pathlib import Path

from pydantic import BaseModel

from ringchain_ida.runner import docs, schema

REFERENCE = Path(__file__).resolve().parent.parent / "docs" / "config_reference.md"


def test_committed_reference_is_not_stale() -> None:
    assert REFERENCE == docs.DEFAULT_PATH
    assert REFERENCE.is_file(), "docs/config_reference.md is missing: run python -m ringchain_ida.runner.docs"
    assert REFERENCE.read_text(encoding="utf-8") == docs.generate(), (
        "docs/config_reference.md is stale (the schema changed): run python -m ringchain_ida.runner.docs"
    )


def _sections(text: str) -> dict[str, str]:
    parts = text.split("\n## ")
    out = {}
    for p in parts[1:]:
        for sub in p.split("\n### "):
            head, _, body = sub.partition("\n")
            out[head.strip()] = body
    return out


def test_every_key_of_every_model_and_panel_kind_is_documented() -> None:
    sections = _sections(docs.generate())
    models: list[type[BaseModel]] = [schema.Config, schema.SolverSection, schema.OutputSection, schema.Expect]
    for m in models:
        body = sections[docs.section_title(m)]
        for name in m.model_fields:
            assert f"| `{name}` |" in body, (m.__name__, name)
    for kind, sec in schema.MODEL_SECTIONS.items():  # every model kind and each of its parameters
        body = sections[f"model kind {kind}"]
        for name in sec.model_fields:
            assert f"| `{name}` |" in body, (kind, name)
    kinds = docs.panel_kinds()
    assert {p.model_fields["kind"].annotation.__args__[0] for p in kinds} >= {
        "radius_vs_P",
        "profiles",
        "sweep",
        "fixed_x",
        "critical_vs",
        "movie",
    }
    for p in kinds:
        body = sections[f"kind {p.model_fields['kind'].annotation.__args__[0]}"]
        for name in p.model_fields:
            assert f"| `{name}` |" in body, (p.__name__, name)


def test_row_contents() -> None:
    text = docs.generate()
    phi0 = "| `phi0` | number | 0.0 |  | rad | twist angle phi0 of the clamped end regions, Eq. (7) (twist model) |"
    assert phi0 in text
    assert "| `K` | number | 64.0 |  |  | spring constant K of Eq. (1) (> 0) |" in text
    assert '| `spacing` | one of `"linear"`, `"geometric"`, `"motion"` | "linear" |' in text
    assert "| `t_max` | number or null | null | > 0 | time |" in text
    assert "| `name` | string | required |" in text
    assert "max\\|dr/dt\\|" in text  # pipes in descriptions are escaped


def test_check_mode_detects_a_stale_file(tmp_path: Path, capsys) -> None:
    f = tmp_path / "ref.md"
    f.write_text("old\n")
    assert docs.main(["--check", "--out", str(f)]) == 1
    assert "stale" in capsys.readouterr().err
    assert docs.main(["--out", str(f)]) == 0
    assert docs.main(["--check", "--out", str(f)]) == 0
    assert f.read_text() == docs.generate()
