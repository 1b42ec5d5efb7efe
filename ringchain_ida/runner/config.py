"""Load a config file, apply ``--set`` overrides, validate it, and report errors in one line.

    >>> cfg = load_config("configs/fig1.yaml", ["model.N=64", "panels[0].P=[0.002, 0.01]"])

Errors are :class:`ConfigError` with a one-line message ``<file>: <field>: <problem>``, the
field as a dotted path with list indices in brackets (``panels[1].step``).  No message quotes
more than a short excerpt (:data:`EXCERPT` characters) of the input.

Reading is bounded: a config file is at most :data:`MAX_FILE_BYTES`, and its YAML at most
:data:`MAX_NODES` values with every alias expanded (a "billion laughs" file of a few hundred
bytes that expands to 10^9 values is refused before anything is built from it).

``--set`` composition (:func:`load_config`): ``--set model.KEY=V`` changes the config's
``model``; a panel that sets KEY in its own ``model:`` (or varies KEY: a sweep of F, a
``critical_vs`` in P, ...) keeps its own value, and :func:`override_warnings` names it.  If no
panel would see the new value, the ``--set`` is an error naming those panels and the key to
use instead: ``--set panels.<id>.model.KEY=V`` (a panel by its ``id``; ``panels[2]`` works too).
"""

from __future__ import annotations

import re
import reprlib
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from .schema import MODEL_KEYS, MODEL_SECTIONS, Config

_INDEX = re.compile(r"\[(-?\d+)\]")
MAX_FILE_BYTES = 1_000_000
"""A config is a few kilobytes; a larger file is refused unread."""
MAX_NODES = 100_000
"""Values in a config (scalars, lists and mappings, every YAML alias expanded)."""
EXCERPT = 200
"""The most characters of the input any message quotes."""


class ConfigError(ValueError):
    """An invalid config: ``field`` (dotted path, or None) and the problem, in one line."""

    def __init__(self, problem: str, field: str | None = None, path: str | Path | None = None) -> None:
        self.problem, self.field, self.path = problem, field, None if path is None else str(path)
        parts = [p for p in (self.path, field) if p]
        super().__init__(": ".join([*parts, _one_line(problem)]))


def _one_line(text: str) -> str:
    line = " ".join(str(text).split())
    return line if len(line) <= 3 * EXCERPT else line[: 3 * EXCERPT - 3] + "..."


def _cut(text: str, limit: int = EXCERPT) -> str:
    text = str(text)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def excerpt(value: Any, limit: int = EXCERPT) -> str:
    """A bounded ``repr(value)``: at most ``limit`` characters, however large or nested the value."""
    r = reprlib.Repr()
    r.maxlevel, r.maxstring, r.maxother = 3, limit, limit
    r.maxlist = r.maxtuple = r.maxdict = r.maxset = r.maxfrozenset = r.maxdeque = r.maxarray = 8
    try:
        text = r.repr(value)
    except RecursionError:  # pragma: no cover - reprlib stops at maxlevel
        text = f"<a {type(value).__name__} nested too deeply>"
    return text if len(text) <= limit else text[: limit - 3] + "..."


# ---------------------------------------------------------------------------------------------
# bounded YAML

_Loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class _TooLarge(ValueError):
    pass


def _children(node: yaml.Node) -> list[yaml.Node]:
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    if isinstance(node, yaml.MappingNode):
        return [n for pair in node.value for n in pair]
    return []


def expanded_size(root: yaml.Node, limit: int = MAX_NODES) -> int:
    """Values under ``root`` with every alias expanded (a node reached twice counts twice).

    Computed on the node graph (each node visited once), so a file that expands to 10^9 values
    costs as much as its own size; raises ``_TooLarge`` above ``limit`` or for a recursive alias.
    """
    size: dict[int, int] = {}
    path: set[int] = set()
    stack: list[tuple[yaml.Node, bool]] = [(root, False)]
    while stack:
        node, done = stack.pop()
        k = id(node)
        if done:
            path.discard(k)
            total = 1 + sum(size[id(c)] for c in _children(node))
            if total > limit:
                raise _TooLarge(f"more than {limit} values once its aliases are expanded (a config has a few hundred)")
            size[k] = total
            continue
        if k in size:
            continue
        path.add(k)
        stack.append((node, True))
        for c in _children(node):
            if id(c) in path:
                raise _TooLarge("a recursive alias (an anchor used inside itself)")
            if id(c) not in size:
                stack.append((c, False))
    return size[id(root)]


class BoundedLoader(_Loader):  # type: ignore[misc, valid-type]
    """``yaml.SafeLoader`` that refuses a document of more than :data:`MAX_NODES` expanded values."""

    def construct_document(self, node: yaml.Node) -> Any:
        expanded_size(node)
        return super().construct_document(node)


