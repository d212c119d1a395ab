"""Plausibility ranges of every physical parameter, and the unit slip a value outside them most likely is.

Each entry is ``(plausible_lo, usual_lo, usual_hi, plausible_hi)`` in the field's SI unit:

* outside ``[plausible_lo, plausible_hi]`` the value cannot describe a swash plate pump drive of any size we
  model (a 2 kW to 500 kW class machine): :func:`check_value` raises :class:`~swashplate.errors.ConfigError`,
  naming the unit the value looks like it was typed in (``N/um`` for ``N/m``, ``mm`` for ``m``, ``rpm`` for
  ``rad/s`` ...) and the SI value that would mean;
* inside it but outside ``[usual_lo, usual_hi]`` it is merely unusual: a :class:`PlausibilityWarning`
  (the CLI prints it as one ``warning:`` line) and the run goes on.

The table itself is data, ``ranges.toml`` beside this module (a new physical field gets its line there; a circuit
element's fields declare theirs beside its block, :mod:`swashplate.systems.blocks.hydraulic`). Anchors:
the catalogue and literature classes of ``parameters.md`` (docs/parameters.md); the bounds are wide on
purpose (a decade or more around the anchors) so that a real machine is never refused, while the slips of
10^3 to 10^6 that a wrong prefix gives are. Fields not listed are non-physical (optimiser settings, counts,
choices) and keep only the schema's hard limits.
"""

from __future__ import annotations

import math
import tomllib
import warnings
from importlib import resources

from ..errors import ConfigError, SwashplateWarning

__all__ = ["RANGES", "UNIT_SLIPS", "PlausibilityWarning", "check_value", "range_comment", "slip_hint"]


class PlausibilityWarning(SwashplateWarning):
    """A parameter value inside its plausible range but outside the usual one (printed as ``warning: ...``)."""


_PI = math.pi

#: SI unit -> (unit a user may have typed instead, factor from that unit to SI).
UNIT_SLIPS: dict[str, tuple[tuple[str, float], ...]] = {
    "m": (("mm", 1e-3), ("um", 1e-6), ("cm", 1e-2)),
    "m^2": (("mm^2", 1e-6), ("cm^2", 1e-4)),
    "m^3": (("cm^3", 1e-6), ("L", 1e-3), ("mm^3", 1e-9)),
    "m^3/s": (("L/min", 1e-3 / 60), ("L/s", 1e-3), ("cm^3/s", 1e-6)),
    "m^3/(s*Pa)": (("L/(min*bar)", 1e-3 / 60 / 1e5), ("L/(min*MPa)", 1e-3 / 60 / 1e6), ("m^3/(s*bar)", 1e-5)),
    "Pa": (("MPa", 1e6), ("bar", 1e5), ("kPa", 1e3), ("GPa", 1e9), ("psi", 6894.757)),
    "N/m": (("N/um", 1e6), ("N/mm", 1e3)),
    "N*s/m": (("N*s/mm", 1e3),),
    "rad": (("deg", _PI / 180),),
    "rad/s": (("rpm", 2 * _PI / 60), ("deg/s", _PI / 180)),
    "kg*m^2": (("kg*cm^2", 1e-4), ("kg*mm^2", 1e-6), ("g*cm^2", 1e-7)),
    "H": (("mH", 1e-3), ("uH", 1e-6)),
    "F": (("uF", 1e-6), ("nF", 1e-9)),
    "s": (("ms", 1e-3), ("us", 1e-6)),
    "kg": (("g", 1e-3),),
    "Hz": (("kHz", 1e3), ("rad/s", 1 / (2 * _PI))),
    "N": (("kN", 1e3),),
    "N*m": (("N*mm", 1e-3), ("kN*m", 1e3)),
    "N*m/rad": (("N*m/deg", 180 / _PI), ("N*mm/rad", 1e-3)),
    "N*m*s/rad": (("N*mm*s/rad", 1e-3),),
    "N*m/A": (("mN*m/A", 1e-3), ("N*cm/A", 1e-2)),
    "V*s/rad": (("V/krpm", 60 / (2 * _PI * 1000)), ("mV*s/rad", 1e-3)),
    "kg/m^3": (("g/cm^3", 1e3), ("kg/L", 1e3)),
    "Pa*s": (("mPa*s (cP)", 1e-3),),
    "ohm": (("mohm", 1e-3),),
    "A": (("mA", 1e-3),),
    "V": (("kV", 1e3), ("mV", 1e-3)),
    "m/s": (("mm/s", 1e-3),),
}

