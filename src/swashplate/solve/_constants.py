"""All default solver tolerances and settings in one place (PathSim's ``_constants.py`` habit)."""

#: Default relative tolerance. States are given per-state absolute tolerances by each system (SI units,
#: chosen so that one atol means the same accuracy for every state: nm for positions, µrad for angles...).
DEFAULT_RTOL = 1e-6
#: Multiplier on every system's per-state absolute tolerance.
DEFAULT_ATOL_SCALE = 1.0
#: Default integrator: LSODA switches between Adams (non-stiff) and BDF (stiff) automatically; it was the
#: fastest accurate backend on the plant proxy (see ../shared/design/architecture.md, "Solvers").
DEFAULT_METHOD = "LSODA"
#: Default output sample rate of the dense output, Hz.
DEFAULT_SAMPLE_RATE_HZ = 10_000.0
#: Progress display appears only for runs that take longer than this (wall seconds).
PROGRESS_DELAY_S = 2.0
#: Rodas4 (compiled Rosenbrock backend): most accepted steps per backend call (per solver segment) before it
#: gives up with success=False. The dense output keeps ~3 n floats per step: 1e6 steps of 24 states ≈ 0.6 GB.
ROSENBROCK_MAX_STEPS = 1_000_000
#: Environment variable naming the directory for Rodas4's generated, numba-cached per-kernel entry points
#: (default ``~/.cache/swashplate/rosenbrock``).
ROSENBROCK_CACHE_ENV = "SWASHPLATE_CACHE_DIR"
#: ROS34PW2 (compiled Rosenbrock-W backend): most accepted steps between two Jacobian evaluations (it is also
#: refreshed after a rejected step or a non-finite stage; a W-method keeps its order with a held Jacobian).
ROSW_JAC_MAX_AGE = 20
