"""Mechanism + pump + piezo stack in the double nut with the stiffness-compensation loop: one composition.

    mechanism + pump (systems/models/coupled.py) + piezo stack + force loop + law + amplifier (blocks/piezo.py)

The stack's delivered force F, the root of (y - F)/k_p - g = d(F) against the Hertz loop (physics/preload_loop.py)
for the blocked force y = k1 u^3 + k2 u^2 + d_p u - h, feeds the screw's piezo force input (the preload is
F_pre,0 + F), so the piezo sets the double nut's stiffness. With ``compensation=False`` the
voltage command is zero: the same plant, without the law.
"""

from __future__ import annotations

from ..block import aliases
from ..blocks.piezo import PIEZO_CONNECTIONS, piezo_blocks
from ..compose import to_ode_system
from ..ode_system import OdeSystem
from .coupled import coupled_signals, coupled_system
from .electromechanical import MechanismInputs, divergence_check, input_breakpoints
from .pump import PUMP_AUTO_METHOD, PumpModel

__all__ = ["build_compensated", "PIEZO_SIGNALS"]

#: The piezo's signals under their user-facing names: name -> (block output, scale).
PIEZO_SIGNALS = aliases(
    piezo_voltage_v="piezo.voltage", piezo_stack_force_n="piezo.stack_force", piezo_force_reference_n="law.force_ref",
    piezo_current_a="amplifier.current", load_estimate_n="law.load_estimate")


def build_compensated(
    params,
    inputs: MechanismInputs,
    pump: PumpModel,
    *,
    compensation: bool = True,
    initial_angle_rad: float = 0.0,
    friction: bool = True,
    t0: float = 0.0,
    model_scale=None,
) -> OdeSystem:
    """Mechanism + pump + piezo. The piezo starts de-energised (u = h = 0); the mechanism at rest under the pump.
    ``inputs.piezo_force_n`` is not used: the stack gives the piezo force."""
    name = "electromechanical+pump+piezo" + ("" if compensation else " (no compensation)")
    system = coupled_system(params, inputs, pump, initial_angle_rad=initial_angle_rad, friction=friction, t0=t0,
                            piezo=False, extra_blocks=piezo_blocks(params, compensation, model_scale),
                            extra_connections=PIEZO_CONNECTIONS, name=name)
    return to_ode_system(
        system,
        name=name,
        aliases={**coupled_signals(system, pump), **PIEZO_SIGNALS},
        breakpoints=input_breakpoints(inputs.command_rad, inputs.load_moment_nm, inputs.piezo_force_n),
        check=divergence_check(params, system),
        auto_method=PUMP_AUTO_METHOD,  # Rodas4, with the composed Jacobian (OdeSystem.composed_jacobian)
        metadata={"friction": friction, "pump": pump.metadata, "compensation": compensation},
    )
