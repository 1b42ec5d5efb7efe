"""The config reference, generated from the pydantic models of ``schema.py`` (so it cannot drift).

    python -m ringchain_ida.runner.docs            # writes docs/config_reference.md
    python -m ringchain_ida.runner.docs --check    # exit 1 if that file is stale

Every key of every section and panel kind, with its type, default, allowed range, unit (the
``[unit]`` at the end of a field's description) and description.  ``tests/test_docs.py``
fails if the committed file differs from what this module generates.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import types
import typing
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal, Union, get_args, get_origin

import annotated_types as at
from pydantic import BaseModel
from pydantic.fields import FieldInfo
from pydantic_core import PydanticUndefined

from . import schema

DEFAULT_PATH = Path(__file__).resolve().parents[2] / "docs" / "config_reference.md"
_UNIT = re.compile(r"\s*\[([^\]]+)\]\s*$")

INTRO = """\
<!-- Generated from ringchain_ida/runner/schema.py by `python -m ringchain_ida.runner.docs`;
do not edit by hand (tests/test_docs.py fails if this file is stale). -->

# Config reference

A config is one YAML file: one experiment, written to `runs/<name>/` by
`python -m ringchain_ida run CONFIG.yaml` (the committed gallery `results/<name>/` by
`python -m ringchain_ida gallery`). Unknown keys are errors, every value is checked (type and
range) before anything runs, and any key can be overridden on the command line with
`--set dotted.key=value` (list entries by index, panels also by id: `--set panels[0].step=0.01`,
`--set panels.b_sweep.step=0.01`).

Every number must be finite and at most 1e9 in size (beyond it only a typo); the model's
signs hold wherever a model value appears (`model`, a panel's `model`, and the values a panel
sweeps or scans): K > 0, P > 0, K' >= 0, F >= 0, |phi0| <= 4 pi. A config file is at most
1 MB and 100000 values with its YAML aliases expanded.

`--set model.KEY=V` changes the config's `model`. A panel that sets KEY in its own `model:`,
or varies it (a sweep or scan of F, a `critical_vs` in P, a `radius_vs_P` list), keeps its own
value, and a warning names it; if no panel would see V, the `--set` is an error (exit 2) that
names the panels and the key to use instead, `--set panels.<id>.model.KEY=V`.

```yaml
name: fig3                       # results/fig3/
title: "Fig. 3: the fixed-X condition"
units: natural                   # F in the force scale K 2 pi R / N, X in X0 (the default)
model: {N: 1000, K: 64, P: 0.01} # the paper's parameters; the rest take their defaults
panels:                          # the computations, drawn into one figure
  - id: fixed_x
    kind: fixed_x                # one of the panel kinds below
    parameter: F
    curves: [1.02, 1.05]         # F = 1.623, 1.671 at these parameters
expect:                          # checks against the paper (a paper's number: at its parameters only)
  - {quantity: fold_F, value: 1.685, tol: 0.005, source: "Sec. II", applies_at: {N: 1000, P: 0.01}}
```

