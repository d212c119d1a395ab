"""Identification: PSO (standard and improved, Eqs 18–21) as a general optimiser over a vectorised cost
(:mod:`.pso`); the Bouc–Wen fitting problem and its fitness definitions (:mod:`.bouc_wen_fit`); the exact
reference fit that certifies the optimum (:mod:`.reference_fit`); measured-data reading and validation
(:mod:`.data`)."""

from .bouc_wen_fit import MEASURES, BoucWenProblem, fitness_definition, swarm_cost
from .data import Measurement, read_measurement, validate_measurement
from .pso import PsoResult, PsoSettings, minimize
from .reference_fit import ReferenceFit, reference_fit

__all__ = [
    "MEASURES",
    "BoucWenProblem",
    "fitness_definition",
    "swarm_cost",
    "Measurement",
    "read_measurement",
    "validate_measurement",
    "PsoResult",
    "PsoSettings",
    "minimize",
    "ReferenceFit",
    "reference_fit",
]
