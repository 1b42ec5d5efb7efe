"""Load a config file, apply ``--set`` overrides, validate it, and report errors in one line.

    >>> cfg = load_config("configs/fig1.yaml", ["model.N=64", "panels[0].P=[0.002, 0.01]"])

Errors are :class:`ConfigError` with a one-line message ``<file>: <field>: <problem>``, the
field as a dotted path with list indices in brackets (``panels[1].step``).
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from .schema import MODEL_KEYS, MODEL_SECTIONS, Config

_INDEX = re.compile(r"\[(-?\d+)\]")


class ConfigError(ValueError):
    """An invalid config: ``field`` (dotted path, or None) and the problem, in one line."""

    def __init__(self, problem: str, field: str | None = None, path: str | Path | None = None) -> None:
        self.problem, self.field, self.path = problem, field, None if path is None else str(path)
        parts = [p for p in (self.path, field) if p]
        super().__init__(": ".join([*parts, _one_line(problem)]))


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


# ---------------------------------------------------------------------------------------------
# reading


def _read_yaml(path: Path) -> dict[str, Any]:
    """The file's top-level mapping (``yaml.safe_load``), or ConfigError."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError("no such file", path=path) from None
    except IsADirectoryError:
        raise ConfigError("is a directory, not a config file", path=path) from None
    except UnicodeDecodeError as e:
        raise ConfigError(f"not a text (UTF-8) file: {e.reason} at byte {e.start}", path=path) from None
    except OSError as e:
        raise ConfigError(f"cannot read: {e.strerror or e}", path=path) from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(e, "problem", None) or str(e)
        raise ConfigError(f"not valid YAML{where}: {problem}", path=path) from None
    if data is None:
        raise ConfigError("empty file (expected a mapping of config keys)", path=path)
    if not isinstance(data, dict):
        raise ConfigError(f"not a mapping of config keys (the file holds a {type(data).__name__})", path=path)
    return data


# ---------------------------------------------------------------------------------------------
# overrides


