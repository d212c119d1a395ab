"""Generic machinery for typed, frozen parameter sections loaded from TOML.

A section is a frozen dataclass whose fields carry metadata made by :func:`spec`: the allowed range,
the unit and a one-line description. :func:`build_section` turns a TOML table into such an object and
reports the first problem as a one-line :class:`~swashplate.errors.ConfigError` that names the field,
the value and what is allowed (unknown key, missing key, wrong type, NaN/inf, out of range, outside the
plausible range of :mod:`.ranges` with the likely unit slip; merely unusual values warn).
"""

from __future__ import annotations

import dataclasses
import math
import typing
from typing import Any

from ..errors import ConfigError
from .ranges import check_value, slip_hint

__all__ = ["spec", "build_section", "section_fields"]


def spec(
    unit: str,
    doc: str,
    *,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    hi_open: bool = False,
    choices: tuple[str, ...] | None = None,
    parse=None,
    default: Any = dataclasses.MISSING,
) -> Any:
    """A dataclass field with validation metadata (no default: every value comes from the file).

    ``parse(where, value) -> value``: a field of its own structure (a list of tables) validated by that function;
    with ``default`` the key may be left out of the file (``parse`` fields only)."""
    return dataclasses.field(
        default=default,
        metadata={
            "parse": parse,
            "unit": unit,
            "doc": doc,
            "lo": lo,
            "hi": hi,
            "lo_open": lo_open,
            "hi_open": hi_open,
            "choices": choices,
        }
    )


def section_fields(cls) -> tuple[dataclasses.Field, ...]:
    return dataclasses.fields(cls)


def _allowed(meta: dict) -> str:
    lo, hi = meta["lo"], meta["hi"]
    unit = f" {meta['unit']}" if meta["unit"] not in ("", "-") else ""
    if lo is not None and hi is not None:
        return f"{'(' if meta['lo_open'] else '['}{lo:g}, {hi:g}{')' if meta['hi_open'] else ']'}{unit}"
    if lo is not None:
        return f"{'>' if meta['lo_open'] else '>='} {lo:g}{unit}"
    if hi is not None:
        return f"{'<' if meta['hi_open'] else '<='} {hi:g}{unit}"
    return "any finite number"


def _check_number(where: str, value: Any, meta: dict, want_int: bool) -> float | int:
    if isinstance(value, bool) or not isinstance(value, int | float):
        kind = "an integer" if want_int else "a number"
        raise ConfigError(f"{where} = {value!r}: must be {kind} ({_allowed(meta)})")
    if want_int and not isinstance(value, int):
        raise ConfigError(f"{where} = {value!r}: must be an integer ({_allowed(meta)})")
    if isinstance(value, float) and not math.isfinite(value):
        raise ConfigError(f"{where} = {value!r}: must be finite ({_allowed(meta)})")
    lo, hi = meta["lo"], meta["hi"]
    bad = (
        (lo is not None and (value < lo or (meta["lo_open"] and value == lo)))
        or (hi is not None and (value > hi or (meta["hi_open"] and value == hi)))
    )
    if bad:
        hint = slip_hint(where, float(value), meta["unit"])
        raise ConfigError(f"{where} = {value!r}: out of range; allowed {_allowed(meta)}{hint}")
    if not want_int:
        check_value(where, float(value), meta["unit"])
    return value if want_int else float(value)


def build_section(cls, table: Any, section: str):
    """Validate a TOML table against the section dataclass ``cls`` and build it."""
    if not isinstance(table, dict):
        raise ConfigError(f"[{section}] must be a table, got {type(table).__name__}")
    hints = typing.get_type_hints(cls)
    names = [f.name for f in section_fields(cls)]
    unknown = [k for k in table if k not in names]
    if unknown:
        raise ConfigError(
            f"[{section}] unknown key {unknown[0]!r}; allowed keys: {', '.join(names)} (check the spelling and the unit suffix)"
        )
    kwargs = {}
    for f in section_fields(cls):
        where = f"{section}.{f.name}"
        meta = f.metadata
        if f.name not in table:
            if meta.get("parse") and f.default is not dataclasses.MISSING:
                kwargs[f.name] = f.default
                continue
            raise ConfigError(f"{where} is missing; add it ({f.metadata['doc']}, {f.metadata['unit']})")
        value = table[f.name]
        typ = hints[f.name]
        if meta.get("parse"):
            value = meta["parse"](where, value)
        elif typ is bool:
            if not isinstance(value, bool):
                raise ConfigError(f"{where} = {value!r}: must be true or false")
        elif typ is str:
            if not isinstance(value, str):
                raise ConfigError(f"{where} = {value!r}: must be a string")
            if meta["choices"] and value not in meta["choices"]:
                raise ConfigError(f"{where} = {value!r}: allowed {', '.join(map(repr, meta['choices']))}")
        elif typ is int:
            value = _check_number(where, value, meta, want_int=True)
        elif typ is float:
            value = _check_number(where, value, meta, want_int=False)
        elif typing.get_origin(typ) is tuple:
            if not isinstance(value, list | tuple) or not value:
                raise ConfigError(f"{where} = {value!r}: must be a non-empty list of numbers")
            value = tuple(_check_number(f"{where}[{i}]", v, meta, want_int=False) for i, v in enumerate(value))
        else:  # pragma: no cover - schema authoring error
            raise TypeError(f"unsupported field type {typ} for {where}")
        kwargs[f.name] = value
    return cls(**kwargs)
