"""Config loading: YAML reading, ``--set`` overrides, one-line error messages."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml

from ringchain_ida.runner.config import ConfigError, load_config, parse_override, resolved
from ringchain_ida.runner.schema import Config

BASE = {
    "name": "demo",
    "title": "a test config",
    "model": {"N": 64},
    "panels": [
        {"kind": "radius_vs_P", "id": "radius", "P": [0.002, 0.01]},
        {"kind": "sweep", "id": "sweep", "parameter": "F", "start": 0.0, "stop": 1.0, "step": 0.1},
    ],
    "expect": [{"quantity": "R", "value": 1.0, "tol": 0.1, "source": "Eq. (3)"}],
}


def write(tmp_path: Path, data, name: str = "c.yaml") -> Path:
    p = tmp_path / name
    p.write_text(data if isinstance(data, str) else yaml.safe_dump(data), encoding="utf-8")
    return p


def error_of(path: Path, overrides=()) -> ConfigError:
    with pytest.raises(ConfigError) as info:
        load_config(path, overrides)
    msg = str(info.value)
    assert "\n" not in msg
    return info.value


def test_valid_config_and_defaults(tmp_path):
    c = load_config(write(tmp_path, BASE))
    assert isinstance(c, Config)
    assert c.model.N == 64 and c.model.K == 64.0 and c.solver.symmetry == "quarter"
    r = resolved(c)
    assert r["model"]["K"] == 64.0 and r["solver"]["tol"] == 1e-10 and r["output"]["pdf"] is False
    assert r["panels"][1]["step"] == 0.1 and r["panels"][1]["back_to"] is None


def _edit(path: str, value):
    def f(d):
        d = copy.deepcopy(d)
        keys = path.split(".")
        node = d
        for k in keys[:-1]:
            node = node[int(k)] if isinstance(node, list) else node.setdefault(k, {})
        if value is _DELETE:
            del node[keys[-1]]
        else:
            node[int(keys[-1]) if isinstance(node, list) else keys[-1]] = value
        return d

    return f


_DELETE = object()

BAD = [
    ("unknown top-level key", _edit("colour", "red"), "colour", "unknown key"),
    ("unknown nested key", _edit("model.Kp", 1.0), "model.Kp", "unknown key"),
    ("unknown panel key", _edit("panels.1.stepp", 1.0), "panels[1].stepp", "unknown key"),
    ("wrong type", _edit("model.K", "abc"), "model.K", "valid number"),
    ("wrong type list", _edit("panels.0.P", "lots"), "panels[0].P", "valid list"),
    ("missing name", _edit("name", _DELETE), "name", "missing"),
    ("missing panel field", _edit("panels.1.step", _DELETE), "panels[1].step", "missing"),
    ("N < 16", _edit("model.N", 8), "model.N", "at least 16"),
    ("N not divisible by 4", _edit("model.N", 66), "model.N", "divisible by 4"),
    ("K = 0", _edit("model.K", 0), "model.K", "K must be positive"),
    ("K < 0", _edit("model.K", -2.0), "model.K", "K must be positive"),
    ("negative P", _edit("model.P", -0.01), "model.P", "P must be positive"),
    ("P = 0", _edit("model.P", 0), "model.P", "length scale"),
    ("step of wrong sign", _edit("panels.1.step", -0.1), "panels[1]", "step -0.1 has the wrong sign"),
    ("millions of points", _edit("panels.1.step", 1e-7), "panels[1]", "more than 100000"),
    ("name with /", _edit("name", "a/b"), "name", "plain folder name"),
    ("name ..", _edit("name", ".."), "name", "plain folder name"),
    ("name with ..", _edit("name", "a..b"), "name", "plain folder name"),
    ("unknown panel kind", _edit("panels.0.kind", "bogus"), "panels[0].kind", "unknown kind 'bogus'"),
    ("panel model override", _edit("panels.0.model", {"N": 10}), "panels[0].model.N", "at least 16"),
    ("expect without source", _edit("expect.0.source", _DELETE), "expect[0].source", "missing"),
]


@pytest.mark.parametrize("what, edit, field, problem", BAD, ids=[b[0] for b in BAD])
def test_bad_config_names_the_field(tmp_path, what, edit, field, problem):
    e = error_of(write(tmp_path, edit(BASE)))
    assert e.field == field
    assert f": {field}: " in str(e)
    assert problem in str(e)


def test_pydantic_noise_is_gone(tmp_path):
    e = error_of(write(tmp_path, _edit("model.Kp", 1)(BASE)))
    assert str(e).endswith("model.Kp: unknown key (extra inputs are not permitted)")
    e = error_of(write(tmp_path, _edit("model.K", 0)(BASE)))
    assert str(e).endswith("model.K: K must be positive, got 0.0")
    assert "Value error" not in str(error_of(write(tmp_path, _edit("model.N", 8)(BASE))))


@pytest.mark.parametrize(
    "text, problem",
    [
        ("name: [unclosed\n", "not valid YAML at line"),
        ("a: b: c\n", "not valid YAML"),
        ("\tname: x\n", "not valid YAML"),
        ("- 1\n- 2\n", "not a mapping"),
        ("just a string\n", "not a mapping"),
        ("", "empty file"),
    ],
)
def test_not_yaml_or_not_mapping(tmp_path, text, problem):
    e = error_of(write(tmp_path, text))
    assert problem in str(e) and e.field is None and str(e).startswith(str(tmp_path))


def test_missing_file_and_directory(tmp_path):
    assert "no such file" in str(error_of(tmp_path / "nope.yaml"))
    assert "is a directory" in str(error_of(tmp_path))


def test_binary_file(tmp_path):
    p = tmp_path / "b.yaml"
    p.write_bytes(b"\xff\xfe\x00\x81garbage")
    assert "not a text" in str(error_of(p))


# ---------------------------------------------------------------------------------------------
# overrides


def test_parse_override():
    assert parse_override("model.P=0.006") == (["model", "P"], 0.006)
    assert parse_override("panels.0.step=0.01") == (["panels", 0, "step"], 0.01)
    assert parse_override("panels[0].step=0.01") == (["panels", 0, "step"], 0.01)
    assert parse_override("solver.symmetry=none") == (["solver", "symmetry"], "none")
    assert parse_override("panels[1].P=[0.1, 0.2]") == (["panels", 1, "P"], [0.1, 0.2])
    assert parse_override("title=a=b") == (["title"], "a=b")
    assert parse_override("model.twist=true") == (["model", "twist"], True)
    assert parse_override("panels.1.back_to=") == (["panels", 1, "back_to"], None)


@pytest.mark.parametrize("text", ["model.P", "=3", "model..P=1", "0.P=1", "model.P=[1"])
def test_malformed_override(text):
    with pytest.raises(ConfigError) as info:
        parse_override(text)
    assert "--set" in str(info.value)


def test_overrides_apply(tmp_path):
    p = write(tmp_path, BASE)
    c = load_config(
        p,
        [
            "model.P=0.006",
            "panels.1.step=0.05",
            "panels[0].P=[0.003]",
            "solver.symmetry=none",
            "output.pdf=true",
            "model.N=128",
        ],
    )
    assert c.model.P == 0.006 and c.model.N == 128 and isinstance(c.model.N, int)
    assert c.panels[1].step == 0.05 and c.panels[0].P == [0.003]
    assert c.solver.symmetry == "none" and c.output.pdf is True
    assert load_config(p).model.P == 0.01  # the file itself is unchanged


def test_override_creates_missing_section(tmp_path):
    data = {k: v for k, v in BASE.items() if k != "model"}
    c = load_config(write(tmp_path, data), ["model.N=32", "solver.tol=1e-9"])
    assert c.model.N == 32 and c.solver.tol == 1e-9


def test_override_can_fix_the_file(tmp_path):
    data = _edit("model.N", 10)(BASE)
    assert load_config(write(tmp_path, data), ["model.N=16"]).model.N == 16


@pytest.mark.parametrize(
    "override, field, problem",
    [
        ("model.Kp=1", "model.Kp", "unknown key"),
        ("colour=red", "colour", "unknown key"),
        ("foo.bar=1", "foo", "unknown key"),
        ("panels.1.stepp=0.1", "panels[1].stepp", "unknown key"),
        ("model.N=abc", "model.N", "valid integer"),
        ("model.N=1.5", "model.N", "fractional part"),
        ("model.N=10", "model.N", "at least 16"),
        ("model.K=-1", "model.K", "K must be positive"),
        ("solver.symmetry=octant", "solver.symmetry", "'quarter', 'half' or 'none'"),
        ("panels.1.step=-0.1", "panels[1]", "wrong sign"),
        ("name=../x", "name", "plain folder name"),
        ("model=5", "model", "valid dictionary"),
    ],
)
def test_override_validated_by_schema(tmp_path, override, field, problem):
    e = error_of(write(tmp_path, BASE), [override])
    assert e.field == field and problem in str(e)
    assert f"(from --set {override})" in str(e)


@pytest.mark.parametrize(
    "override, problem",
    [
        ("panels.5.step=1", "panels has 2 entries"),
        ("panels.x.step=1", "panels has no entry with id 'x' (ids: radius, sweep)"),
        ("name.first=1", "name is not a mapping"),
        ("model.N.x=1", "model.N is not a mapping"),
        ("model.0=1", "is not a list"),
    ],
)
def test_override_bad_path(tmp_path, override, problem):
    e = error_of(write(tmp_path, BASE), [override])
    assert problem in str(e) and f"--set {override}" in str(e)
