"""Mechanism + pump + piezo stack in the double nut with the stiffness-compensation loop: one composition.

    mechanism + pump (systems/models/coupled.py) + piezo stack + force loop + law + amplifier (:func:`piezo_blocks`)

The stack's delivered force F, the root of (y - F)/k_p - g = d(F) against the Hertz loop (physics/preload_loop.py)
for the blocked force y = k1 u^3 + k2 u^2 + d_p u - h, feeds the screw's piezo force input (the preload is
F_pre,0 + F), so the piezo sets the double nut's stiffness. With ``compensation=False`` the
voltage command is zero: the same plant, without the law.
"""

from __future__ import annotations

import numpy as np

from ..block import Block, aliases
from ..blocks.compensation_law import COMPENSATION_LAW, LAW_LAYOUT
from ..blocks.force_loop import FORCE_LOOP, LOOP_LAYOUT
from ..blocks.piezo_amplifier import AMP_LAYOUT, PIEZO_AMPLIFIER
from ..blocks.piezo_stack import BOUC_WEN_PARAMS, PIEZO_STACK, STACK_LAYOUT
from ..compose import to_ode_system
from ..ode_system import OdeSystem
from .coupled import coupled_signals, coupled_system
from .electromechanical import MechanismInputs, divergence_check, input_breakpoints
from .pump import PUMP_AUTO_METHOD, PumpModel

__all__ = ["build_compensated", "piezo_blocks", "PIEZO_CONNECTIONS", "PIEZO_SIGNALS"]

#: The four blocks (named piezo, force_loop, law, amplifier) wired to each other and to the mechanism.
PIEZO_CONNECTIONS = (
    "piezo.delivered_force -> screw.piezo_force",
    "amplifier.rate -> piezo.rate",
    "force_loop.voltage_cmd -> amplifier.voltage_cmd",
    "piezo.voltage -> amplifier.voltage",
    "law.force_ref -> force_loop.force_ref",
    "piezo.stack_force -> force_loop.stack_force",
    "piezo.voltage -> force_loop.voltage",
    "screw.drive_force -> law.drive_force",
    "command.value -> law.angle_cmd",
    "plate.angle -> law.angle",
)


def piezo_blocks(params, compensation: bool, model_scale=None) -> list[Block]:
    """Stack, force loop, law and amplifier from ``params`` (the stack starts de-energised: u = h = 0).
    ``model_scale`` multiplies the feedforward model's six Bouc-Wen values (plant mismatch studies); None:
    model = plant. ``compensation=False``: the same plant, the voltage command zero."""
    on = 1.0 if compensation else 0.0
    pz = params.piezo
    theta = np.array([pz.k1_n_per_v3, pz.k2_n_per_v2, pz.dp_n_per_v, pz.alpha_n_per_v, pz.beta_per_v,
                      pz.lambda_per_v])
    model = theta * (1.0 if model_scale is None else np.asarray(model_scale, float))
    loop = LOOP_LAYOUT.pack(params, enabled=on, **{f"model_{n}": v for (n, _, _), v in zip(BOUC_WEN_PARAMS, model, strict=True)})
    return [
        Block("piezo", PIEZO_STACK, STACK_LAYOUT.pack(params)),
        Block("force_loop", FORCE_LOOP, loop),
        Block("law", COMPENSATION_LAW, LAW_LAYOUT.pack(params, enabled=on)),
        Block("amplifier", PIEZO_AMPLIFIER, AMP_LAYOUT.pack(params)),
    ]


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
