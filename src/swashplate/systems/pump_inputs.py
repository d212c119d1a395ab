"""What drives the pump: the swash angle as a function of time (:class:`SwashInput`) and the shaft speed.

The swash angle is the input of the pump alone (the mechanism's plate drives it in a coupled model); the shaft
speed is ``circuit.shaft_speed_rad_s`` or a recorded ``(time_s, speed_rpm)`` table (read by
:func:`swashplate.params.tables.read_speed_table`). Both become source blocks
(:mod:`swashplate.systems.blocks.swash_source`).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import ConfigError

__all__ = ["SwashInput", "SWASH_KINDS"]

#: The kinds of swash input, in the order the source block's kernel numbers them.
SWASH_KINDS = ("constant", "ramp", "sine", "table")


@dataclass(frozen=True)
class SwashInput:
    """Swash angle as a function of time: ``constant``, ``ramp`` (cosine blend, continuous rate), ``sine`` or
    ``table`` (linear interpolation of ``(time_s, angle_rad)``; the rate is piecewise constant)."""

    kind: str = "constant"
    angle_rad: float = 0.0
    end_angle_rad: float = 0.0
    start_s: float = 0.0
    end_s: float = 0.0
    amplitude_rad: float = 0.0
    frequency_hz: float = 0.0
    table_time_s: tuple[float, ...] = ()
    table_angle_rad: tuple[float, ...] = ()

    @staticmethod
    def constant(angle_rad: float) -> SwashInput:
        return SwashInput("constant", angle_rad=angle_rad)

    @staticmethod
    def ramp(from_rad: float, to_rad: float, start_s: float, end_s: float) -> SwashInput:
        if not end_s > start_s:
            raise ConfigError(f"swash ramp end_s = {end_s}: must be after start_s = {start_s}")
        return SwashInput("ramp", angle_rad=from_rad, end_angle_rad=to_rad, start_s=start_s, end_s=end_s)

    @staticmethod
    def sine(mean_rad: float, amplitude_rad: float, frequency_hz: float) -> SwashInput:
        return SwashInput("sine", angle_rad=mean_rad, amplitude_rad=amplitude_rad, frequency_hz=frequency_hz)

    @staticmethod
    def table(time_s, angle_rad) -> SwashInput:
        t = tuple(float(v) for v in time_s)
        g = tuple(float(v) for v in angle_rad)
        if len(t) < 2 or len(t) != len(g) or any(b <= a for a, b in zip(t[:-1], t[1:], strict=True)):
            raise ConfigError("swash table: need >= 2 rows of strictly increasing time_s with one angle each")
        return SwashInput("table", table_time_s=t, table_angle_rad=g)

    def max_abs_angle(self) -> float:
        if self.kind == "constant":
            return abs(self.angle_rad)
        if self.kind == "ramp":
            return max(abs(self.angle_rad), abs(self.end_angle_rad))
        if self.kind == "sine":
            return abs(self.angle_rad) + abs(self.amplitude_rad)
        return max(abs(g) for g in self.table_angle_rad)

    def breakpoints(self) -> tuple[float, ...]:
        if self.kind == "ramp":
            return (self.start_s, self.end_s)
        if self.kind == "table":
            return self.table_time_s
        return ()
