import os

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture(scope="session")
def paper_params():
    from swashplate.params import default_parameters

    return default_parameters()


@pytest.fixture
def run_cli(capsys):
    """Run the CLI in-process; return (exit_code, stdout, stderr)."""
    from swashplate.cli import main

    def run(*args):
        code = main([str(a) for a in args])
        cap = capsys.readouterr()
        return code, cap.out, cap.err

    return run