def parse_override(text: str) -> tuple[list[str | int], Any]:
    """``"panels[0].step=0.01"`` -> (``["panels", 0, "step"]``, ``0.01``); the value by yaml.safe_load."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ConfigError(f"--set {text!r}: expected key=value, e.g. model.P=0.006")
    tokens: list[str | int] = []
    for part in _INDEX.sub(r".\1", key).split("."):
        if not part:
            raise ConfigError(f"--set {text!r}: empty key in {key!r}")
        tokens.append(int(part) if re.fullmatch(r"-?\d+", part) else part)
    if isinstance(tokens[0], int):
        raise ConfigError(f"--set {text!r}: a key must start with a name")
    try:
        value = yaml.safe_load(raw) if raw.strip() else None
    except yaml.YAMLError as e:
        raise ConfigError(f"--set {text!r}: value is not valid YAML ({getattr(e, 'problem', e)})") from None
    return tokens, value


def _dotted(tokens: Iterable[str | int]) -> str:
    out = ""
    for t in tokens:
        out += f"[{t}]" if isinstance(t, int) else (f".{t}" if out else str(t))
    return out


def _apply(data: dict[str, Any], tokens: list[str | int], value: Any, text: str) -> None:
    """Set ``data[tokens...] = value``; missing mappings on the way are created, lists are not."""
    node: Any = data
    for i, tok in enumerate(tokens):
        last = i == len(tokens) - 1
        here = _dotted(tokens[:i]) or "the config"
        if isinstance(tok, int):
            if not isinstance(node, list):
                raise ConfigError(f"--set {text}: {here} is not a list, cannot index it with [{tok}]")
            if not -len(node) <= tok < len(node):
                raise ConfigError(f"--set {text}: {here} has {len(node)} entries, no index [{tok}]")
        elif not isinstance(node, dict):
            raise ConfigError(f"--set {text}: {here} is not a mapping, it has no key {tok!r}")
        if last:
            node[tok] = value
        else:
            if isinstance(node, dict) and node.get(tok) is None:
                node[tok] = [] if isinstance(tokens[i + 1], int) else {}
            node = node[tok]


# ---------------------------------------------------------------------------------------------
# validation errors


def _location(loc: tuple[Any, ...], data: Any, last_missing: bool) -> list[str | int]:
    """The error's location with pydantic's union tags (e.g. the panel ``kind``) removed."""
    out: list[str | int] = []
    node = data
    for i, part in enumerate(loc):
        last = i == len(loc) - 1
        if isinstance(part, int) and isinstance(node, list) and -len(node) <= part < len(node):
            out.append(part)
            node = node[part]
        elif isinstance(node, dict) and part in node:
            out.append(part)
            node = node[part]
        elif isinstance(node, dict) and last and last_missing:
            out.append(part)  # a missing or unknown key: not in the data, but the field
        elif isinstance(part, str) and isinstance(node, dict) and node.get("kind", part in MODEL_SECTIONS) in (
                part, True):
            continue  # the discriminated union's tag (panels[i].kind, model.kind, planar by default)
        elif isinstance(part, str) and not last:
            continue  # a union member's name, e.g. 'float' in value: float | str
        elif isinstance(part, str) and not isinstance(node, dict):
            continue
        else:
            out.append(part)
            node = None
    return out


def _message(err: dict[str, Any]) -> str:
    kind, msg = err["type"], str(err["msg"])
    if kind == "extra_forbidden":
        return "unknown key (extra inputs are not permitted)"
    if kind == "missing":
        return "required key is missing"
    if kind == "union_tag_invalid":
        ctx = err.get("ctx", {})
        return f"unknown kind {ctx.get('tag')!r} (expected one of {ctx.get('expected_tags')})"
    if kind == "union_tag_not_found":
        return "required key 'kind' is missing"
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, "):]
    if kind.endswith(("_type", "_parsing")) or kind in ("literal_error", "int_from_float"):
        msg += f" (got {err.get('input')!r})"
    return msg


def describe_validation_error(exc: ValidationError, data: Any) -> tuple[str, str]:
    """The first error of ``exc`` as (dotted field, problem)."""
    err = exc.errors()[0]
    loc = _location(tuple(err["loc"]), data, err["type"] in ("missing", "extra_forbidden"))
    if err["type"] in ("union_tag_invalid", "union_tag_not_found"):
        loc.append("kind")
    msg = _message(err)
    first = msg.split(" ", 1)[0]
    if loc == ["model"] and first in MODEL_KEYS:  # the model class's own check names its parameter first
        loc.append(first)
    m = _PATH_PREFIX.match(msg)
    if not loc and m:  # a config-level check that names its field: "panels[0].to_value: ..."
        return m.group(1), msg[m.end():]
    return _dotted(loc) or "config", msg


_PATH_PREFIX = re.compile(r"^([A-Za-z_]\w*(?:\[\d+\]|\.[A-Za-z_]\w*)*): ")


# ---------------------------------------------------------------------------------------------
# the entry points


def _related(a: str, b: str) -> bool:
    """Is one dotted path equal to, or inside, the other?"""
    return a == b or a.startswith((b + ".", b + "[")) or b.startswith((a + ".", a + "["))


def validate(data: dict[str, Any], path: str | Path | None = None,
             overrides: Iterable[str] = ()) -> Config:
    """Validate a config mapping (``overrides`` only name the failing ``--set`` in the message)."""
    try:
        return Config.model_validate(data)
    except ValidationError as e:
        field, problem = describe_validation_error(e, data)
        for text in overrides:
            key = _dotted(parse_override(text)[0])
            if _related(field, key):
                problem = f"{problem} (from --set {text})"
                break
        raise ConfigError(problem, field=field, path=path) from None


def load_config(path: str | Path, overrides: Iterable[str] = ()) -> Config:
    """Read ``path`` (YAML), apply ``dotted.key=value`` overrides, validate; ConfigError on any problem."""
    path = Path(path)
    data = _read_yaml(path)
    overrides = list(overrides)
    for text in overrides:
        tokens, value = parse_override(text)
        _apply(data, tokens, value, text)
    return validate(data, path, overrides)


def resolved(config: Config) -> dict[str, Any]:
    """The fully resolved config (every default filled in), JSON-ready."""
    return config.model_dump(mode="json")