def safe_load(text: str) -> Any:
    """``yaml.safe_load`` bounded in size (aliases expanded); ``_TooLarge`` or ``yaml.YAMLError``."""
    try:
        return yaml.load(text, Loader=BoundedLoader)  # noqa: S506 - a SafeLoader subclass
    except RecursionError:
        raise _TooLarge("nested too deeply") from None


# ---------------------------------------------------------------------------------------------
# reading


def _read_yaml(path: Path) -> dict[str, Any]:
    """The file's top-level mapping (``yaml.safe_load``), or ConfigError."""
    try:
        size = path.stat().st_size if path.is_file() else 0
        if size > MAX_FILE_BYTES:
            raise ConfigError(f"{size} bytes: too large for a config (at most {MAX_FILE_BYTES})", path=path)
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
        data = safe_load(text)
    except _TooLarge as e:
        raise ConfigError(f"refused: {e}", path=path) from None
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(e, "problem", None) or str(e)
        raise ConfigError(f"not valid YAML{where}: {_one_line(problem)[:EXCERPT]}", path=path) from None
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
    shown = excerpt(text)
    if not sep or not key:
        raise ConfigError(f"--set {shown}: expected key=value, e.g. model.P=0.006")
    tokens: list[str | int] = []
    for part in _INDEX.sub(r".\1", key).split("."):
        if not part:
            raise ConfigError(f"--set {shown}: empty key in {excerpt(key)}")
        tokens.append(int(part) if re.fullmatch(r"-?\d+", part) else part)
    if isinstance(tokens[0], int):
        raise ConfigError(f"--set {shown}: a key must start with a name")
    try:
        value = safe_load(raw) if raw.strip() else None
    except _TooLarge as e:
        raise ConfigError(f"--set {shown}: value refused: {e}") from None
    except yaml.YAMLError as e:
        raise ConfigError(f"--set {shown}: value is not valid YAML ({getattr(e, 'problem', e)})") from None
    return tokens, value


def _dotted(tokens: Iterable[str | int]) -> str:
    out = ""
    for t in tokens:
        out += f"[{t}]" if isinstance(t, int) else (f".{t}" if out else str(t))
    return out


def _by_id(node: list[Any], tok: str, here: str, text: str) -> int:
    """The index of the entry of ``node`` whose ``id`` is ``tok`` (``panels.<id>``)."""
    ids = [e.get("id") for e in node if isinstance(e, dict)]
    for j, e in enumerate(node):
        if isinstance(e, dict) and e.get("id") == tok:
            return j
    known = ", ".join(str(i) for i in ids if i is not None) or "none"
    raise ConfigError(f"--set {text}: {here} has no entry with id {excerpt(tok)} (ids: {known})")


def _apply(data: dict[str, Any], tokens: list[str | int], value: Any, text: str) -> list[str | int]:
    """Set ``data[tokens...] = value``; missing mappings on the way are created, lists are not.

    A name where a list is (``panels.b_sweep.step``) picks the entry with that ``id``.  Returns
    the tokens with such names replaced by the indices.
    """
    node: Any = data
    tokens = list(tokens)
    text = _cut(text)
    for i, tok in enumerate(tokens):
        last = i == len(tokens) - 1
        here = _dotted(tokens[:i]) or "the config"
        if isinstance(tok, str) and isinstance(node, list):
            tok = tokens[i] = _by_id(node, tok, here, text)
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
    return tokens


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
        elif (
            isinstance(part, str)
            and isinstance(node, dict)
            and node.get("kind", part in MODEL_SECTIONS) in (part, True)
        ):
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
        msg = msg[len("Value error, ") :]
    if kind.endswith(("_type", "_parsing")) or kind in ("literal_error", "int_from_float", "finite_number"):
        msg += f" (got {excerpt(err.get('input'))})"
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
        return m.group(1), msg[m.end() :]
    return _dotted(loc) or "config", msg


_PATH_PREFIX = re.compile(r"^([A-Za-z_]\w*(?:\[\d+\]|\.[A-Za-z_]\w*)*): ")


# ---------------------------------------------------------------------------------------------
# the entry points


def _related(a: str, b: str) -> bool:
    """Is one dotted path equal to, or inside, the other?"""
    return a == b or a.startswith((b + ".", b + "[")) or b.startswith((a + ".", a + "["))


