"""The co-simulation slave packed into ``mechanism.fmu`` (pythonfmu, FMI 2.0): the electromechanical mechanism.

This file is the FMU's Python script: ``pythonfmu`` copies it into the FMU and the FMU's binary imports it in the
importing tool's Python, which must have ``swashplate`` installed (pythonfmu packs the script, not the
environment). The parameters are the config's, resolved when the FMU was built, in ``resources/parameters.json``.

Between communication points the slave holds its inputs (zero-order hold, as FMI co-simulation does without
input interpolation) and integrates the library's own model, the :class:`~swashplate.solve.OdeSystem` of
:func:`swashplate.systems.models.electromechanical.build_electromechanical`, with scipy's LSODA from the state it
reached; when an input changes the system is re-assembled with the new constant inputs and the state carried
over. The first step starts from the static equilibrium at ``initial_angle_deg`` under the inputs then applied
(as ``swashplate step`` starts at rest at ``--from-deg``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Real

#: (attribute, description): the FMU's inputs and outputs; an output is the library's signal of the same name.
INPUTS = (
    ("angle_command_deg", "swash angle command, deg"),
    ("load_moment_nm", "external moment on the swash plate, N*m (positive increases the angle)"),
    ("piezo_force_n", "piezo stack force between the nuts, N (adds to the double nut's base preload)"),
)
OUTPUTS = (
    ("swash_angle_deg", "swash angle, deg"),
    ("motor_current_a", "motor armature current, A"),
    ("drive_force_n", "axial force the nut transmits (drive force), N"),
    ("stiffness_n_per_m", "axial stiffness of the feed chain, N/m"),
)


class SwashplateMechanism(Fmi2Slave):
    """Servo motor -> coupling -> double-nut ball screw with piezo preload -> swash plate, cascade control."""

    author = "swashplate"
    description = ("Electronically controlled swash plate mechanism (servo, double-nut ball screw, piezo preload, "
                   "LuGre nut friction, cascade control), stepped with the swashplate library")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for name, _ in INPUTS:
            setattr(self, name, 0.0)
        for name, _ in OUTPUTS:
            setattr(self, name, 0.0)
        self.initial_angle_deg = 0.0
        self.relative_tolerance = 1e-8
        self.friction = True
        for name, desc in INPUTS:
            self.register_variable(Real(name, causality=Fmi2Causality.input, description=desc))
        for name, desc in OUTPUTS:  # read through _output: outputs with direct feedthrough see the inputs now set
            self.register_variable(Real(name, causality=Fmi2Causality.output, description=desc,
                                        getter=lambda name=name: self._output(name)))
        self.register_variable(Real("initial_angle_deg", causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.fixed,
                                    description="swash angle at rest at the start, deg"))
        self.register_variable(Real("relative_tolerance", causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.fixed,
                                    description="relative tolerance of the integrator between communication points"))
        self.register_variable(Boolean("friction", causality=Fmi2Causality.parameter,
                                       variability=Fmi2Variability.fixed, description="LuGre nut friction on"))
        self._params = None
        self._system = None
        self._held = None
        self._y = None

    # -------------------------------------------------------------------------------------------- helpers
    def _parameters(self):
        if self._params is None:
            from swashplate.params import parse_parameters

            path = Path(self.resources) / "parameters.json"
            data = json.loads(path.read_text(encoding="utf-8"))
            source = data.pop("source", str(path))
            self._params = parse_parameters(data, source=source)
        return self._params

    def _inputs(self) -> tuple[float, float, float]:
        return (float(self.angle_command_deg), float(self.load_moment_nm), float(self.piezo_force_n))

    def _assemble(self, held):
        from swashplate.systems.models.electromechanical import MechanismInputs, build_electromechanical
        from swashplate.systems.signals import Signal

        command_deg, moment, force = held
        inputs = MechanismInputs(Signal.constant(math.radians(command_deg)), Signal.constant(moment),
                                 Signal.constant(force))
        return build_electromechanical(self._parameters(), inputs,
                                       initial_angle_rad=math.radians(self.initial_angle_deg),
                                       friction=bool(self.friction))

    def _publish(self, t: float) -> None:
        import numpy as np

        sig = self._system.outputs(np.array([t]), self._y.reshape(-1, 1))
        for name, _ in OUTPUTS:
            setattr(self, name, float(np.asarray(sig[name]).ravel()[-1]))

    def _sync_inputs(self) -> None:
        """Re-assemble with the inputs now set if they changed (state carried over; before the first step the
        start is the rest state under the new inputs) and recompute the outputs at the current time."""
        if self._system is None:
            self.exit_initialization_mode()
        held = self._inputs()
        if held == self._held:
            return
        self._system = self._assemble(held)
        self._held = held
        if self._steps_done == 0:
            self._y = self._system.y0.copy()
        self._publish(self._t)

    def _output(self, name: str) -> float:
        if self._system is not None:
            self._sync_inputs()
        return float(getattr(self, name))

    # ------------------------------------------------------------------------------------------ FMI calls
    def exit_initialization_mode(self):
        held = self._inputs()
        self._system = self._assemble(held)
        self._held = held
        self._y = self._system.y0.copy()
        self._t = 0.0
        self._publish(0.0)

    def do_step(self, current_time: float, step_size: float) -> bool:
        from scipy.integrate import solve_ivp

        self._t = current_time
        self._sync_inputs()
        system = self._system
        t_end = current_time + step_size
        sol = solve_ivp(system.rhs, (current_time, t_end), self._y, method="LSODA",
                        rtol=float(self.relative_tolerance), atol=system.atol, jac=system.jac)
        if not sol.success:
            self.log(f"integration failed at t = {current_time:g} s: {sol.message}")
            return False
        self._y = sol.y[:, -1].copy()
        self._steps_done += 1
        self._t = t_end
        self._publish(t_end)
        return True

    _steps_done = 0
    _t = 0.0
