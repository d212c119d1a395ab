"""Parameters: frozen, typed sections loaded from TOML and validated.

``load_parameters(None)`` gives the paper's example (``paper.toml``); ``load_parameters(path)`` a user's file.
Every problem is a one-line :class:`~swashplate.errors.ConfigError` naming the field, the value and what is
allowed. Variants are made with :meth:`Parameters.replaced`, which validates again.
"""

from __future__ import annotations

import dataclasses
import math
import os
import tomllib
from importlib import resources
from pathlib import Path

from ..errors import ConfigError
from . import mechanism as _mech
from . import piezo as _piezo_module
from . import pump as _pump_module
from . import valve as _valve_module
from ._schema import build_section
from .files import check_referenced_files
from .mechanism import SECTIONS as _MECHANISM_SECTIONS
from .valve import check_baseline as check_valve_baseline

#: Modules that contribute sections beyond the mechanism's. Each has ``SECTIONS`` and may define
#: ``cross_check(params)`` raising ConfigError for checks that involve more than one field. Checks that only
#: matter to one experiment are not cross checks: :func:`check_valve_baseline` runs where the baseline runs.
_COMPONENT_MODULES = (_piezo_module, _pump_module, _valve_module)

__all__ = [
    "Parameters",
    "SECTIONS",
    "load_parameters",
    "default_parameters",
    "calibrated_parameters",
    "apply_calibration",
    "parse_parameters",
    "template_text",
    "template_with_values",
    "dump_template",
    "check_valve_baseline",
    "check_referenced_files",
]

#: TOML table name -> section dataclass, in file order. Each component module of this package contributes
#: its own ``SECTIONS``; :class:`Parameters` has one attribute per entry.
SECTIONS: dict[str, type] = {**_MECHANISM_SECTIONS}
for _m in _COMPONENT_MODULES:
    SECTIONS.update(_m.SECTIONS)


@dataclasses.dataclass(frozen=True)
class Parameters:
    """All parameter sections of one configuration (SI units), one typed attribute per entry of :data:`SECTIONS`
    (``p.motor``, ``p.ball_screw``, ...), plus ``source`` (where it was read from). Declared field by field so that
    type checkers and editors see every section; the import-time check below keeps it equal to SECTIONS."""

    motor: _mech.MotorParams
    coupling: _mech.CouplingParams
    ball_screw: _mech.BallScrewParams
    double_nut: _mech.DoubleNutParams
    piezo_preload: _mech.PiezoPreloadParams
    friction: _mech.LuGreParams
    swash_plate: _mech.SwashPlateParams
    load: _mech.LoadParams
    controller: _mech.ControllerParams
    stiffness_compensation: _mech.StiffnessCompensationParams
    piezo: _piezo_module.PiezoParams
    piezo_experiment: _piezo_module.PiezoExperimentParams
    pso: _piezo_module.PsoParams
    piezo_control: _piezo_module.PiezoControlParams
    pump: _pump_module.PumpParams
    valve_plate: _pump_module.ValvePlateParams
    fluid: _pump_module.FluidParams
    circuit: _pump_module.CircuitParams
    valve: _valve_module.ServoValveParams
    valve_cylinder: _valve_module.ControlCylinderParams
    valve_controller: _valve_module.ValveControllerParams
    source: str = "paper.toml"

    def as_dict(self) -> dict[str, dict]:
        return {name: dataclasses.asdict(getattr(self, name)) for name in SECTIONS}

    def replaced(self, **changes) -> Parameters:
        """A validated copy with ``section__field=value`` (or ``**{"section.field": value}``) changed."""
        data = self.as_dict()
        for key, value in changes.items():
            section, _, fld = key.replace("__", ".").partition(".")
            if section not in data or fld not in data[section]:
                raise ConfigError(f"{key}: no such parameter (use section.field, e.g. friction.coulomb_n)")
            data[section][fld] = value
        return parse_parameters(data, source=self.source)


def _check_declaration() -> None:
    import typing

    hints = typing.get_type_hints(Parameters)
    hints.pop("source")
    if list(hints) != list(SECTIONS) or any(hints[k] is not v for k, v in SECTIONS.items()):
        raise ImportError("params.Parameters must declare exactly the sections of SECTIONS, in order")


_check_declaration()


