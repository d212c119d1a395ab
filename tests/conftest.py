import os

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")
# every system on the run-time composition (compiled once for the whole suite), no per-shape compilation in the
# background competing with the tests for the two cores (swashplate/systems/specialise.py; tests/test_runtime.py
# checks that the generated modules give the same numbers and exercises the default policy)
os.environ.setdefault("SWASHPLATE_KERNELS", "runtime")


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


def pytest_collection_modifyitems(config, items):
    """Tests that share a module-scoped fixture (one simulation, one ``reproduce`` run) go to one xdist worker
    (``make test`` runs ``--dist loadgroup``): otherwise each worker that gets one of them builds the fixture again
    (two ``reproduce`` runs instead of one). Tests with an explicit ``xdist_group`` keep theirs."""
    for item in items:
        if item.get_closest_marker("xdist_group") is not None:
            continue
        defs = getattr(getattr(item, "_fixtureinfo", None), "name2fixturedefs", {})
        if any(d[-1].scope == "module" for d in defs.values() if d):
            item.add_marker(pytest.mark.xdist_group(item.module.__name__))


def pytest_configure(config):
    """On a cold cache (a fresh clone), start compiling the shared integrator in a background process at once, as
    the CLI does (:func:`swashplate.solve._shared.compile_in_background`): the workers collect and run their first
    tests meanwhile, instead of one compiling it while the other waits on its lock. The controller only."""
    if not hasattr(config, "workerinput"):
        from swashplate.solve._shared import compile_in_background

        compile_in_background()