def _resolve_ids(data: Any, tokens: list[str | int]) -> list[str | int]:
    """``tokens`` with names that stand for list entries (``panels.<id>``) replaced by their index."""
    out: list[str | int] = []
    node = data
    for tok in tokens:
        if isinstance(tok, str) and isinstance(node, list):
            idx = next((j for j, e in enumerate(node) if isinstance(e, dict) and e.get("id") == tok), None)
            tok = tok if idx is None else idx
        out.append(tok)
        if isinstance(tok, int) and isinstance(node, list) and -len(node) <= tok < len(node):
            node = node[tok]
        elif isinstance(tok, str) and isinstance(node, dict):
            node = node.get(tok)
        else:
            node = None
    return out


def validate(data: dict[str, Any], path: str | Path | None = None, overrides: Iterable[str] = ()) -> Config:
    """Validate a config mapping (``overrides`` only name the failing ``--set`` in the message)."""
    try:
        return Config.model_validate(data)
    except ValidationError as e:
        field, problem = describe_validation_error(e, data)
        for text in overrides:
            key = _dotted(_resolve_ids(data, parse_override(text)[0]))
            if _related(field, key):
                problem = f"{problem} (from --set {_cut(text)})"
                break
        raise ConfigError(problem, field=field, path=path) from None


# ---------------------------------------------------------------------------------------------
# --set model.KEY against the panels' own values


def panel_ignores(config: Config, panel: Any, key: str) -> str | None:
    """Why ``panel`` does not use the config's ``model.<key>`` (None if it does)."""
    natural = (panel.units or config.units) != "absolute"
    if natural and key == "P":
        return None  # natural units: the panel's P values and overrides are multiples of the config's P
    if key in panel.model:
        return f"{panel.id} sets {key} itself"
    if key in panel.varied_parameters():
        return f"{panel.id} ({panel.kind}) varies {key}"
    model = config.panel_model(panel)
    if key in model.unused_parameters:
        return f"{panel.id} is {model.kind} ({key} plays no role there)"
    return None


def _model_keys(tokens: list[str | int], value: Any) -> list[str]:
    """The model keys an override of the config's ``model`` sets."""
    if tokens == ["model"] and isinstance(value, dict):
        return [str(k) for k in value]
    if len(tokens) == 2 and tokens[0] == "model" and tokens[1] in MODEL_KEYS:
        return [str(tokens[1])]
    return []


def _reach(config: Config, overrides: Iterable[str]) -> list[tuple[str, str, list[str], list[str]]]:
    """(override, key, panels that use the new value, why the others do not) per ``--set model.KEY``."""
    out = []
    for text in overrides:
        tokens, value = parse_override(text)
        for key in _model_keys(tokens, value):
            why = [panel_ignores(config, p, key) for p in config.panels]
            users = [p.id for p, w in zip(config.panels, why, strict=True) if w is None]
            out.append((text, key, users, [w for w in why if w is not None]))
    return out


def _instead(config: Config, key: str, text: str) -> str:
    value = _cut(text.partition("=")[2], 40)
    own = [p.id for p in config.panels if key in p.model]
    hint = f"; use --set panels.<id>.model.{key}={value}"
    return hint + (f" (e.g. panels.{own[0]}.model.{key}={value})" if own else "")


def check_reach(config: Config, overrides: Iterable[str], path: str | Path | None = None) -> None:
    """ConfigError if a ``--set model.KEY`` reaches no panel (every panel sets or varies KEY itself)."""
    for text, key, users, why in _reach(config, overrides):
        if not users:
            raise ConfigError(
                f"--set {_cut(text, 60)} reaches no panel: {'; '.join(why)}{_instead(config, key, text)}",
                field=f"model.{key}",
                path=path,
            )


def override_warnings(config: Config, overrides: Iterable[str]) -> list[str]:
    """One line per ``--set model.KEY`` that some panels do not see (they keep their own value)."""
    lines = []
    for text, key, users, why in _reach(config, overrides):
        if users and why:
            lines.append(
                f"--set {_cut(text, 60)} does not reach every panel: {'; '.join(why)}{_instead(config, key, text)}"
            )
    return lines


def load_config(path: str | Path, overrides: Iterable[str] = ()) -> Config:
    """Read ``path`` (YAML), apply ``dotted.key=value`` overrides, validate; ConfigError on any problem.

    A ``--set model.KEY=V`` that no panel would see is an error (:func:`check_reach`).
    """
    path = Path(path)
    data = _read_yaml(path)
    overrides = list(overrides)
    for text in overrides:
        tokens, value = parse_override(text)
        _apply(data, tokens, value, text)
    config = validate(data, path, overrides)
    check_reach(config, overrides, path)
    return config


def resolved(config: Config) -> dict[str, Any]:
    """The fully resolved config (every default filled in), JSON-ready."""
    return config.model_dump(mode="json")
