"""The one experiment registry: options, run functions, metric names and figures declared once, read by the CLI,
``reproduce`` and ``study``."""

from dataclasses import replace

import pytest

from swashplate.errors import ConfigError
from swashplate.experiments import registry as reg
from swashplate.experiments.reproduce import SUMMARY_KEYS
from swashplate.solve import SolverOptions

CHEAP = {"step": {"duration_s": 0.05}, "frequency": {}, "pump": {"duration_s": 0.13},
         "valve_step": {"duration_s": 0.05}, "piezo_experiment": {},
         "identify": {"particles": 4, "iterations": 2}, "pso_compare": {"seeds": 2, "particles": 4, "iterations": 2}}


@pytest.mark.parametrize("name", sorted(CHEAP))
def test_a_run_produces_exactly_the_declared_metrics(paper_params, name):
    e = reg.EXPERIMENTS[name]
    opts = reg.check_options(name, CHEAP[name])
    data = reg._resolve(e.run)(paper_params, opts, SolverOptions(progress=False))
    produced = reg._resolve(e.source)(data)
    declared = e.metric_names(opts)
    assert set(declared) <= set(produced)
    assert list(e.metrics_of(data, opts)) == list(declared)


def test_a_renamed_metric_is_an_error_not_a_nan(paper_params, monkeypatch):
    e = reg.EXPERIMENTS["frequency"]
    renamed = replace(e, metrics=(reg.Metric("cutoff_frequency_hz", "Hz", "renamed"),) + e.metrics[1:])
    monkeypatch.setitem(reg.EXPERIMENTS, "frequency", renamed)
    with pytest.raises(reg.MetricMissingError, match="'cutoff_frequency_hz'"):
        reg.run_case("frequency", paper_params, reg.check_options("frequency", {}), SolverOptions(progress=False))


def test_study_reads_its_metric_names_from_the_registry(tmp_path, monkeypatch):
    from swashplate.study import load_spec

    spec = tmp_path / "s.toml"
    spec.write_text('[study]\nexperiment = "frequency"\nmetrics = ["cutoff_hz"]\n[cases]\nmethod = "grid"\n'
                    '[cases.parameters]\n"experiment.offset_deg" = [3.0, 9.0]\n')
    assert load_spec(spec).metrics == ("cutoff_hz",)
    e = reg.EXPERIMENTS["frequency"]
    monkeypatch.setitem(reg.EXPERIMENTS, "frequency",
                        replace(e, metrics=(reg.Metric("bandwidth_hz", "Hz", "renamed"),) + e.metrics[1:]))
    with pytest.raises(ConfigError, match="study.metrics: 'cutoff_hz' is not a metric of 'frequency'; allowed: "
                                          "bandwidth_hz,"):
        load_spec(spec)


@pytest.mark.parametrize("experiment, values, message", [
    ("step", {"target_deg": 25.0}, r"^--target-deg = 25.0: must be within \+-18 deg"),
    ("step", {"duration_s": 0.0}, r"^--duration-s = 0.0: must be > 0"),
    ("bode", {"points": 1}, r"^--points = 1: must be >= 2"),
    ("bode", {"points": 2.5}, r"^--points = 2.5: must be an integer"),
    ("bode", {"amplitude_deg": [1.0, -1.0]}, r"^--amplitude-deg\[1\] = -1.0: must be > 0"),
    ("identify", {"seed": 2**63}, r"^--seed = 9223372036854775808: must be <= 9223372036854775807"),
    ("identify", {"measure": "l1"}, r"^--measure = 'l1': allowed 'nrmse_range'"),
])
def test_options_validate_with_the_flag_in_the_message(paper_params, experiment, values, message):
    with pytest.raises(ConfigError, match=message):
        reg.EXPERIMENTS[experiment].check_cli(paper_params, **values)


def test_options_validate_with_the_field_in_the_message_and_normalise(paper_params):
    with pytest.raises(ConfigError, match=r"^experiment.duration_s = -1.0: must be > 0"):
        reg.check_options("step", {"duration_s": -1.0})
    assert reg.EXPERIMENTS["step"].check_cli(paper_params, target_deg=10, speed_rpm=None) == {"target_deg": 10.0,
                                                                                            "speed_rpm": None}
    assert reg.EXPERIMENTS["bode"].check_cli(paper_params, points=3, amplitude_deg=[1, 2]) == {
        "points": 3, "amplitude_deg": [1.0, 2.0]}


def test_every_summary_key_is_declared_by_a_paper_experiment():
    declared = [k for e in reg.PAPER.values() for k in e.numbers]
    assert len(declared) == len(set(declared))
    assert set(SUMMARY_KEYS) <= set(declared)


