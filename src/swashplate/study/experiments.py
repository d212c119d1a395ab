"""The experiments a study can run: read from the one registry, :mod:`swashplate.experiments.registry`.

Each entry there declares its options (a study spec sets them under ``[experiment]`` or sweeps them as
``experiment.<option>``), its run function and the metrics it records; this module keeps the names the study
layer calls (``check_options``, ``metric_names``, ``run_experiment``).

* ``step``: :func:`swashplate.experiments.step.run_step` (optionally against the pump);
* ``switching``: :func:`swashplate.experiments.switching.run_switching` (``compensation = true/false``);
* ``frequency``: the mechanism linearised at rest at ``offset_deg`` (closed-loop -3 dB cutoff on a dense grid,
  loop margins), plus optional sine tests of the nonlinear model at ``sine_frequencies_hz``;
* ``pump``: :func:`swashplate.experiments.pump.run_pump`, the numeric entries of its summary.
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
