"""Plausibility ranges: unit slips are refused naming the slip, unusual values warn, shipped files stay valid."""

from __future__ import annotations

import dataclasses
import re
import tomllib
import typing
import warnings
from pathlib import Path

import pytest

from swashplate.errors import ConfigError
from swashplate.params import SECTIONS, default_parameters, template_text
from swashplate.params.ranges import RANGES, PlausibilityWarning

ROOT = Path(__file__).resolve().parents[1]

#: (field, value as a user might slip it, the unit named, the SI value suggested)
SLIPS = [
    ("double_nut.catalogue_rigidity_n_per_m", 120.0, "N/um", "1.2e8"),
    ("double_nut.catalogue_rigidity_n_per_m", 420e3, "N/mm", "4.2e8"),
    ("piezo_preload.stack_stiffness_n_per_m", 100.0, "N/um", "1e8"),
    ("ball_screw.lead_m", 10.0, "mm", "0.01"),
    ("ball_screw.nominal_diameter_m", 20.0, "mm", "0.02"),
    ("ball_screw.youngs_modulus_pa", 206.0, "GPa", "2.06e11"),
    ("swash_plate.lever_m", 100.0, "mm", "0.1"),
    ("swash_plate.max_angle_rad", 18.0, "deg", "0.3142"),
    ("stiffness_compensation.move_threshold_rad", 2.0, "deg", "0.03491"),
    ("motor.max_speed_rad_s", 5000.0, "rpm", "523.6"),
    ("motor.rotor_inertia_kg_m2", 1.13, "kg*cm^2", "0.000113"),
    ("motor.inductance_h", 3300.0, "uH", "0.0033"),
    ("circuit.shaft_speed_rad_s", 1500.0, "rpm", "157.1"),
    ("circuit.delivery_pressure_pa", 35.0, "MPa", "3.5e7"),
    ("circuit.relief_pressure_pa", 420.0, "bar", "4.2e7"),
    ("circuit.line_volume_m3", 0.5, "L", "0.0005"),
    ("fluid.bulk_modulus_pa", 1600.0, "MPa", "1.6e9"),
    ("fluid.density_kg_m3", 0.87, "g/cm^3", "870"),
    ("fluid.viscosity_pa_s", 30.0, "mPa*s", "0.03"),
    ("pump.dead_volume_m3", 10.0, "cm^3", "1e-5"),
    ("pump.piston_diameter_m", 22.2, "mm", "0.0222"),
    ("pump.piston_clearance_m", 12.0, "um", "1.2e-5"),
    ("valve_plate.port_angle_rad", 150.0, "deg", "2.618"),
    ("valve_plate.window_area_m2", 100.0, "mm^2", "0.0001"),
    ("valve.rated_flow_m3_s", 20.0, "L/min", "0.0003333"),
    ("valve.supply_pressure_pa", 5.0, "MPa", "5e6"),
    ("valve_cylinder.piston_diameter_m", 40.0, "mm", "0.04"),
    ("valve_cylinder.dead_volume_m3", 57.0, "cm^3", "5.7e-5"),
    ("piezo.capacitance_f", 6.0, "uF", "6e-6"),
    ("friction.stribeck_velocity_m_s", 2.0, "mm/s", "0.002"),
    ("controller.derivative_filter_time_s", 5.0, "ms", "0.005"),
]


@pytest.mark.parametrize(("key", "value", "unit", "si"), SLIPS, ids=[f"{k}={v}" for k, v, _, _ in SLIPS])
def test_unit_slip_refused_naming_field_value_and_slip(key, value, unit, si):
    with pytest.raises(ConfigError) as exc:
        default_parameters().replaced(**{key: value})
    msg = str(exc.value)
    assert "\n" not in msg
    assert msg.startswith(f"{key} = {value!r}:"), msg
    assert re.search(rf"looks like {re.escape(unit)}[ ;(]", msg + " "), msg
    assert f"({si})" in msg, msg


def test_value_far_outside_without_known_slip_says_check_the_unit():
    with pytest.raises(ConfigError, match=r"double_nut\.catalogue_rigidity_n_per_m = 1e\+20: implausible.*check the unit"):
        default_parameters().replaced(**{"double_nut.catalogue_rigidity_n_per_m": 1e20})


def test_unusual_value_warns_and_runs_on():
    with pytest.warns(PlausibilityWarning, match=r"valve_cylinder\.spring_stiffness_n_per_m = 40\.0: unusual.*N/mm"):
        p = default_parameters().replaced(**{"valve_cylinder.spring_stiffness_n_per_m": 40.0})
    assert p.valve_cylinder.spring_stiffness_n_per_m == 40.0


def _physical_float_fields():
    for name, cls in SECTIONS.items():
        if name == "pso":  # optimiser settings: bounded by the schema, not physical
            continue
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            if hints[f.name] is float:
                yield f"{name}.{f.name}", f


def test_every_physical_field_has_a_range_consistent_with_the_schema():
    """A new physical field needs its entry in params/ranges.toml (usual and plausible span, in SI)."""
    keys = dict(_physical_float_fields())
    assert set(keys) <= set(RANGES), f"add to params/ranges.toml: {sorted(set(keys) - set(RANGES))}"
    assert set(RANGES) <= set(keys), sorted(set(RANGES) - set(keys))
    for key, (p_lo, u_lo, u_hi, p_hi) in RANGES.items():
        assert p_lo <= u_lo <= u_hi <= p_hi, key
        meta = keys[key].metadata
        if meta["lo"] is not None:
            assert u_hi > meta["lo"], key


def test_paper_values_are_usual_no_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error", PlausibilityWarning)
        p = default_parameters()
    data = p.as_dict()
    for key, (_, u_lo, u_hi, _) in RANGES.items():
        section, fld = key.split(".")
        assert u_lo <= data[section][fld] <= u_hi, key


def test_template_documents_every_range():
    text = template_text()
    lines = text.splitlines()
    section = None
    documented = set()
    for i, line in enumerate(lines):
        if m := re.match(r"^\[(\w+)\]", line):
            section = m.group(1)
        elif (m := re.match(r"^(\w+)\s*=", line)) and f"{section}.{m.group(1)}" in RANGES:
            assert lines[i + 1].startswith("#   range: usual"), line
            documented.add(f"{section}.{m.group(1)}")
    assert documented == set(RANGES)
    assert tomllib.loads(text)  # still valid TOML


def test_shipped_examples_bases_and_values_are_plausible():
    from swashplate.study.spec import load_spec

    with warnings.catch_warnings():
        warnings.simplefilter("error", PlausibilityWarning)
        for path in sorted((ROOT / "examples").glob("*.toml")):
            if not path.name.startswith("study_"):  # a parameter file (hopsan_inline.toml): all plausible
                from swashplate.params import load_parameters

                load_parameters(path)
                continue
            spec = load_spec(path)
            assert spec.cases