def test_paper_experiment_renders_its_figures_and_checks_its_numbers(paper_params, monkeypatch):
    from swashplate.experiments.paper import run_paper_experiment

    settings = reg.ReproSettings()
    out = run_paper_experiment("friction", paper_params, settings)
    assert set(out.figures) == {"friction"} and set(out.figures["friction"]) == {"png", "svg"}
    assert out.figures["friction"]["png"][:4] == b"\x89PNG" and out.data is None
    assert set(reg.PAPER["friction"].numbers) <= set(out.numbers)
    monkeypatch.setitem(reg.PAPER, "friction", replace(reg.PAPER["friction"], numbers=("friction_overshoot",)))
    with pytest.raises(reg.MetricMissingError, match="'friction_overshoot'"):
        run_paper_experiment("friction", paper_params, settings)


def test_registry_module_does_not_draw_figures():
    import inspect

    src = inspect.getsource(reg)
    assert "import matplotlib" not in src and "plt." not in src and "render" not in src
    for e in list(reg.EXPERIMENTS.values()) + list(reg.PAPER.values()):
        fig = getattr(e, "figure", None) or getattr(e, "figures", None)
        if fig:
            assert fig.startswith("..report."), e.name
            assert callable(reg._resolve(fig))


def _command(name):
    from swashplate.cli import _register_subcommands, app

    _register_subcommands()
    return next(c.callback for c in app.registered_commands if c.name == name)


@pytest.mark.parametrize("experiment", [n for n, e in reg.EXPERIMENTS.items() if e.command])
def test_cli_flags_are_declared_by_the_registry(experiment):
    """Every experiment command's options are generated from its registry entry: flag, help, default."""
    import inspect
    import typing

    e = reg.EXPERIMENTS[experiment]
    cb = _command(e.command)
    hints = typing.get_type_hints(cb, include_extras=True)
    sig = inspect.signature(cb)
    skipped = {"switching": {"compensation"}}.get(experiment, set())  # the command runs both
    assert {o.name for o in e.options} - skipped <= set(sig.parameters)
    for o in e.options:
        if o.name in skipped:
            continue
        info = typing.get_args(hints[o.name])[1]
        if o.name == "data":  # the record is the positional DATA argument
            assert type(info).__name__ == "ArgumentInfo"
            continue
        flag = f"{o.flag}/--no-{o.flag[2:]}" if o.kind is bool else o.flag
        assert info.default == flag  # the flag name comes from the option's name
        assert o.help[1:] in info.help, (info.help, o.help)  # its help, maybe after "With --pump: "
        assert sig.parameters[o.name].default == (None if o.kind is list else o.default)
    if e.metrics or e.extra_metrics:
        assert e.metric_names({o.name: o.default for o in e.options})


def test_metric_table_is_data_and_names_are_unique_per_experiment():
    for e in reg.EXPERIMENTS.values():
        names = e.metric_names({o.name: o.default for o in e.options})
        assert len(names) == len(set(names)), e.name
        assert all(m.unit is not None and m.doc for m in e.metrics), e.name
    assert reg.metric_group("frequency")[0] == reg.Metric("cutoff_hz", "Hz",
                                                          "closed-loop -3 dB frequency (re DC), linearised")


def test_a_metric_renamed_in_the_registry_is_renamed_in_the_clis_metrics_json(tmp_path, run_cli, monkeypatch):
    """metrics.json holds exactly the registry's metric names (plus the run's context); a registry name the run
    does not produce stops the command with one error line naming it, before any file is written."""
    import json

    e = reg.EXPERIMENTS["valve_step"]
    args = ("valve-step", "--duration-s", "0.05", "--out")
    code, _, err = run_cli(*args, tmp_path / "a")
    assert code == 0, err
    written = json.loads((tmp_path / "a" / "metrics.json").read_text())
    assert [k for k in written if k in e.metric_names()] == list(e.metric_names())
    assert set(written) - set(e.metric_names()) == {"from_deg", "target_deg", "config", "solver", "run_record"}
    renamed = replace(e, metrics=(reg.Metric("rise_s", "s", "renamed"),) + e.metrics[1:])
    monkeypatch.setitem(reg.EXPERIMENTS, "valve_step", renamed)
    code, _, err = run_cli(*args, tmp_path / "b")
    assert code == 2 and "produced no metric 'rise_s'" in err and err.count("\n") == 1
    assert not (tmp_path / "b").exists()


def test_a_study_asking_for_an_unknown_metric_of_a_generated_command_is_refused(tmp_path):
    from swashplate.study import load_spec

    spec = tmp_path / "s.toml"
    spec.write_text('[study]\nexperiment = "valve_step"\nmetrics = ["rise_time"]\n[cases]\nmethod = "grid"\n'
                    '[cases.parameters]\n"experiment.target_deg" = [9.0, 18.0]\n')
    with pytest.raises(ConfigError, match="study.metrics: 'rise_time' is not a metric of 'valve_step'; allowed: "
                                          "rise_time_s,"):
        load_spec(spec)
