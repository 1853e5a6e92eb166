"""The JSBSim truth: every vehicle, the leader too, a 6-DOF aircraft behind its own autopilot.

Each control step (the scenario's dt) the commands (a_T, a_N) are held and every aircraft's FDM and autopilot run
``substeps`` steps at about 120 Hz (dt / round(120 dt): exactly ``substeps`` per control step). The states reported
are the ground track: horizontal position, ground speed and track angle (``JsbsimFdm.track``) - what the
point-mass state means, and what a follower's navigation would give it; the attitude, altitude and airspeed stay
inside the FDM. An aircraft that leaves its flyable envelope stops the flight with a ``TruthError`` in one line.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ..errors import TruthError
from ..scenario import Scenario
from ..scenario.aircraft import AircraftFiles
from ..scenario.model import WindModel
from .autopilot import AirframeState, Autopilot, AutopilotGains
from .jsbsim_fdm import JsbsimFdm
from .wind import LEVELS, vehicle_seed

__all__ = ["JsbsimTruth", "FDM_RATE_HZ", "unflyable", "ALPHA_STALL_RAD", "STALL_SPEED_FRACTION"]

FDM_RATE_HZ = 120.0
"""JSBSim's own default rate; the FDM step is the control step divided into round(dt x this) parts."""
ALPHA_STALL_RAD = math.radians(20.0)
"""Angle of attack taken as a stall [rad]: past the lift peak of the shipped light aircraft (J3Cub 13-15 deg)."""
STALL_SPEED_FRACTION = 0.5
"""True airspeed below this fraction of the trim's is taken as a stall."""
UPSET_BANK_RAD = math.radians(90.0)
UPSET_PITCH_RAD = math.radians(60.0)


def unflyable(s: AirframeState, airspeed: float, alpha: float, trim_airspeed: float, on_ground: bool) -> str:
    """What ends the flight of an aircraft in state ``s`` (true airspeed [m/s], angle of attack [rad]), '' if
    nothing: a non-finite state (the FDM diverged), the ground, a stall, an upset."""
    values = (*s, airspeed, alpha)
    if not all(map(math.isfinite, values)):
        return "diverged (a state is not finite)"
    if s.altitude < 0.0 or on_ground:
        return f"hit the ground (altitude {s.altitude:.1f} m)"
    if alpha > ALPHA_STALL_RAD or airspeed < STALL_SPEED_FRACTION * trim_airspeed:
        return f"stalled (airspeed {airspeed:.1f} m/s, angle of attack {math.degrees(alpha):.1f} deg)"
    if abs(s.phi) > UPSET_BANK_RAD or abs(s.theta) > UPSET_PITCH_RAD:
        return f"upset (bank {math.degrees(s.phi):.0f} deg, pitch {math.degrees(s.theta):.0f} deg)"
    return ""


