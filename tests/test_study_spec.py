"""Study spec validation and case generation, the sensitivity measure, the tuned parameter file (fast tests)."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

from swashplate.errors import ConfigError
from swashplate.study.analysis import standardized_regression
from swashplate.study.spec import load_spec, parse_spec

GRID = """
[study]
name = "grid"
experiment = "step"
metrics = ["overshoot_pct", "settling_time_s"]
[experiment]
duration_s = 0.1
[cases]
method = "grid"
[cases.parameters]
"swash_plate.lever_m" = [0.08, 0.09, 0.10]
controller.position_bandwidth_hz = [10.0, 15.0]
"""


def spec_from(text: str):
    return parse_spec(tomllib.loads(text), source="test.toml")


def test_grid_is_the_product_in_order_with_stable_distinct_keys():
    s = spec_from(GRID)
    assert len(s.cases) == 6
    assert [c.inputs for c in s.cases[:3]] == [
        {"swash_plate.lever_m": 0.08, "controller.position_bandwidth_hz": 10.0},
        {"swash_plate.lever_m": 0.08, "controller.position_bandwidth_hz": 15.0},
        {"swash_plate.lever_m": 0.09, "controller.position_bandwidth_hz": 10.0},
    ]
    assert len({c.key for c in s.cases}) == 6
    assert [c.key for c in spec_from(GRID).cases] == [c.key for c in s.cases]
    # the key depends on the experiment's options and on the base configuration, not on the metrics recorded
    assert spec_from(GRID.replace("duration_s = 0.1", "duration_s = 0.2")).cases[0].key != s.cases[0].key
    assert spec_from(GRID.replace('"overshoot_pct", ', "")).cases[0].key == s.cases[0].key
    assert s.options["duration_s"] == 0.1 and s.options["target_deg"] == 18.0


def test_latin_hypercube_hits_every_stratum_once_and_log_scale():
    text = """
[study]
experiment = "step"
[cases]
method = "latin_hypercube"
n = 40
seed = 3
[cases.parameters]
"double_nut.base_preload_n" = [400.0, 800.0]
"friction.coulomb_n" = { low = 10.0, high = 50.0, scale = "log" }
"""
    s = spec_from(text)
    assert len(s.cases) == 40
    x = np.array([c.inputs["double_nut.base_preload_n"] for c in s.cases])
    assert sorted(np.floor((x - 400.0) / 400.0 * 40).astype(int)) == list(range(40))
    f = np.log(np.array([c.inputs["friction.coulomb_n"] for c in s.cases]))
    assert sorted(np.floor((f - math.log(10)) / (math.log(50) - math.log(10)) * 40).astype(int)) == list(range(40))
    assert [c.inputs for c in spec_from(text).cases] == [c.inputs for c in s.cases]  # seeded
    assert spec_from(text.replace("seed = 3", "seed = 4")).cases[0].inputs != s.cases[0].inputs


def test_monte_carlo_distributions():
    text = """
[study]
experiment = "step"
[cases]
method = "monte_carlo"
n = 4000
seed = 11
[cases.parameters]
"friction.coulomb_n" = { distribution = "normal", std_rel = 0.1 }
"double_nut.base_preload_n" = { distribution = "uniform", low = 400.0, high = 700.0 }
"motor.resistance_ohm" = { distribution = "log-uniform", low = 0.5, high = 2.0 }
"""
    s = spec_from(text)
    c = np.array([k.inputs["friction.coulomb_n"] for k in s.cases])
    assert abs(c.mean() - 40.0) < 4 * 4.0 / math.sqrt(4000)  # mean defaults to the base value (40 N); 4 sigma
    assert c.std() == pytest.approx(4.0, rel=0.05)
    u = np.array([k.inputs["double_nut.base_preload_n"] for k in s.cases])
    assert u.min() >= 400 and u.max() <= 700 and u.mean() == pytest.approx(550, rel=0.01)
    r = np.log(np.array([k.inputs["motor.resistance_ohm"] for k in s.cases]))
    assert r.min() >= math.log(0.5) and r.max() <= math.log(2.0)
    assert r.mean() == pytest.approx(0.5 * (math.log(0.5) + math.log(2.0)), abs=0.02)


def test_experiment_options_can_be_swept_and_other_experiments_validate():
    text = GRID.replace('controller.position_bandwidth_hz = [10.0, 15.0]', '"experiment.target_deg" = [9.0, 18.0]')
    s = spec_from(text)
    assert {c.options["target_deg"] for c in s.cases} == {9.0, 18.0}
    freq = spec_from("""