def _cross_check(p: Parameters) -> None:
    """Checks that involve more than one field."""
    bs, dn, sw = p.ball_screw, p.double_nut, p.swash_plate
    if bs.root_diameter_m >= bs.nominal_diameter_m:
        raise ConfigError(
            f"ball_screw.root_diameter_m = {bs.root_diameter_m}: must be below nominal_diameter_m = {bs.nominal_diameter_m}"
        )
    if p.friction.static_n < p.friction.coulomb_n:
        raise ConfigError(
            f"friction.static_n = {p.friction.static_n}: must be >= friction.coulomb_n = {p.friction.coulomb_n}"
        )
    if bs.youngs_modulus_pa <= bs.shear_modulus_pa:
        raise ConfigError(
            f"ball_screw.shear_modulus_pa = {bs.shear_modulus_pa:g}: must be below youngs_modulus_pa "
            f"(steel: E = 206e9, G = 79.3e9; check for a unit slip)"
        )
    travel = sw.lever_m * (math.tan(sw.max_angle_rad) if sw.kinematics == "tangent" else sw.max_angle_rad)
    if bs.bearing_to_nut_at_centre_m <= travel:
        raise ConfigError(
            f"ball_screw.bearing_to_nut_at_centre_m = {bs.bearing_to_nut_at_centre_m}: must exceed the nut travel "
            f"{travel:.4g} m (swash_plate.lever_m * tan(max_angle_rad)) so the nut never reaches the bearing"
        )
    pz = p.piezo_preload
    if pz.force_n > pz.blocking_force_n:
        raise ConfigError(
            f"piezo_preload.force_n = {pz.force_n}: must be within [0, blocking_force_n = {pz.blocking_force_n}]"
        )
    if dn.base_preload_n + pz.blocking_force_n >= dn.dynamic_load_rating_n:
        raise ConfigError(
            f"double_nut.base_preload_n = {dn.base_preload_n}: base preload plus the piezo's blocking force "
            f"({pz.blocking_force_n}) must stay below the load rating dynamic_load_rating_n = {dn.dynamic_load_rating_n}"
        )
    if dn.base_preload_n > 0.15 * dn.dynamic_load_rating_n:
        raise ConfigError(
            f"double_nut.base_preload_n = {dn.base_preload_n}: above 15 % of the load rating "
            f"({0.15 * dn.dynamic_load_rating_n:g} N); catalogues allow up to 10 % of C for a double nut"
        )
    if p.load.kind == "table" and not p.load.table_csv:
        raise ConfigError('load.table_csv is empty: kind = "table" needs a CSV with columns time_s, moment_nm')
    if p.load.kind == "sine" and p.load.frequency_hz <= 0 and p.load.amplitude_nm != 0:
        raise ConfigError(f"load.frequency_hz = {p.load.frequency_hz}: a sine load needs a positive frequency")
    if p.motor.back_emf_v_s_per_rad * p.motor.max_speed_rad_s >= p.motor.max_voltage_v:
        raise ConfigError(
            f"motor.max_speed_rad_s = {p.motor.max_speed_rad_s}: its back-EMF "
            f"{p.motor.back_emf_v_s_per_rad * p.motor.max_speed_rad_s:.4g} V exceeds max_voltage_v = "
            f"{p.motor.max_voltage_v}; lower the speed limit or check for an rpm/rad/s slip"
        )


def parse_parameters(data: dict, source: str = "<dict>", base_dir: Path | None = None) -> Parameters:
    """Validate a nested dict (as read from TOML) and build :class:`Parameters`."""
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: the top level must be a table")
    unknown = [k for k in data if k not in SECTIONS]
    if unknown:
        raise ConfigError(
            f"{source}: unknown section [{unknown[0]}]; allowed sections: {', '.join(SECTIONS)}"
        )
    missing = [k for k in SECTIONS if k not in data]
    if missing:
        raise ConfigError(
            f"{source}: section [{missing[0]}] is missing; write a complete template with "
            "'swashplate params --dump FILE'"
        )
    sections = {name: build_section(cls, data[name], name) for name, cls in SECTIONS.items()}
    load = sections["load"]
    if load.table_csv and base_dir is not None and not os.path.isabs(load.table_csv):
        sections["load"] = dataclasses.replace(load, table_csv=str((base_dir / load.table_csv).resolve()))
    params = Parameters(**sections, source=source)
    _cross_check(params)
    for module in _COMPONENT_MODULES:
        check = getattr(module, "cross_check", None)
        if check is not None:
            check(params)
    return params