def _load_ranges() -> dict[str, tuple[float, float, float, float]]:
    """``ranges.toml`` (beside this module; one table per parameter section, ``field = [four numbers]``)."""
    data = tomllib.loads(resources.files(__package__).joinpath("ranges.toml").read_text(encoding="utf-8"))
    table = {}
    for section, fields in data.items():
        for name, span in fields.items():
            if len(span) != 4 or not all(isinstance(v, int | float) for v in span):
                raise ImportError(f"params/ranges.toml: {section}.{name} must be [plausible_lo, usual_lo, usual_hi, "
                                  "plausible_hi]")
            table[f"{section}.{name}"] = tuple(float(v) for v in span)
    return table


#: "section.field" -> (plausible_lo, usual_lo, usual_hi, plausible_hi), SI: the data of ``ranges.toml``.
RANGES: dict[str, tuple[float, float, float, float]] = _load_ranges()


def _inside(value: float, lo: float, hi: float) -> bool:
    return lo <= value <= hi


def slip_hint(key: str, value: float, unit: str, table: dict | None = None) -> str:
    """``"; looks like N/um; give N/m (4.2e+08)"`` when a prefix or unit slip puts ``value`` in its usual range
    (or, failing that, its plausible range); ``""`` when none does."""
    table = RANGES if table is None else table
    if key not in table or not math.isfinite(value) or value == 0:
        return ""
    p_lo, u_lo, u_hi, p_hi = table[key]
    for lo, hi in ((u_lo, u_hi), (p_lo, p_hi)):
        # UNIT_SLIPS lists the likelier slip first (MPa before bar): the first that fits is named
        fits = [(name, value * f) for name, f in UNIT_SLIPS.get(unit, ()) if _inside(value * f, lo, hi)]
        if fits:
            name, si = fits[0]
            return f"; looks like {name}; give {unit} ({_num(si)})"
    return ""


def _num(x: float) -> str:
    """Short number: 4 significant digits, exponent without '+' and leading zeros (1.2e8, 3.3e-4)."""
    text = f"{x:.4g}"
    if "e" in text:
        mant, exp = text.split("e")
        text = f"{mant}e{int(exp)}"
    return text


def _span(lo: float, hi: float, unit: str) -> str:
    u = f" {unit}" if unit not in ("", "-") else ""
    return f"{_num(lo)} to {_num(hi)}{u}"


def check_value(key: str, value: float, unit: str, label: str | None = None, table: dict | None = None) -> None:
    """Raise ConfigError outside the plausible range, warn outside the usual one (no-op for unlisted fields).
    ``label``: the name the message gives the value (default ``key``); ``table``: the ranges (default
    :data:`RANGES`; a circuit element's field passes its own, declared beside its block:
    :class:`swashplate.systems.blocks.hydraulic.Field`)."""
    table = RANGES if table is None else table
    if key not in table:
        return
    name = label or key
    p_lo, u_lo, u_hi, p_hi = table[key]
    if not _inside(value, p_lo, p_hi):
        hint = slip_hint(key, value, unit, table) or f"; check the unit ({unit or 'dimensionless'})"
        raise ConfigError(f"{name} = {value!r}: implausible (expected {_span(p_lo, p_hi, unit)}){hint}")
    if not _inside(value, u_lo, u_hi):
        hint = slip_hint(key, value, unit, table)
        warnings.warn(
            PlausibilityWarning(
                f"{name} = {value!r}: unusual (typically {_span(u_lo, u_hi, unit)}); check it{hint}"
            ),
            stacklevel=4,
        )


def range_comment(key: str, unit: str) -> str | None:
    """The template's comment line documenting ``key``'s ranges, or None for an unlisted field."""
    if key not in RANGES:
        return None
    p_lo, u_lo, u_hi, p_hi = RANGES[key]
    return f"#   range: usual {_span(u_lo, u_hi, unit)} (else a warning); plausible {_span(p_lo, p_hi, '')} (else an error)"
