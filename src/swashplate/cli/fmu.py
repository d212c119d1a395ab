"""CLI command ``fmu``: export the electromechanical mechanism as an FMI 2.0 co-simulation FMU."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .app import ConfigOpt, app


@app.command("fmu")
def fmu_cmd(
    out: Annotated[Path, typer.Option("--out", help="FMU file to write, e.g. mechanism.fmu.")],
    config: ConfigOpt = None,
) -> None:
    """Build an FMI 2.0 co-simulation FMU of the mechanism (pythonfmu), parameters from the config.

    Inputs: angle_command_deg, load_moment_nm, piezo_force_n; outputs: swash_angle_deg, motor_current_a,
    drive_force_n, stiffness_n_per_m; parameters: initial_angle_deg, relative_tolerance, friction. The importer's
    Python needs swashplate installed.
    """
    from ..fmu import build_mechanism_fmu, slave_signals
    from ..params import load_parameters

    params = load_parameters(config)
    path = build_mechanism_fmu(out, params)
    sig = slave_signals()
    typer.echo(f"wrote {path}: FMI 2.0 co-simulation, inputs {', '.join(n for n, _ in sig['inputs'])}; outputs "
               f"{', '.join(n for n, _ in sig['outputs'])}; parameters from {params.source}")
