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