[study]
experiment = "frequency"
metrics = ["cutoff_hz", "phase_margin_deg", "sine_gain_db_5hz"]
[experiment]
sine_frequencies_hz = [5.0]
[cases]
method = "grid"
[cases.parameters]
"controller.position_bandwidth_hz" = [10.0, 15.0]
""")
    assert freq.metrics[-1] == "sine_gain_db_5hz"
    sw = spec_from(GRID.replace('"step"', '"switching"').replace("[experiment]", "[experiment]\ncompensation = false"))
    assert sw.options["compensation"] is False and sw.options["from_deg"] == 18.0


BAD = [
    (GRID.replace('"overshoot_pct"', '"overshot"'), "study.metrics: 'overshot' is not a metric of 'step'; allowed:"),
    (GRID.replace('"swash_plate.lever_m"', '"swash_plate.lever"'), "cases.parameters.swash_plate.lever: no such"),
    (GRID.replace("0.08, 0.09", "-0.08, 0.09"), "cases.parameters.swash_plate.lever_m[0]"),
    (GRID.replace('"step"', '"bode_plot"'), "study.experiment = 'bode_plot': allowed"),
    (GRID.replace('method = "grid"', 'method = "sobol"'), "cases.method = 'sobol'"),
    (GRID.replace("duration_s = 0.1", "duration_s = -1.0"), "experiment.duration_s = -1.0"),
    (GRID.replace("duration_s = 0.1", "duratoin_s = 0.1"), "experiment.duratoin_s: unknown option"),
    (GRID.replace("[experiment]", "[solver]\nrtol = 5.0\n[experiment]"), "solver.rtol = 5.0"),
    (GRID.replace('method = "grid"', 'method = "monte_carlo"\nn = 10\nseed = 1'), "cases.parameters.swash_plate.lever_m"),
    (GRID.replace('method = "grid"', 'method = "latin_hypercube"\nn = 10'), "cases.seed is missing"),
    (GRID.replace("[cases.parameters]", "[cases.parameters]\n\"swash_plate.kinematics\" = [\"arc\"]"),
     "swash_plate.kinematics = 'arc'"),
    (GRID.split("[cases]")[0], "[cases] is missing"),
]


@pytest.mark.parametrize("text, message", BAD)
def test_spec_errors_are_one_line_naming_the_field(text, message):
    with pytest.raises(ConfigError) as exc:
        spec_from(text)
    assert message in str(exc.value)
    assert "\n" not in str(exc.value)


def test_mc_distribution_errors():
    base = "[study]\nexperiment = \"step\"\n[cases]\nmethod = \"monte_carlo\"\nn = 5\nseed = 0\n[cases.parameters]\n"
    for entry, msg in [
        ('"friction.coulomb_n" = { distribution = "gamma", low = 1.0, high = 2.0 }', "distribution = 'gamma'"),
        ('"friction.coulomb_n" = { distribution = "normal", mean = 40.0 }', "exactly one of std, std_rel"),
        ('"friction.coulomb_n" = { distribution = "log_uniform", low = -1.0, high = 2.0 }', "needs low > 0"),
        ('"friction.coulomb_n" = { distribution = "uniform", low = 3.0, high = 2.0 }', "must exceed low"),
        ('"swash_plate.kinematics" = { distribution = "uniform", low = 1.0, high = 2.0 }', "not a real number"),
    ]:
        with pytest.raises(ConfigError, match="cases.parameters") as exc:
            spec_from(base + entry)
        assert msg in str(exc.value), str(exc.value)


def test_cli_spec_error_exit_2_one_line_nothing_written(tmp_path, run_cli):
    spec = tmp_path / "bad.toml"
    spec.write_text(GRID.replace('"settling_time_s"', '"settle_time"'))
    out = tmp_path / "out"
    code, stdout, stderr = run_cli("study", spec, "--out", out)
    assert code == 2
    assert stderr.startswith("error: study.metrics: 'settle_time' is not a metric of 'step'; allowed: rise_time_s,")
    assert stderr.count("\n") == 1
    assert not out.exists()
    code, _, stderr = run_cli("study", tmp_path / "missing.toml", "--out", out)
    assert code == 2 and "study spec not found" in stderr and not out.exists()
    code, _, stderr = run_cli("tune", "--out", out, "--gain", "controller.position_bandwidth_hz=5")
    assert code == 2 and "section.field=LOW:HIGH" in stderr and not out.exists()
    code, _, stderr = run_cli("tune", "--out", out, "--experiment", "bode")
    assert code == 2 and "--experiment 'bode'" in stderr and not out.exists()


def test_load_spec_base_relative_to_the_spec(tmp_path):
    from swashplate.params import dump_template

    dump_template(tmp_path / "mine.toml")
    spec = tmp_path / "s.toml"
    spec.write_text(GRID.replace('experiment = "step"', 'experiment = "step"\nbase = "mine.toml"'))
    s = load_spec(spec)
    assert s.base.source.endswith("mine.toml")
    assert s.cases[0].key == spec_from(GRID).cases[0].key  # same values -> same key, whatever the file's name
    spec.write_text(GRID.replace('experiment = "step"', 'experiment = "step"\nbase = "nope.toml"'))
    with pytest.raises(ConfigError, match="study.base = 'nope.toml'"):
        load_spec(spec)


def test_src_recovers_known_coefficients_of_a_linear_function():
    rng = np.random.default_rng(0)
    n = 3000
    X = np.column_stack([rng.uniform(0, 1, n), rng.normal(5, 2, n), rng.uniform(-10, 10, n)])
    b = np.array([3.0, -2.0, 0.5])
    y = 7.0 + X @ b
    res = standardized_regression(X, y)
    expected = b * X.std(axis=0) / y.std()  # SRC_i = b_i sigma_i / sigma_y, exact for a noiseless linear model
    np.testing.assert_allclose(res["coefficients"], expected, rtol=1e-10)
    assert res["r2"] == pytest.approx(1.0, abs=1e-12)
    # independent inputs: the squared SRCs add up to R^2
    assert np.sum(res["coefficients"] ** 2) == pytest.approx(1.0, abs=0.02)
    # with noise, R^2 falls by the noise's share of the variance, and the coefficients stay
    noise = rng.normal(0, y.std(), n)
    res2 = standardized_regression(X, y + noise)
    assert res2["r2"] == pytest.approx(0.5, abs=0.04)
    np.testing.assert_allclose(res2["coefficients"], expected / math.sqrt(2), atol=0.03)
    # rank version of a monotone transform keeps the ordering; a constant column gives NaN
    r = standardized_regression(np.column_stack([X, np.ones(n)]), np.exp(y / 20), ranks=True)
    assert np.isnan(r["coefficients"][3]) and abs(r["coefficients"][2]) > abs(r["coefficients"][0]) > 0
    assert r["r2"] > 0.9


def test_tuned_text_replaces_and_tags_lines_and_loads(tmp_path):
    from swashplate.params import load_parameters, template_text
    from swashplate.study.tune import objective, parse_gain, tuned_text

    text = tuned_text(template_text(), {"controller.position_bandwidth_hz": 21.5,
                                        "stiffness_compensation.engagement_margin": 1.6}, "test")
    (tmp_path / "t.toml").write_text(text)
    p = load_parameters(tmp_path / "t.toml")
    assert p.controller.position_bandwidth_hz == 21.5 and p.stiffness_compensation.engagement_margin == 1.6
    assert text.count("# [T] tuned by swashplate tune: test; was ") == 2
    with pytest.raises(ConfigError, match="controller.nothing"):
        tuned_text(template_text(), {"controller.nothing": 1.0}, "x")
    assert parse_gain("controller.speed_bandwidth_hz=30:200") == ("controller.speed_bandwidth_hz", (30.0, 200.0))
    ok = {"status": "ok", "metrics": {"settling_time_s": 0.05, "settled_within_trace": True, "overshoot_pct": 2.0,
                                      "excess_variation_deg": 1.0}}
    assert objective(ok, 0.2) == pytest.approx(0.05 + 0.004 + 0.001)
    ok["metrics"]["settled_within_trace"] = False
    assert objective(ok, 0.2) == pytest.approx(1.2 + 0.004 + 0.001)
    assert objective({"status": "failed"}, 0.2) == math.inf


def test_constant_metric_is_marked_not_fitted():
    """A metric constant to ~1e-11 relative (as a study's rounding noise) gets no sensitivity coefficients."""
    import types

    import pandas as pd

    from swashplate.study.analysis import CONSTANT_RTOL, is_constant, summarise

    rng = np.random.default_rng(0)
    x = rng.uniform(0.08, 0.12, 30)
    df = pd.DataFrame({"status": "ok", "swash_plate.lever_m": x,
                       "flat": 18.0 * (1 + 1e-11 * rng.standard_normal(30)), "live": 3.0 * x})
    spec = types.SimpleNamespace(cases=range(30), swept=("swash_plate.lever_m",), metrics=("flat", "live"))
    s = summarise(df, spec)
    assert s["constant_metrics"] == ["flat"] and s["percentiles"]["flat"]["constant"] is True
    assert "flat" not in s["sensitivity"]
    assert s["sensitivity"]["live"]["src"]["swash_plate.lever_m"] == pytest.approx(1.0)
    assert not is_constant([1.0, 1.0 + 10 * CONSTANT_RTOL]) and is_constant([0.0, 0.0])
    res = standardized_regression(x[:, None], df["flat"].to_numpy())
    assert res.get("constant") is True and np.isnan(res["coefficients"]).all()
