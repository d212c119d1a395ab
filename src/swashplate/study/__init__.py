"""Design studies at scale: parameter sweeps, Latin hypercubes and Monte Carlo draws of an experiment run as
independent Dask tasks, with crash-safe results, resume, an analysis report and controller tuning by PSO.

* :mod:`.spec`: the study spec (TOML) and its cases;
* :mod:`.experiments`: what a case can run and the metrics it records;
* :mod:`.runner`: execution on Dask and the results files;
* :mod:`.analysis`: plots, percentiles, standardised regression coefficients and ``report.html``;
* :mod:`.tune`: the improved PSO over controller and compensation gains, cases evaluated through the runner.
"""

from .runner import ResultStore, StudyOutcome, open_client, run_case, run_study
from .spec import Case, StudySpec, load_spec, parse_spec

__all__ = ["Case", "StudySpec", "load_spec", "parse_spec", "run_case", "run_study", "open_client", "ResultStore",
           "StudyOutcome"]