def _with_range_comments(text: str) -> str:
    """``text`` with a ``#   range: ...`` comment line after every key that has plausibility ranges."""
    import re

    from .ranges import range_comment

    out, section = [], None
    for line in text.splitlines():
        out.append(line)
        m = re.match(r"^\s*\[(\w+)\]\s*(#.*)?$", line)
        if m:
            section = m.group(1)
            continue
        m = re.match(r"^\s*(\w+)\s*=", line)
        if m and section in SECTIONS:
            fields = {f.name: f for f in dataclasses.fields(SECTIONS[section])}
            f = fields.get(m.group(1))
            comment = range_comment(f"{section}.{m.group(1)}", f.metadata["unit"]) if f else None
            if comment:
                out.append(comment)
    return "\n".join(out) + "\n"


def template_text() -> str:
    """The paper's parameter file, with every value's source and its plausibility ranges: the template users edit.

    Ranges (:mod:`swashplate.params.ranges`) are written as a comment line under each key, generated from the
    table the validation uses, so the documentation cannot drift from the check.
    """
    return _with_range_comments(resources.files(__package__).joinpath("paper.toml").read_text(encoding="utf-8"))


def default_parameters() -> Parameters:
    """The paper's worked example."""
    return parse_parameters(tomllib.loads(template_text()), source="paper.toml")


def calibrated_parameters() -> Parameters:
    """The paper's example with the calibrated overlay ``paper_calibrated.toml`` applied (its header says how it
    was fitted: ``swashplate calibrate``, improved PSO over the assumed lever, loop and valve values)."""
    return apply_calibration(default_parameters())


def apply_calibration(params: Parameters) -> Parameters:
    """``params`` with the values of the calibrated overlay ``paper_calibrated.toml`` put in."""
    overlay = tomllib.loads(resources.files(__package__).joinpath("paper_calibrated.toml").read_text(encoding="utf-8"))
    changes = {f"{sec}.{k}": v for sec, table in overlay.items() for k, v in table.items()}
    return params.replaced(**changes)


def load_parameters(path: str | os.PathLike | None = None) -> Parameters:
    """Load and validate a parameter file; ``None`` gives the paper's example."""
    if path is None:
        return default_parameters()
    from ..io import read_toml

    path = Path(path)
    data = read_toml(path, "parameter file", f" (write a template with 'swashplate params --dump {path}')")
    return parse_parameters(data, source=str(path), base_dir=path.parent)


def template_with_values(values: dict, note: str, text: str | None = None, validate: bool = True) -> str:
    """A parameter file with ``{"section.field": value}`` replaced, each changed line tagged ``[T] <note>``.

    ``text``: the file to edit (default: the template, the paper's example); every other line is kept, so each
    other value keeps its source tag. With ``validate`` the result is parsed and checked before it is returned,
    so a caller never writes a file that ``load_parameters`` would reject (a user's file with relative CSV paths
    can only be checked where it is written: pass ``validate=False`` and load it from there).
    """
    import re

    lines = (template_text() if text is None else text).splitlines()
    section = None
    pending = dict(values)
    for k, line in enumerate(lines):
        m = re.match(r"^\s*\[(\w+)\]\s*(#.*)?$", line)
        if m:
            section = m.group(1)
            continue
        m = re.match(r"^\s*(\w+)(\s*=\s*)([^#]*?)(\s*)(#.*)?$", line)
        if m and section and f"{section}.{m.group(1)}" in pending:
            v = pending.pop(f"{section}.{m.group(1)}")
            text_v = f'"{v}"' if isinstance(v, str) else ("true" if v is True else "false" if v is False else repr(v))
            lines[k] = f"{m.group(1)} = {text_v:<24s} # [T] {note}; was {m.group(3).strip()}"
    if pending:
        raise ConfigError(f"{next(iter(pending))}: no such line in the parameter file to replace; write a complete "
                          "file with 'swashplate params --dump FILE'")
    out = "\n".join(lines) + "\n"
    if validate:
        parse_parameters(tomllib.loads(out), source="<edited parameters>")
    return out


def dump_template(path: str | os.PathLike) -> None:
    """Write the complete, commented template (the paper's example) to ``path``, atomically."""
    from ..io import atomic_write

    with atomic_write(path, "w") as fh:
        fh.write(template_text())
