"""A small typed-schema engine for scene files.

A schema is a frozen dataclass whose fields carry ``metadata`` made by
:func:`param`: a help line, bounds or choices. :func:`build` turns a nested
dict (parsed TOML) into instances, rejecting unknown keys with their full key
path and out-of-range values with the key, the value and the allowed range.
Nested dataclasses are sub-tables; ``tuple[SomeDataclass, ...]`` fields are
arrays of tables (``[[solids]]``); ``dict[str, float]`` fields are tables of
free keys (``{ N2 = 0.79, O2 = 0.21 }``), each value checked as the value type
(the keys themselves are checked by the scene's cross-checks).
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from dataclasses import MISSING, field

from .errors import ConfigError

REQUIRED = MISSING


def param(default=REQUIRED, *, help: str, bounds: tuple | None = None, choices: tuple | None = None,
          open_low: bool = False, open_high: bool = False, default_factory=MISSING,
          item_bounds: tuple | None = None):
    """Declare a scene field.

    Parameters
    ----------
    default : object
        Default value, or :data:`REQUIRED`.
    help : str
        One line a user reads in ``cdmelt plan --schema`` and in error messages.
    bounds : (low, high)
        Inclusive numeric bounds; ``None`` on either side means unbounded.
        ``open_low``/``open_high`` make that side exclusive.
    choices : tuple
        Allowed values for a string field.
    item_bounds : tuple of (low, high)
        For a field of fixed-length tuples (e.g. ``[[t_s, T_K], ...]``): the inclusive
        bounds of each position, checked on every element; ``bounds`` of an array
        field apply to every number in it.
    """
    meta = {"help": help, "bounds": bounds, "choices": choices, "open_low": open_low, "open_high": open_high,
            "item_bounds": item_bounds}
    if default_factory is not MISSING:
        return field(default_factory=default_factory, metadata=meta)
    return field(default=default, metadata=meta)


def _fmt_range(lo, hi, open_low, open_high) -> str:
    left = "(" if open_low else "["
    right = ")" if open_high else "]"
    lo_s = "-inf" if lo is None else repr(lo)
    hi_s = "inf" if hi is None else repr(hi)
    return f"{left}{lo_s}, {hi_s}{right}"


def _unwrap_optional(tp):
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if len(args) == 1:
            return args[0], True
    return tp, False


def _convert(value, tp, path: str, meta: dict):
    tp, optional = _unwrap_optional(tp)
    if value is None:
        if optional:
            return None
        raise ConfigError(f"{path}: a value is required")
    origin = typing.get_origin(tp)
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, dict):
            raise ConfigError(f"{path}: expected a table, got {value!r}")
        return build(tp, value, path)
    if origin is dict:
        key_tp, value_tp = typing.get_args(tp)
        if not isinstance(value, dict):
            raise ConfigError(f"{path}: expected a table, got {value!r}")
        return {_convert(k, key_tp, path, {}): _convert(v, value_tp, f"{path}.{k}", meta) for k, v in value.items()}
    if origin is tuple:
        args = typing.get_args(tp)
        inner = args[0]
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{path}: expected an array, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            items = [_convert(v, inner, f"{path}[{i}]", meta) for i, v in enumerate(value)]
        else:
            if len(value) != len(args):
                raise ConfigError(f"{path}: expected {len(args)} values, got {len(value)}")
            per_item = meta.get("item_bounds")
            items = [_convert(v, a, f"{path}[{i}]", meta if not per_item else
                              {**meta, "bounds": per_item[i], "open_low": False, "open_high": False})
                     for i, (v, a) in enumerate(zip(value, args))]
        return tuple(items)
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{path}: expected true or false, got {value!r}")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{path}: expected an integer, got {value!r}")
        _check_bounds(value, path, meta)
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{path}: expected a number, got {value!r}")
        value = float(value)
        if not math.isfinite(value):
            raise ConfigError(f"{path}: expected a finite number, got {value!r}")
        _check_bounds(value, path, meta)
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{path}: expected a string, got {value!r}")
        choices = meta.get("choices")
        if choices and value not in choices:
            raise ConfigError(f"{path} = {value!r} is not allowed; allowed values: {', '.join(map(repr, choices))}")
        return value
    raise TypeError(f"schema type {tp!r} at {path} is not supported")


def _check_bounds(value, path, meta):
    bounds = meta.get("bounds")
    if not bounds:
        return
    lo, hi = bounds
    ol, oh = meta.get("open_low", False), meta.get("open_high", False)
    bad = (lo is not None and (value < lo or (ol and value == lo))) or (
        hi is not None and (value > hi or (oh and value == hi))
    )
    if bad:
        raise ConfigError(f"{path} = {value!r} is out of range; allowed {_fmt_range(lo, hi, ol, oh)}")


def build(cls, data: dict, path: str = ""):
    """Build dataclass ``cls`` from the mapping ``data``; ``path`` prefixes key names in errors."""
    hints = typing.get_type_hints(cls)
    fields = _schema_fields(cls)
    unknown = [k for k in data if k not in fields]
    if unknown:
        where = path or "the scene"
        allowed = ", ".join(sorted(fields))
        raise ConfigError(f"unknown key {_join(path, unknown[0])!r} in {where}; allowed keys here: {allowed}")
    kwargs = {}
    for name, f in fields.items():
        key = _join(path, name)
        if name in data:
            kwargs[name] = _convert(data[name], hints[name], key, dict(f.metadata))
        elif f.default is MISSING and f.default_factory is MISSING:
            raise ConfigError(f"missing required key {key!r}: {f.metadata.get('help', '')}")
    return cls(**kwargs)


def _schema_fields(cls) -> dict:
    """Fields declared with :func:`param`; other fields (derived state) are not scene keys."""
    return {f.name: f for f in dataclasses.fields(cls) if "help" in f.metadata}


def _join(path: str, name: str) -> str:
    return f"{path}.{name}" if path else name


def describe(cls, prefix: str = "") -> list[tuple[str, str, str, str]]:
    """Rows (key, type, default, help) for every field of a schema, nested tables expanded."""
    rows = []
    hints = typing.get_type_hints(cls)
    for f in _schema_fields(cls).values():
        key = _join(prefix, f.name)
        tp, _ = _unwrap_optional(hints[f.name])
        if dataclasses.is_dataclass(tp):
            rows.extend(describe(tp, key))
            continue
        if typing.get_origin(tp) is tuple and dataclasses.is_dataclass(typing.get_args(tp)[0]):
            rows.extend(describe(typing.get_args(tp)[0], f"{key}[]"))
            continue
        if f.default is not MISSING:
            default = repr(f.default)
        elif f.default_factory is not MISSING:
            default = repr(f.default_factory())
        else:
            default = "required"
        meta = f.metadata
        extra = ""
        if meta.get("bounds"):
            extra = f" range {_fmt_range(*meta['bounds'], meta['open_low'], meta['open_high'])}"
        if meta.get("choices"):
            extra = f" one of {', '.join(meta['choices'])}"
        rows.append((key, getattr(tp, "__name__", str(tp)), default, meta.get("help", "") + extra))
    return rows