Units: with `units: natural` (the default) a panel's parameter values are in the model's natural
units, so the same config describes the same physics at any N, P, K, K': F in the force scale
K 2 pi R / N (~ N P / (2 pi)), X in X0 (the unforced state's neck radius), P in the model's P, K'
in K; phi0 is in rad (already natural); N is a count. `units: absolute` reads them in the model's
own units; `units: fold` (movie, profiles, sweep, continuation panels) as multiples of the exact
fold. Results are always in the model's own units; keys that name a parameter value
(`X_up.1.02`, `zeros.1.02`) use the value as written in the panel. A quantity that could not be
computed is null, with its reason in the `nulls` dict next to it; a check against it fails.

The model is dimensionless, as in the paper: lengths, times and forces are in the units of
Eq. (1) (dr/dt = force), angles in radians; a unit is listed where the schema states one.
*range* lists the bounds the schema enforces; further rules are in the description.
"""


def _anchor(title: str) -> str:
    return re.sub(r"[^a-z0-9 _-]", "", title.lower()).strip().replace(" ", "-")


def _is_model(t: Any) -> bool:
    return isinstance(t, type) and issubclass(t, BaseModel)


def type_name(ann: Any) -> str:
    """A readable name of a field's type (Literal -> its values, X | None -> 'X or null')."""
    origin = get_origin(ann)
    if origin is typing.Annotated:
        return type_name(get_args(ann)[0])
    if origin is Literal:
        return "one of " + ", ".join(f"`{json.dumps(v)}`" for v in get_args(ann))
    if origin in (Union, types.UnionType):
        args = get_args(ann)
        if all(_is_model(a) and issubclass(a, schema.ModelSection) for a in args) and len(args) > 1:
            return "a model (by `kind`, default `planar`)"
        if all(_is_model(a) or get_origin(a) is typing.Annotated for a in args) and len(args) > 1:
            return "a panel (by `kind`)"
        names = [type_name(a) for a in args if a is not type(None)]
        return " or ".join(names) + (" or null" if type(None) in args else "")
    if origin is list:
        (inner,) = get_args(ann) or (Any,)
        return f"list of {type_name(inner)}"
    if origin is dict:
        k, v = get_args(ann) or (str, Any)
        return f"mapping of {type_name(k)} to {type_name(v)}"
    if _is_model(ann):
        return f"mapping ([{ann.__name__}](#{_anchor(section_title(ann))}))"
    return {int: "integer", float: "number", bool: "boolean", str: "string", type(None): "null", Any: "any"}.get(
        ann, getattr(ann, "__name__", str(ann))
    )


def _value(v: Any) -> str:
    if isinstance(v, BaseModel):
        return "(see its section)"
    if isinstance(v, float):
        return repr(v)
    return json.dumps(v)


def default_text(f: FieldInfo) -> str:
    if f.is_required():
        return "required"
    if f.default_factory is not None:
        return _value(f.default_factory())  # type: ignore[call-arg]
    return "" if f.default is PydanticUndefined else _value(f.default)


def range_text(f: FieldInfo) -> str:
    """The bounds the schema enforces (gt, ge, lt, le, min/max length)."""
    what = "character" if f.annotation is str else "entr"
    out = []
    for m in f.metadata:
        if isinstance(m, at.Gt):
            out.append(f"> {m.gt}")
        elif isinstance(m, at.Ge):
            out.append(f">= {m.ge}")
        elif isinstance(m, at.Lt):
            out.append(f"< {m.lt}")
        elif isinstance(m, at.Le):
            out.append(f"<= {m.le}")
        elif isinstance(m, at.MinLen):
            out.append(f"at least {m.min_length} {what}{_plural(what, m.min_length)}")
        elif isinstance(m, at.MaxLen):
            out.append(f"at most {m.max_length} {what}{_plural(what, m.max_length)}")
    return ", ".join(out)


def _plural(what: str, n: int) -> str:
    if what == "entr":
        return "y" if n == 1 else "ies"
    return "" if n == 1 else "s"


def split_unit(description: str | None) -> tuple[str, str]:
    """(description without the trailing ``[unit]``, the unit)."""
    d = " ".join((description or "").split())
    m = _UNIT.search(d)
    return (d[: m.start()], m.group(1)) if m else (d, "")


def _cell(x: str) -> str:
    return x.replace("|", "\\|")


def field_rows(model: type[BaseModel]) -> list[str]:
    lines = ["| key | type | default | range | unit | description |", "|---|---|---|---|---|---|"]
    for name, f in model.model_fields.items():
        desc, unit = split_unit(f.description)
        lines.append(
            "| "
            + " | ".join(
                _cell(c) for c in (f"`{name}`", type_name(f.annotation), default_text(f), range_text(f), unit, desc)
            )
            + " |"
        )
    return lines


def _doc(model: type[BaseModel]) -> str:
    return " ".join((model.__doc__ or "").split()).replace("``", "`")


def section_title(model: type[BaseModel]) -> str:
    where = {
        schema.Config: "top level",
        schema.ModelSection: "model",
        schema.SolverSection: "solver",
        schema.Expect: "expect[]",
        schema.OutputSection: "output",
    }
    return f"{where.get(model, model.__name__)} ({model.__name__})"


def panel_kinds() -> list[type[BaseModel]]:
    """The panel classes of the ``Panel`` union, in its order."""
    return list(schema.PANELS)


def _kind_of(panel: type[BaseModel]) -> str:
    return get_args(panel.model_fields["kind"].annotation)[0]


def generate() -> str:
    """The whole reference as markdown."""
    out = [INTRO]
    kinds = panel_kinds()
    out.append(
        "Sections: "
        + ", ".join(
            f"[{section_title(m).split(' (')[0]}](#{_anchor(section_title(m))})"
            for m in (schema.Config, schema.ModelSection, schema.SolverSection, schema.OutputSection, schema.Expect)
        )
        + "; panel kinds: "
        + ", ".join(f"[`{_kind_of(p)}`](#{_anchor('kind ' + _kind_of(p))})" for p in kinds)
        + ".\n"
    )
    for m in (schema.Config, schema.ModelSection, schema.SolverSection, schema.OutputSection, schema.Expect):
        out += [f"## {section_title(m)}", ""]
        if _doc(m):
            out += [_doc(m), ""]
        if m is schema.ModelSection:
            for kind, sec in schema.MODEL_SECTIONS.items():
                out += [f"### model kind {kind}", ""]
                if _doc(sec):
                    out += [_doc(sec), ""]
                out += [*field_rows(sec), ""]
            continue
        out += [*field_rows(m), ""]
    out += [
        "## panels[]",
        "",
        "Each entry of `panels` is one computation; its `kind` selects which keys it takes. "
        "`id` names its files and plot titles; `key` nests its results (for checks: `key.quantity`); "
        "`model` overrides model parameters for this panel only.",
        "",
    ]
    for p in kinds:
        out += [f"### kind {_kind_of(p)}", ""]
        if _doc(p):
            out += [_doc(p), ""]
        out += [*field_rows(p), ""]
    return "\n".join(out).rstrip() + "\n"


def write(path: str | Path = DEFAULT_PATH) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(generate(), encoding="utf-8")
    return path


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m ringchain_ida.runner.docs", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(DEFAULT_PATH), help="the reference file (default: docs/config_reference.md)")
    ap.add_argument("--check", action="store_true", help="exit 1 if the file differs from the schema")
    args = ap.parse_args(argv)
    if args.check:
        p = Path(args.out)
        current = p.read_text(encoding="utf-8") if p.is_file() else None
        if current != generate():
            print(f"{p} is stale: run python -m ringchain_ida.runner.docs", file=sys.stderr)
            return 1
        print(f"{p} is up to date")
        return 0
    print(f"wrote {write(args.out)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