class JsbsimTruth:
    """True ground tracks of every vehicle (V, 4) [X, Y, V, gamma], leader first, from one FDM each."""

    def __init__(self, names: tuple[str, ...], aircraft: AircraftFiles, initial: NDArray[np.float64],
                 altitude: float, dt: float, gains: AutopilotGains | None = None, wind: WindModel | None = None,
                 seed: int = 0) -> None:
        self.names = names
        self.wind = wind
        self.dt = dt
        self.substeps = max(1, round(dt * FDM_RATE_HZ))
        self.fdm_dt = dt / self.substeps
        self.fdms: list[JsbsimFdm] = []
        self.autopilots: list[Autopilot] = []
        self.trim_airspeed: list[float] = []
        for name, (x, y, v, gamma) in zip(names, np.asarray(initial, dtype=np.float64).tolist()):
            fdm = JsbsimFdm(aircraft, self.fdm_dt, f"{name} ({aircraft.model})", air_data=wind is not None)
            trim = fdm.start(x, y, v, gamma, altitude, (0.0, 0.0) if wind is None else (wind.north, wind.east))
            if wind is not None and wind.turbulence != "none":  # after the trim: a trim in gusts would not converge
                level = LEVELS[wind.turbulence]
                fdm.set_turbulence(level.w20_mps, level.poe_row, vehicle_seed(seed, len(self.fdms)))
            self.fdms.append(fdm)
            self.autopilots.append(Autopilot(trim.surfaces, trim.theta, altitude, v, gains))
            self.trim_airspeed.append(trim.airspeed)
        self.k = 0
        self.states = self._track()
        self.aircraft = aircraft.model
        v = len(names)
        self._h_range = [[math.inf, -math.inf] for _ in range(v)]  # per vehicle: lowest, highest altitude [m]
        self._bank_max = [0.0] * v  # per vehicle: largest abs(bank) [rad]
        self._airspeed_min = [math.inf] * v  # per vehicle: lowest true airspeed after a control step [m/s]
        self._bank_limited = [0] * v  # per vehicle: control steps whose bank command sat at the autopilot's limit
        self._saturated = [[0, 0, 0, 0] for _ in range(v)]  # per vehicle: FDM steps at a limit: ail, ele, thr, rud
        self._fdm_steps = 0

    @classmethod
    def from_scenario(cls, sc: Scenario, aircraft: AircraftFiles, seed: int | None = None,
                      with_intruders: bool = False) -> JsbsimTruth:
        """The team of ``sc`` (with ``with_intruders`` its intruders after it, the same aircraft, each trimmed at its
        own initial speed); in its ``wind``, the turbulence seeded from ``seed`` (None: ``sc.seed``)."""
        rows = [sc.leader.initial] + [f.initial for f in sc.followers]
        names = sc.names
        if with_intruders and sc.intruders:
            rows += [x.initial for x in sc.intruders]
            names = sc.all_names
        gains = AutopilotGains(energy_band_m=sc.truth.energy_band) if sc.truth.energy_band > 0.0 else None
        return cls(names, aircraft, np.stack(rows), sc.truth.altitude, sc.controller.dt, gains=gains, wind=sc.wind,
                   seed=sc.seed if seed is None else seed)

    @property
    def t(self) -> float:
        return self.k * self.dt

    def _track(self) -> NDArray[np.float64]:
        return np.array([fdm.track() for fdm in self.fdms], dtype=np.float64)

    def step(self, commands: NDArray[np.float64]) -> None:
        """Fly commands (V, 2) [a_T, a_N] [m/s^2] for one control step; TruthError if an aircraft cannot go on."""
        cmd = np.asarray(commands, dtype=np.float64).tolist()
        for i, (fdm, ap) in enumerate(zip(self.fdms, self.autopilots)):
            a_t, a_n = cmd[i]
            h_lo, h_hi = self._h_range[i]
            bank = self._bank_max[i]
            ail, ele, thr, rud = self._saturated[i]
            for _ in range(self.substeps):
                ap_in = fdm.airframe()
                out = ap.step(a_t, a_n, ap_in, self.fdm_dt)
                fdm.run(out)
                h_lo, h_hi, bank = min(h_lo, ap_in.altitude), max(h_hi, ap_in.altitude), max(bank, abs(ap_in.phi))
                ail += abs(out.aileron) >= 1.0
                ele += abs(out.elevator) >= 1.0
                thr += out.throttle <= 0.0 or out.throttle >= 1.0
                rud += abs(out.rudder) >= 1.0
            self._h_range[i] = [h_lo, h_hi]
            self._bank_max[i] = bank
            self._saturated[i] = [ail, ele, thr, rud]
            self._bank_limited[i] += abs(ap.phi_cmd) >= ap.gains.phi_max
            airspeed = fdm.airspeed()
            self._airspeed_min[i] = min(self._airspeed_min[i], airspeed)
            why = unflyable(fdm.airframe(), airspeed, fdm.alpha(), self.trim_airspeed[i], fdm.on_ground())
            if why:
                msg = f"truth: {fdm.label} {why} at t = {fdm.time:.2f} s"
                raise TruthError(msg)
        self.k += 1
        self._fdm_steps += self.substeps
        self.states = self._track()

    def poses(self) -> NDArray[np.float64]:
        """(V, 10) every aircraft's 6-DOF state after the last step (``base.POSE_COLUMNS``): altitude, attitude,
        body rates and the ground velocity whose horizontal part ``states`` reports as V and gamma."""
        return np.array([fdm.pose() for fdm in self.fdms], dtype=np.float64)

    def own(self) -> NDArray[np.float64] | None:
        """In wind (V, 2) [V_a, psi] every aircraft's horizontal airspeed and air-velocity direction
        (``JsbsimFdm.own``); in still air None: the ground track of ``states``, as before wind."""
        if self.wind is None:
            return None
        return np.array([fdm.own() for fdm in self.fdms], dtype=np.float64)

    def summary(self) -> dict[str, object]:
        """Per vehicle, what the flight asked of the airframe: altitude band [m], largest bank [deg], lowest airspeed
        [m/s] (after a control step), the share of control steps whose bank command sat at the autopilot's limit,
        and the share of FDM steps each control (aileron, elevator, throttle, rudder) sat at a limit."""
        n = max(self._fdm_steps, 1)
        per = {}
        for i, name in enumerate(self.names):
            lo, hi = self._h_range[i]
            per[name] = {"altitude_min_m": lo, "altitude_max_m": hi, "bank_max_deg": math.degrees(self._bank_max[i]),
                         "airspeed_min_mps": self._airspeed_min[i],
                         "bank_limited_share": self._bank_limited[i] / max(self.k, 1),
                         "saturated_share": dict(zip(("aileron", "elevator", "throttle", "rudder"),
                                                     (c / n for c in self._saturated[i])))}
        out: dict[str, object] = {"model": "jsbsim", "aircraft": self.aircraft, "fdm_rate_hz": 1.0 / self.fdm_dt,
                                  "vehicles": per}
        if self.wind is not None:
            out["wind"] = {"north_mps": self.wind.north, "east_mps": self.wind.east,
                           "turbulence": self.wind.turbulence}
        return out
