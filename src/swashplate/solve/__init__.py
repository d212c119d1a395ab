"""One solver layer: options, a registry of stiff backends, a result object with named signals and stats."""

from .backends import BACKENDS, BackendResult
from .ode_system import OdeSystem
from .options import SolverOptions
from .result import SimulationResult, SolverStats
from .simulate import simulate

__all__ = ["BACKENDS", "BackendResult", "OdeSystem", "SimulationResult", "SolverOptions", "SolverStats", "simulate"]
