"""One strict reader for every input file: campaign, include, manifest, sidecar, trace, rating table.

Every refusal is an ``InputError`` of one line naming the file (and the key path
or byte offset); nothing here allocates in proportion to a hostile input before
checking it:

- bytes that are not UTF-8: refused with the byte offset (``read_text``);
- YAML (``load_yaml``): checked on the event stream before anything is built,
  so a 20,000-deep nesting or an alias bomb costs milliseconds, not a
  RecursionError or 40 s and a MemoryError:
  nesting deeper than ``MAX_DEPTH``; more than ``MAX_ALIASES`` aliases, or an
  expanded size (every alias counted as a copy of what it names) beyond
  ``MAX_EXPANDED_NODES`` nodes; duplicate keys in a mapping (YAML's "last
  one wins" would silently drop a setting); non-scalar mapping keys; tags
  other than the standard ones;
- numbers: YAML 1.2 floats such as ``7.5e5`` or ``1e-3`` (which YAML 1.1, and
  so plain PyYAML, reads as *strings*) are read as numbers; a quoted
  ``"7.5e5"`` stays a string and is refused where a number belongs
  (``number``), as are ``true``/``false``, ``.nan`` and ``.inf``;
- JSON (``load_json``, the manifest): duplicate keys, nesting, a top level that
  is not an object.
"""
from __future__ import annotations

import json
import math
import re
from pathlib import Path

import yaml

from .parameters import InputError

MAX_DEPTH = 32              # nesting levels of mappings/sequences in any input file
MAX_ALIASES = 100           # YAML aliases (*name) in one file
MAX_EXPANDED_NODES = 200_000  # YAML nodes once every alias is expanded
MAX_FILE_BYTES = 16 * 2**20   # a campaign, include, sidecar or manifest larger than this is not one of ours


def read_bytes(path: str | Path, what: str = "file", limit: int | None = MAX_FILE_BYTES) -> bytes:
    path = Path(path)
    try:
        if path.is_dir():
            raise InputError(f"{path}: is a folder, not a {what}")
        if path.exists() and not path.is_file():
            raise InputError(f"{path}: not a regular file (a device or a pipe), not a {what}")
        with open(path, "rb") as fh:  # read at most limit + 1 bytes, whatever the file claims to be
            data = fh.read() if limit is None else fh.read(limit + 1)
        if limit is not None and len(data) > limit:
            raise InputError(f"{path}: larger than any {what} ({limit:,} bytes at most)")
        return data
    except OSError as exc:
        raise InputError(f"{path}: cannot read ({exc.strerror or exc.__class__.__name__})") from None


def decode(data: bytes, name: str) -> str:
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(f"{name}: not UTF-8 text (byte {exc.start}: 0x{data[exc.start]:02x}); save it as UTF-8") from None


def read_text(path: str | Path, what: str = "file", limit: int | None = MAX_FILE_BYTES) -> str:
    """The file as UTF-8 text, or one line naming the file and the first bad byte."""
    text = decode(read_bytes(path, what, limit), str(path))
    if "\x00" in text:
        raise InputError(f"{path}: contains NUL bytes (byte {text.index(chr(0))}); not a text {what}")
    return text


class _Loader(yaml.SafeLoader):
    """SafeLoader with YAML 1.2 floats (7.5e5, 1e-3 are numbers, as in every other YAML/JSON reader)."""


