"""swashplate: simulate, identify and control an electronically controlled swash plate mechanism.

Data flows one way: params -> physics -> systems -> solve -> analysis -> experiments -> report / CLI.
"""

from .errors import ConfigError, DataError, SolverError, SwashplateError

__version__ = "0.1.0"

__all__ = ["ConfigError", "DataError", "SolverError", "SwashplateError", "__version__"]
