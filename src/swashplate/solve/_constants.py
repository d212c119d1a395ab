"""All default solver tolerances and settings in one place (PathSim's ``_constants.py`` habit)."""

#: Default relative tolerance. States are given per-state absolute tolerances by each system (SI units,
#: chosen so that one atol means the same accuracy for every state: nm for positions, µrad for angles...).
DEFAULT_RTOL = 1e-6
#: Multiplier on every system's per-state absolute tolerance.
DEFAULT_ATOL_SCALE = 1.0
#: Default integrator: ``auto`` resolves to :data:`AUTO_METHOD` for a system with a compiled kernel (every model of
#: the package) and to :data:`AUTO_FALLBACK` for one without (a plain Python right-hand side).
DEFAULT_METHOD = "auto"
#: The compiled Rosenbrock-W method: faster than LSODA on every model of the package (``make bench``) and within
#: 1e-4 of the tight-tolerance golden reference (tests/evals/test_golden.py). A system may name its own
#: (``OdeSystem.auto_method``): every model with the per-chamber pump takes Rodas4 with its composed Jacobian
#: (``swashplate.systems.models.pump.PUMP_AUTO_METHOD``), the mechanism alone Rodas4 at atol x 0.3 (``OdeSystem.auto_atol_scale``; ``swashplate.systems.models.electromechanical.MECHANISM_AUTO_METHOD``); the
#: valve baseline keeps this one.
AUTO_METHOD = "ROS34PW2"
#: LSODA switches between Adams (non-stiff) and BDF (stiff) automatically; kept as the cross-check.
AUTO_FALLBACK = "LSODA"
#: Default output sample rate of the dense output, Hz.
DEFAULT_SAMPLE_RATE_HZ = 10_000.0
#: Progress display appears only for runs that take longer than this (wall seconds).
PROGRESS_DELAY_S = 2.0
#: Rodas4 (compiled Rosenbrock backend): most accepted steps per backend call (per solver segment) before it
#: gives up with success=False. The dense output keeps ~3 n floats per step: 1e6 steps of 24 states ≈ 0.6 GB.
ROSENBROCK_MAX_STEPS = 1_000_000
#: ROS34PW2 (compiled Rosenbrock-W backend): most accepted steps between two Jacobian evaluations (it is also
#: refreshed after a rejected step or a non-finite stage; a W-method keeps its order with a held Jacobian).
ROSW_JAC_MAX_AGE = 20
#: ROS34PW2 integrates with every system absolute tolerance times this factor. Its error estimate is that of the
#: embedded order-2 solution, and at the systems' own atol (100 Pa on a pressure) its answer is atol-limited:
#: against the rtol 1e-10 reference (tests/data/golden_reference.json) the pump's mean flow is 7.8e-5 off even at
#: rtol 1e-8 and its flow ripple 3 % off at rtol 1e-6, where LSODA at the same atol stays within 3e-5. With atol / 100
#: every golden metric is within 1e-4 of the reference at rtol 1e-6 (pump mean flow 2e-5, the step's peak nut
#: deflection 2e-5), still at a fraction of LSODA's wall time.
ROSW_ATOL_FACTOR = 0.01