_FLOAT12 = re.compile(r"""^(?:[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?(?:[eE][-+]?[0-9]+)
    |[-+]?\.[0-9_]+(?:[eE][-+]?[0-9]+)?
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""", re.X)
# Keep the resolver order of SafeLoader (int before float): register a second float pattern that
# also accepts an exponent without a dot; plain integers still resolve as int (checked first).
_Loader.yaml_implicit_resolvers = {k: list(v) for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
for _first in list("-+0123456789."):
    _Loader.yaml_implicit_resolvers.setdefault(_first, []).append(("tag:yaml.org,2002:float", _FLOAT12))

_STANDARD_TAGS = {"tag:yaml.org,2002:" + t for t in ("str", "int", "float", "bool", "null", "map", "seq", "timestamp",
                                                     "binary", "merge", "omap", "pairs", "set", "value")}


def _key_text(node) -> str:
    return str(node.value) if isinstance(node, yaml.ScalarNode) else "?"


def _check_events(text: str, name: str) -> None:
    """Depth and alias count on the event stream (no tree is built yet)."""
    depth = aliases = 0
    try:
        for event in yaml.parse(text, Loader=_Loader):
            if isinstance(event, (yaml.MappingStartEvent, yaml.SequenceStartEvent)):
                depth += 1
                if depth > MAX_DEPTH:
                    line = event.start_mark.line + 1 if event.start_mark else "?"
                    raise InputError(f"{name}: nested deeper than {MAX_DEPTH} levels (line {line})")
            elif isinstance(event, (yaml.MappingEndEvent, yaml.SequenceEndEvent)):
                depth -= 1
            elif isinstance(event, yaml.AliasEvent):
                aliases += 1
                if aliases > MAX_ALIASES:
                    line = event.start_mark.line + 1 if event.start_mark else "?"
                    raise InputError(f"{name}: more than {MAX_ALIASES} YAML aliases (line {line}); write the values out")
    except yaml.YAMLError as exc:
        raise _yaml_error(exc, name) from None


def _yaml_error(exc: yaml.YAMLError, name: str) -> InputError:
    mark = getattr(exc, "problem_mark", None)
    at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
    problem = getattr(exc, "problem", None)
    return InputError(f"{name}: not valid YAML{at}{f' ({problem})' if problem else ''}")


def _check_tree(root, name: str) -> None:
    """Duplicate keys (with their key path), non-scalar keys, unknown tags, expanded size (aliases counted)."""
    sizes: dict[int, int] = {}

    def size(node, path: str, depth: int) -> int:
        if id(node) in sizes:
            return sizes[id(node)]
        if node.tag not in _STANDARD_TAGS:
            raise InputError(f"{name}: {path or '(top level)'}: unsupported YAML tag {node.tag}")
        total = 1
        if isinstance(node, yaml.MappingNode):
            seen = {}
            for knode, vnode in node.value:
                if not isinstance(knode, yaml.ScalarNode):
                    raise InputError(f"{name}: {path or '(top level)'}: a mapping key must be a plain value, "
                                     f"not a {'list' if isinstance(knode, yaml.SequenceNode) else 'mapping'} "
                                     f"(line {knode.start_mark.line + 1})")
                key = _key_text(knode)
                sub = f"{path}.{key}" if path else key
                if key in seen and knode.tag != "tag:yaml.org,2002:merge":
                    raise InputError(f"{name}: {sub}: duplicate key (lines {seen[key]} and {knode.start_mark.line + 1}); "
                                     "YAML would keep only the last")
                seen[key] = knode.start_mark.line + 1
                total += size(vnode, sub, depth + 1)
        elif isinstance(node, yaml.SequenceNode):
            for i, item in enumerate(node.value):
                total += size(item, f"{path}[{i}]", depth + 1)
        if total > MAX_EXPANDED_NODES:
            raise InputError(f"{name}: {path or '(top level)'}: expands to more than {MAX_EXPANDED_NODES:,} values "
                             "(YAML aliases); write the values out")
        sizes[id(node)] = total
        return total

    size(root, "", 0)


def load_yaml(text: str, name: str):
    """Parse YAML text strictly (see the module docstring); ``name`` is the file named in errors."""
    if len(text) > MAX_FILE_BYTES:
        raise InputError(f"{name}: {len(text):,} characters, larger than any input file ({MAX_FILE_BYTES:,})")
    _check_events(text, name)
    loader = _Loader(text)
    try:
        root = loader.get_single_node()
        if root is None:
            return None
        _check_tree(root, name)
        return loader.construct_document(root)
    except InputError:
        raise
    except yaml.YAMLError as exc:
        raise _yaml_error(exc, name) from None
    except (ValueError, TypeError, OverflowError) as exc:  # e.g. a timestamp like 2026-13-45
        raise InputError(f"{name}: not valid YAML ({exc})") from None
    finally:
        loader.dispose()


def read_yaml(path: str | Path, what: str = "file"):
    return load_yaml(read_text(path, what), str(path))


def load_json(text: str, name: str) -> dict:
    """A JSON object: refuses duplicate keys, nesting beyond MAX_DEPTH and any other top level."""

    def pairs(items):
        out = {}
        for k, v in items:
            if k in out:
                raise InputError(f"{name}: {k}: duplicate key")
            out[k] = v
        return out

    depth = max_depth = 0
    in_string = escape = False
    for ch in text:  # a cheap depth pre-scan: json.loads recurses
        if in_string:
            if escape:
                escape = False
            elif ch == "\\":
                escape = True
            elif ch == '"':
                in_string = False
        elif ch == '"':
            in_string = True
        elif ch in "[{":
            depth += 1
            if depth > MAX_DEPTH:
                raise InputError(f"{name}: nested deeper than {MAX_DEPTH} levels")
        elif ch in "]}":
            depth -= 1
    try:
        value = json.loads(text, object_pairs_hook=pairs, parse_constant=lambda c: float(c))
    except json.JSONDecodeError as exc:
        raise InputError(f"{name}: not valid JSON (line {exc.lineno}, column {exc.colno}: {exc.msg})") from None
    if not isinstance(value, dict):
        raise InputError(f"{name}: must be a JSON object, got {type(value).__name__}")
    return value


def type_name(value) -> str:
    return {dict: "mapping", list: "list", str: "text", bool: "true/false", type(None): "nothing"}.get(type(value), type(value).__name__)


def number(value, where: str, low: float = -math.inf, high: float = math.inf, strict_low: bool = False,
           strict_high: bool = False, integer: bool = False, unit: str = "") -> float:
    """A real number (not a boolean, not text), finite and inside its range; else one line naming ``where``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        hint = " (write it without quotes)" if isinstance(value, str) and _FLOAT12.match(value.strip() or "x") else ""
        raise InputError(f"{where}: must be a number, got {value!r}{hint}")
    v = float(value)
    if not math.isfinite(v):
        raise InputError(f"{where}: must be finite, got {value!r}")
    if integer and v != int(v):
        raise InputError(f"{where}: must be an integer, got {value!r}")
    u = f" {unit}" if unit else ""
    if (strict_low and v <= low) or v < low:
        raise InputError(f"{where}: must be {'>' if strict_low else '>='} {low:g}{u}, got {v:g}")
    if (strict_high and v >= high) or v > high:
        raise InputError(f"{where}: must be {'<' if strict_high else '<='} {high:g}{u}, got {v:g}")
    return v
