"""One small schema layer for everything we load or are given: typed checks at the edge.

Every loader (controller parameter JSON, NN model npz, GLISp session JSON) and every env
constructor checks its inputs with these functions before using them. A failure is a
`LoadError` (a ConfigError, so the CLI prints it as one ``hapticsim: error:`` line)
whose message names the file, the field and what was expected, e.g.
``e.json: field 'm_ef': expected a list of 5 finite numbers, got 'abc'``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import types
import typing
from pathlib import Path
from typing import Any, Mapping, Sequence

from hapticsim.errors import ConfigError

__all__ = ["LoadError", "Where", "expect_int", "expect_keys", "expect_mapping", "expect_number",
           "expect_numbers", "expect_str", "read_json", "render_size", "typed_fields"]

#: Largest magnitude a loaded parameter may have: finite but absurd values (1e308) overflow
#: in the first trial, so they are refused at the edge.
MAX_MAGNITUDE = 1e6


class LoadError(ConfigError):
    """A file or argument that does not match its schema; the message says where and what."""


class Where:
    """Names the source (a file, or "argument") in the messages of the checks."""

    def __init__(self, source: str | Path) -> None:
        self.source = str(source)

    def error(self, field: str | None, expected: str, got: Any) -> LoadError:
        shown = repr(got)
        if len(shown) > 60:
            shown = shown[:57] + "..."
        at = f": field {field!r}" if field else ""
        return LoadError(f"{self.source}{at}: expected {expected}, got {shown}")


def read_json(path: str | Path) -> Any:
    """The JSON value in `path`; a missing, unreadable or malformed file is a LoadError naming it."""
    path = Path(path)
    if not str(path).strip() or not path.name:
        raise LoadError(f"empty path {str(path)!r}: give a file name")
    if not path.is_file():
        raise LoadError(f"{path}: not a file (missing, or a folder)")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise LoadError(f"{path}: cannot be read as UTF-8 text ({exc})") from None
    try:
        return json.loads(text, parse_constant=_no_constant)
    except json.JSONDecodeError as exc:
        raise LoadError(f"{path}: invalid JSON at line {exc.lineno} column {exc.colno}: {exc.msg}") from None
    except ValueError as exc:
        raise LoadError(f"{path}: {exc}") from None
    except RecursionError:
        raise LoadError(f"{path}: JSON nested too deeply") from None


def _no_constant(name: str) -> float:
    raise ValueError(f"{name} is not a number JSON allows")


def expect_mapping(where: Where, value: Any, field: str | None = None) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        raise where.error(field, "a JSON object", value)
    return value


def expect_keys(where: Where, value: Mapping[str, Any], allowed: Sequence[str], field: str | None = None) -> None:
    unknown = sorted(set(value) - set(allowed))
    if unknown:
        raise where.error(field, f"only the fields {', '.join(allowed)}", f"unknown field(s) {', '.join(map(str, unknown))}")


def expect_number(where: Where, value: Any, field: str, low: float = -MAX_MAGNITUDE, high: float = MAX_MAGNITUDE,
                  low_open: bool = False) -> float:
    """A real number (not a bool, not NaN or inf) in [low, high] (or (low, high] with `low_open`)."""
    bracket = "(" if low_open else "["
    expected = f"a finite number in {bracket}{low:g}, {high:g}]"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise where.error(field, expected, value)
    number = float(value) if abs(value) < 1e308 or isinstance(value, float) else math.inf
    if not math.isfinite(number) or number > high or number < low or (low_open and number == low):
        raise where.error(field, expected, value)
    return number


def expect_int(where: Where, value: Any, field: str, low: int = 0, high: int = 10**9) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise where.error(field, f"an integer in [{low}, {high}]", value)
    return int(value)


def expect_str(where: Where, value: Any, field: str, choices: Sequence[str] | None = None) -> str:
    if not isinstance(value, str) or (choices is not None and value not in choices):
        expected = f"one of {', '.join(map(repr, choices))}" if choices is not None else "a string"
        raise where.error(field, expected, value)
    return value


def expect_numbers(where: Where, value: Any, field: str, length: int | None = None, low: float = -MAX_MAGNITUDE,
                   high: float = MAX_MAGNITUDE) -> tuple[float, ...]:
    """A list of finite numbers in [low, high], of `length` items when given."""
    size = f"{length} " if length is not None else ""
    expected = f"a list of {size}finite numbers in [{low:g}, {high:g}]"
    if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, Sequence):
        raise where.error(field, expected, value)
    if length is not None and len(value) != length:
        raise where.error(field, expected, value)
    try:
        return tuple(expect_number(where, v, field, low, high) for v in value)
    except LoadError:
        raise where.error(field, expected, value) from None


def render_size(width: Any, height: Any) -> tuple[int, int]:
    """(height, width) of an env's rgb_array frames: integers in [1, 8192]."""
    where = Where("argument")
    return expect_int(where, height, "height", 1, 8192), expect_int(where, width, "width", 1, 8192)


def typed_fields(where: Where, cls: type, data: Any, field_prefix: str = "") -> dict[str, Any]:
    """The fields of dataclass `cls` in the JSON object `data`, each checked against its type.

    Understands the annotations our parameter dataclasses use: float, int, bool, str,
    ``tuple[float, ...]``, ``tuple[tuple[str, ...], ...]`` and ``X | None``. Unknown keys
    are refused; missing ones are left to the dataclass's defaults. The returned values
    are plain (tuples for lists), ready for ``cls(**values)``.
    """
    data = expect_mapping(where, data, field_prefix.rstrip(".") or None)
    hints = typing.get_type_hints(cls)
    names = [f.name for f in dataclasses.fields(cls) if f.init]
    expect_keys(where, data, names, field_prefix.rstrip(".") or None)
    return {name: _typed(where, hints[name], value, field_prefix + name) for name, value in data.items()}


def _typed(where: Where, hint: Any, value: Any, field: str) -> Any:
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        (inner,) = [a for a in args if a is not type(None)]
        return _typed(where, inner, value, field)
    if hint is bool:
        if not isinstance(value, bool):
            raise where.error(field, "true or false", value)
        return value
    if hint is float:
        return expect_number(where, value, field)
    if hint is int:
        return expect_int(where, value, field, -(10**9), 10**9)
    if hint is str:
        return expect_str(where, value, field)
    if origin is tuple and len(args) == 2 and args[1] is Ellipsis:
        if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, Sequence):
            raise where.error(field, f"a list of {_name(args[0])}", value)
        return tuple(_typed(where, args[0], item, f"{field}[{i}]") for i, item in enumerate(value))
    raise TypeError(f"typed_fields does not know the annotation {hint!r} of {field}")  # a bug of ours


def _name(hint: Any) -> str:
    if typing.get_origin(hint) is tuple:
        return f"lists of {_name(typing.get_args(hint)[0])}"
    return {float: "numbers", int: "integers", str: "strings", bool: "booleans"}.get(hint, str(hint))
