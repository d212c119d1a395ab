"""The valve-controlled mechanism carrying the pump's lumped moment (mean + ripple, sign over centre)."""

import numpy as np
import pytest

from swashplate.errors import ConfigError
from swashplate.experiments.step import PumpLoad
from swashplate.experiments.valve import run_valve_step
from swashplate.solve import SolverOptions


def test_valve_step_against_the_lumped_pump(paper_params):
    q = SolverOptions(progress=False)
    run = run_valve_step(paper_params, duration_s=0.6, options=q,
                         pump=PumpLoad(speed_rpm=1500, pressure_mpa=35, model="lumped"))
    r = run.result
    late = r.time_s > 0.5
    # destroking at a positive angle, with the ripple at z n = 225 Hz on top
    assert -450 < r["load_moment_nm"][late].mean() < -250
    assert np.ptp(r["load_moment_nm"][late]) > 50
    # slower than without the pump's moment: the cylinder's force is near its 5 MPa x area limit
    free = run_valve_step(paper_params, duration_s=0.6, options=q)
    assert run.metrics["rise_time_s"] > 1.5 * free.metrics["rise_time_s"]
    with pytest.raises(ConfigError, match="lumped"):
        run_valve_step(paper_params, duration_s=0.1, options=q, pump=PumpLoad(model="chambers"))
