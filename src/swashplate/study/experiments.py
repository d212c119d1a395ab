"""The experiments a study can run: read from the one registry, :mod:`swashplate.experiments.registry`.

Each entry there declares its options (a study spec sets them under ``[experiment]`` or sweeps them as
``experiment.<option>``), its run function and the metrics it records; this module keeps the names the study
layer calls (``check_options``, ``metric_names``, ``run_experiment``). Any registered experiment can be studied:
``step``, ``switching``, ``friction``, ``frequency`` (linearised, optional sine tests), ``pump``, ``valve_step``,
``bode`` (give ``workers = 1`` inside a study), ``piezo_experiment``, ``identify`` and ``pso_compare`` (on
``data``, a CSV record, or the simulated paper test), ``piezo_control``.
"""

from __future__ import annotations

from ..experiments.registry import (
    EXPERIMENTS,
    Option,
    check_metrics,
    check_option,
    check_options,
    metric_names,
)
from ..experiments.registry import run_case as run_experiment

__all__ = ["Option", "EXPERIMENTS", "metric_names", "check_metrics", "check_option", "check_options",
           "run_experiment"]
