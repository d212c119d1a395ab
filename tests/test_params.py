"""Parameter files: the template round trip and every kind of bad input."""

import math
import re
import tomllib

import pytest

from swashplate.errors import ConfigError
from swashplate.params import SECTIONS, default_parameters, load_parameters, parse_parameters, template_text


def _data():
    return tomllib.loads(template_text())


def test_every_value_in_paper_toml_is_tagged_with_a_source():
    for lineno, line in enumerate(template_text().splitlines(), 1):
        if "=" in line and not line.lstrip().startswith("#"):
            assert re.search(r"#\s*\[(P|C|L|A)[^\]]*\]", line), f"paper.toml line {lineno} has no source tag: {line}"


def test_template_round_trip(tmp_path):
    from swashplate.params import dump_template

    f = tmp_path / "p.toml"
    dump_template(f)
    assert load_parameters(f).as_dict() == default_parameters().as_dict()


def test_template_covers_every_field():
    data = _data()
    import dataclasses

    for name, cls in SECTIONS.items():
        assert set(data[name]) == {f.name for f in dataclasses.fields(cls)}


def _broken(section, key, value):
    d = _data()
    if value is _DELETE:
        del d[section][key]
    else:
        d[section][key] = value
    return d


_DELETE = object()


@pytest.mark.parametrize(
    ("section", "key", "value", "pattern"),
    [
        ("motor", "rotor_inertia_kg_m2", -1e-4, r"motor\.rotor_inertia_kg_m2 = -0\.0001: out of range; allowed > 0"),
        ("double_nut", "nut_mass_kg", -1.0, r"double_nut\.nut_mass_kg = -1\.0: out of range"),
        ("ball_screw", "lead_m", 0.0, r"ball_screw\.lead_m = 0\.0: out of range; allowed \(0, 0\.2\]"),
        ("ball_screw", "lead_m", "10 mm", r"ball_screw\.lead_m = '10 mm': must be a number"),
        ("ball_screw", "lead_m", math.nan, r"ball_screw\.lead_m = nan: must be finite"),
        ("ball_screw", "lead_m", math.inf, r"ball_screw\.lead_m = inf: must be finite"),
        ("ball_screw", "lead_m", 10.0, r"ball_screw\.lead_m = 10\.0: out of range"),  # mm typed as m
        ("motor", "max_speed_rad_s", 5000.0, r"motor\.max_speed_rad_s = 5000\.0: implausible.*looks like rpm; give rad/s \(523\.6\)"),  # rpm typed as rad/s
        ("motor", "max_speed_rad_s", 1000.0, r"motor\.max_speed_rad_s = 1000\.0: its back-EMF"),
        ("double_nut", "base_preload_n", 11000.0, r"double_nut\.base_preload_n = 11000\.0: base preload plus"),
        ("double_nut", "base_preload_n", 2000.0, r"double_nut\.base_preload_n = 2000\.0: above 15 %"),
        ("friction", "static_n", 10.0, r"friction\.static_n = 10\.0: must be >= friction\.coulomb_n"),
        ("swash_plate", "kinematics", "sine", r"swash_plate\.kinematics = 'sine': allowed 'tangent', 'small_angle'"),
        ("motor", "resistance_ohm", _DELETE, r"motor\.resistance_ohm is missing"),
        ("motor", "resistanse_ohm", 1.5, r"\[motor\] unknown key 'resistanse_ohm'"),
        ("swash_plate", "lever_m", True, r"swash_plate\.lever_m = True: must be a number"),
        ("piezo_preload", "force_n", 5000.0, r"piezo_preload\.force_n = 5000\.0: must be within \[0, blocking_force_n"),
        ("ball_screw", "shear_modulus_pa", 250e9, r"ball_screw\.shear_modulus_pa = .*must be below youngs_modulus_pa"),
        ("ball_screw", "shear_modulus_pa", 79.3e10, r"ball_screw\.shear_modulus_pa = .*implausible"),
        ("load", "kind", "table", r"load\.table_csv is empty"),
    ],
)
@pytest.mark.filterwarnings("ignore::swashplate.errors.SwashplateWarning")
def test_bad_values_give_one_line_errors_naming_the_field(section, key, value, pattern):
    with pytest.raises(ConfigError) as exc:
        parse_parameters(_broken(section, key, value))
    msg = str(exc.value)
    assert "\n" not in msg
    assert re.search(pattern, msg), msg


def test_unknown_and_missing_sections():
    d = _data()
    d["motors"] = d.pop("motor")
    with pytest.raises(ConfigError, match=r"unknown section \[motors\]"):
        parse_parameters(d)
    d = _data()
    del d["friction"]
    with pytest.raises(ConfigError, match=r"section \[friction\] is missing"):
        parse_parameters(d)


def test_replaced_validates_again(paper_params):
    q = paper_params.replaced(**{"friction.coulomb_n": 20.0})
    assert q.friction.coulomb_n == 20.0 and paper_params.friction.coulomb_n == 40.0
    with pytest.raises(ConfigError, match="friction.coulomb_n"):
        paper_params.replaced(**{"friction.coulomb_n": -1.0})
    with pytest.raises(ConfigError, match="no such parameter"):
        paper_params.replaced(**{"friction.nope": 1.0})


def test_bad_toml_file(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text("[motor\nx = 1\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_parameters(f)
    with pytest.raises(ConfigError, match="parameter file not found"):
        load_parameters(tmp_path / "missing.toml")
