"""The one experiment registry: options, run functions, metric names and figures declared once, read by the CLI,
``reproduce`` and ``study``."""

from dataclasses import replace

import pytest

from swashplate.errors import ConfigError
from swashplate.experiments import registry as reg
from swashplate.experiments.reproduce import SUMMARY_KEYS
from swashplate.solve import SolverOptions

CHEAP = {"step": {"duration_s": 0.05}, "frequency": {}, "pump": {"duration_s": 0.13}}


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


def test_options_validate_with_the_flag_or_the_field_in_the_message(paper_params):
    step = reg.EXPERIMENTS["step"]
    with pytest.raises(ConfigError, match=r"^--target-deg = 25.0: must be within \+-18 deg"):
        step.check_cli(paper_params, target_deg=25.0)
    with pytest.raises(ConfigError, match=r"^--duration-s = 0.0: must be > 0"):
        step.check_cli(paper_params, duration_s=0.0)
    with pytest.raises(ConfigError, match=r"^experiment.duration_s = -1.0: must be > 0"):
        reg.check_options("step", {"duration_s": -1.0})
    assert step.check_cli(paper_params, target_deg=10, speed_rpm=None) == {"target_deg": 10.0, "speed_rpm": None}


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


@pytest.mark.parametrize("command, experiment", [("step", "step"), ("switching", "switching")])
def test_cli_flags_are_declared_by_the_registry(command, experiment):
    import inspect
    import typing

    from swashplate.cli import _register_subcommands, app

    _register_subcommands()
    cb = next(c.callback for c in app.registered_commands if c.name == command)
    hints = typing.get_type_hints(cb, include_extras=True)
    sig = inspect.signature(cb)
    e = reg.EXPERIMENTS[experiment]
    shared = [o for o in e.options if o.name in sig.parameters and o.kind is not bool]  # flags keep --no-friction
    assert len(shared) >= 5, [o.name for o in shared]
    for o in shared:
        info = typing.get_args(hints[o.name])[1]
        assert info.default == o.flag  # the flag name comes from the option's name
        assert info.help.endswith(o.doc + ".") or info.help == o.help
        assert sig.parameters[o.name].default == o.default
