"""Blanking one follower's measurement of other vehicles for a time window, in-process and on the wire.

``BlankingSensors`` wraps the core ``SensorEmulator`` (same random numbers, then the blanked rows set to
"not measured"), for the in-process reference; ``blank_polar_msg`` does the same to a polar message,
for the relay node (``faults.relay``) between the sensor emulator and a follower.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from sensor_msgs.msg import JointState

from nmpc_formation.core.follower import Measurement
from nmpc_formation.core.world import SensorEmulator

__all__ = ["Blank", "BlankingSensors", "blank_polar_msg", "parse_blank"]


@dataclass(frozen=True)
class Blank:
    """``follower`` does not measure ``vehicle`` at steps from_k <= k < to_k."""

    follower: str
    vehicle: str
    from_k: int
    to_k: int

    def active(self, k: int) -> bool:
        return self.from_k <= k < self.to_k


def parse_blank(text: str, dt: float) -> Blank:
    """'F1:leader:10:13' -> F1 does not see the leader from t = 10 s to 13 s (steps of dt)."""
    parts = text.split(":")
    if len(parts) != 4:
        msg = f"blank {text!r}: must be FOLLOWER:VEHICLE:FROM_S:TO_S"
        raise ValueError(msg)
    f, v, a, b = parts
    t0, t1 = float(a), float(b)
    if not (math.isfinite(t0) and math.isfinite(t1) and 0 <= t0 < t1):
        msg = f"blank {text!r}: need 0 <= FROM_S < TO_S"
        raise ValueError(msg)
    return Blank(f, v, int(round(t0 / dt)), int(round(t1 / dt)))


class BlankingSensors(SensorEmulator):
    """The scenario's sensors, then the blanked measurements removed (rows NaN, not valid)."""

    blanks: tuple[Blank, ...] = ()
    names: tuple[str, ...] = ()
    dt: float = 0.1

    def measure_all(self, t: float, states: np.ndarray, own: np.ndarray | None = None) -> list[Measurement]:
        out = super().measure_all(t, states, own)
        k = int(round(t / self.dt))
        followers = self.names[1:]
        for b in self.blanks:
            if b.active(k):
                i = followers.index(b.follower)
                others = [n for n in self.names if n != b.follower]
                j = others.index(b.vehicle)
                out[i].polar[j] = np.nan
                out[i].valid[j] = False
        return out


def blank_polar_msg(msg: JointState, vehicles: list[str]) -> JointState:
    """The polar message with the range and LOS (and rates) of ``vehicles`` set to NaN: not measured."""
    pos = list(msg.position)
    vel = list(msg.velocity)
    for i, name in enumerate(msg.name):
        if name.split("/")[0] in vehicles:
            pos[i] = math.nan
            if vel:
                vel[i] = math.nan
    msg.position = pos
    msg.velocity = vel
    return msg
