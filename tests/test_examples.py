"""Every example in examples/ parses and validates (the study specs through the same checks as the CLI)."""

from pathlib import Path

import pytest

from swashplate.study.spec import load_spec

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("study_*.toml"))


def test_there_are_examples():
    assert len(EXAMPLES) >= 2


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_example_study_spec_is_valid(path):
    spec = load_spec(path)
    assert len(spec.cases) >= 4


@pytest.mark.slow
@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_example_study_runs_clean_small(path):
    """The first and the last case of every example (a grid's last is its largest lever), as specified: none fails.

    A check that only one experiment needs (the valve baseline's cylinder stroke) must not fail another's case.
    """
    import math

    from swashplate.study.runner import run_case

    spec = load_spec(path)
    for case in (spec.cases[0], spec.cases[-1]):
        row = run_case(case)
        assert row["status"] == "ok", (case.inputs, row["error"])
        for metric in spec.metrics:
            value = row["metrics"][metric]
            assert value is None or isinstance(value, bool) or math.isfinite(value), (metric, value)


def test_lever_study_cases_are_valid_for_the_electromechanical_step():
    """Every lever of the grid example builds a valid parameter set (none is refused by the valve's check)."""
    spec = load_spec(next(p for p in EXAMPLES if "lever" in p.name))
    for case in spec.cases:
        changes = {k: v for k, v in case.inputs.items() if not k.startswith("experiment.")}
        case.base.replaced(**changes)


PARAMETER_FILES = sorted(p for p in EXAMPLES[0].parent.glob("*.toml") if not p.name.startswith("study_"))


def test_there_are_parameter_file_examples():
    assert {p.name for p in PARAMETER_FILES} >= {"closed_charged.toml", "hopsan_inline.toml"}


@pytest.mark.parametrize("path", PARAMETER_FILES, ids=lambda p: p.name)
def test_parameter_file_example_is_valid(path, run_cli):
    """``params --config`` opens every CSV the file refers to and checks it: exit 0, no error line."""
    code, out, err = run_cli("params", "--config", path)
    assert code == 0, err
    assert "error:" not in err


@pytest.mark.slow
@pytest.mark.parametrize("path", PARAMETER_FILES, ids=lambda p: p.name)
def test_parameter_file_example_runs_clean_small(path):
    """A short pump run on each parameter-file example: it integrates, and the delivered flow is the geometric
    displacement's less compression and leakage: at most the theoretical flow, and more than 60 % of it (the Hopsan
    case's laminar gaps take 24 %, tests/evals/test_hopsan_inline.py checks its figures)."""
    import math

    from swashplate.experiments.pump import run_pump
    from swashplate.params import load_parameters
    from swashplate.solve import SolverOptions

    run = run_pump(load_parameters(path), angle_deg=13.0, duration_s=0.12, settle_revs=1,
                   options=SolverOptions(progress=False))
    s = run.summary
    assert all(math.isfinite(v) for v in s.values() if isinstance(v, float)), s
    assert 0.60 * s["theoretical_flow_l_min"] < s["mean_flow_l_min"] <= s["theoretical_flow_l_min"], s
