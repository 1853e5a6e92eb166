"""One aircraft in one ``jsbsim.FGFDMExec``: load, initial conditions, trim, run, properties; nothing else talks
to the FDM.

Every JSBSim property used is named once below with its unit; JSBSim's feet, knots and degrees are converted to SI
here and nowhere else. Frames: the scenario's X is east, Y north, gamma (the track angle) counter-clockwise from
east; JSBSim's heading psi is clockwise from north, so psi = pi/2 - gamma in a level flight without wind.
Positions come from the FDM's geodetic latitude and longitude about an origin at (0 deg, 0 deg) on the WGS84
ellipsoid (X = a lon, Y = a (1 - e^2) lat: the meridian and equator arc lengths there; within 1 cm of the
ellipsoid's local distances over 10 km), altitudes above a flat ground at sea level.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import jsbsim

from ..errors import TruthError
from ..scenario.aircraft import AircraftFiles
from .autopilot import AirframeState, Surfaces

__all__ = ["Prop", "P", "JsbsimFdm", "Trim", "FT", "WGS84_A", "WGS84_M0"]

FT = 0.3048
"""Metres per foot."""
WGS84_A = 6378137.0
"""WGS84 semi-major axis [m]: metres per radian of longitude on the equator."""
WGS84_M0 = WGS84_A * (1.0 - 6.69437999014e-3)
"""WGS84 meridian radius of curvature on the equator [m]: metres per radian of latitude there."""


class Prop(NamedTuple):
    """A JSBSim property, its unit as JSBSim has it, and the factor to SI (value x si = SI value)."""

    name: str
    unit: str
    si: float = 1.0


class P:
    """The properties this wrapper reads and writes, each named once."""

    # initial conditions (written before run_ic)
    IC_LAT = Prop("ic/lat-geod-rad", "rad")
    IC_LON = Prop("ic/long-gc-rad", "rad")
    IC_H_AGL = Prop("ic/h-agl-ft", "ft", FT)
    IC_TERRAIN = Prop("ic/terrain-elevation-ft", "ft", FT)
    IC_VT = Prop("ic/vt-fps", "ft/s", FT)
    IC_PSI = Prop("ic/psi-true-rad", "rad, clockwise from north")
    IC_FLIGHT_PATH = Prop("ic/gamma-rad", "rad, climb angle")
    IC_PHI = Prop("ic/phi-rad", "rad")
    # engines
    SET_RUNNING = Prop("propulsion/set-running", "engine index, -1: all")
    MIXTURE = Prop("fcs/mixture-cmd-norm", "0..1")
    # controls (normalized); the trims are folded into the commands after the trim
    AILERON = Prop("fcs/aileron-cmd-norm", "-1..1, + rolls right")
    ELEVATOR = Prop("fcs/elevator-cmd-norm", "-1..1, + pitches down")
    RUDDER = Prop("fcs/rudder-cmd-norm", "-1..1, + yaws left")
    THROTTLE = Prop("fcs/throttle-cmd-norm", "0..1 (engine 0; [i] for engine i)")
    PITCH_TRIM = Prop("fcs/pitch-trim-cmd-norm", "-1..1")
    ROLL_TRIM = Prop("fcs/roll-trim-cmd-norm", "-1..1")
    YAW_TRIM = Prop("fcs/yaw-trim-cmd-norm", "-1..1")
    # state
    LAT = Prop("position/lat-geod-rad", "rad")
    LON = Prop("position/long-gc-rad", "rad")
    H_AGL = Prop("position/h-agl-ft", "ft", FT)
    V_NORTH = Prop("velocities/v-north-fps", "ft/s", FT)
    V_EAST = Prop("velocities/v-east-fps", "ft/s", FT)
    V_DOWN = Prop("velocities/v-down-fps", "ft/s", FT)
    VT = Prop("velocities/vt-fps", "ft/s (true airspeed)", FT)
    PHI = Prop("attitude/phi-rad", "rad")
    THETA = Prop("attitude/theta-rad", "rad")
    PSI = Prop("attitude/psi-rad", "rad, true heading, clockwise from north")
    P_RATE = Prop("velocities/p-rad_sec", "rad/s")
    Q_RATE = Prop("velocities/q-rad_sec", "rad/s")
    R_RATE = Prop("velocities/r-rad_sec", "rad/s")
    ALPHA = Prop("aero/alpha-rad", "rad")
    BETA = Prop("aero/beta-rad", "rad")
    WOW = Prop("gear/wow", "1: a gear unit carries weight (on the ground)")
    # wind and turbulence (FGWinds; the air's velocity over the ground, NED)
    IC_WIND_MAG = Prop("ic/vw-mag-fps", "ft/s (keeps the ground velocity, sets the airspeed)", FT)
    IC_WIND_DIR = Prop("ic/vw-dir-deg", "deg, where the air goes, clockwise from north", math.pi / 180.0)
    IC_V_NORTH = Prop("ic/vn-fps", "ft/s over the ground (keeps the wind)", FT)
    IC_V_EAST = Prop("ic/ve-fps", "ft/s over the ground (keeps the wind)", FT)
    WIND_NORTH = Prop("atmosphere/wind-north-fps", "ft/s (steady)", FT)
    WIND_EAST = Prop("atmosphere/wind-east-fps", "ft/s (steady)", FT)
    TOTAL_WIND_NORTH = Prop("atmosphere/total-wind-north-fps", "ft/s (steady + turbulence)", FT)
    TOTAL_WIND_EAST = Prop("atmosphere/total-wind-east-fps", "ft/s (steady + turbulence)", FT)
    TURB_TYPE = Prop("atmosphere/turb-type", "0 none, 3 MIL-F-8785C / MIL-HDBK-1797 Dryden (ttMilspec), 4 Tustin")
    TURB_W20 = Prop("atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps", "ft/s (below 1000 ft)", FT)
    TURB_SEVERITY = Prop("atmosphere/turbulence/milspec/severity", "exceedance row 0..7 (above 2000 ft)")
    TURB_SEED = Prop("atmosphere/randomseed", "int: the turbulence's own generator, seeded")


class Trim(NamedTuple):
    """A trimmed level flight: the surfaces (trims folded in), the pitch [rad] and the true airspeed [m/s]."""

    surfaces: Surfaces
    theta: float
    airspeed: float


class _Logger(jsbsim.FGLogger):
    """Keeps JSBSim's messages (its banner, warnings) off the terminal; the last ones go into TruthError."""

    def __init__(self) -> None:
        super().__init__()
        self.lines: list[str] = []

    def set_level(self, level: jsbsim.LogLevel) -> None:
        pass

    def file_location(self, filename: str, line: int) -> None:
        pass

    def message(self, message: str) -> None:
        self.lines = (self.lines + [message])[-50:]

    def format(self, format: jsbsim.LogFormat) -> None:  # noqa: A002 - JSBSim's name
        pass

    def flush(self) -> None:
        pass


_LOGGER = _Logger()


class JsbsimFdm:
    """An FGFDMExec of one aircraft at ``rate_hz``; ``run(surfaces)`` advances it one FDM step.

    ``label`` (e.g. "F1 (J3Cub)") starts every error message. ``air_data`` (in wind): the autopilot's speed is the
    speed over the steady air mass (``own``), else the ground speed (still air: the same, every result as before).
    """

    def __init__(self, aircraft: AircraftFiles, dt: float, label: str, air_data: bool = False) -> None:
        jsbsim.set_logger(_LOGGER)  # per thread: the FDMs made in this thread are quiet
        _LOGGER.lines.clear()  # a load error quotes this FDM's messages, not an earlier one's
        self.label = label
        self.dt = dt
        self.air_data = air_data
        self.fdm = jsbsim.FGFDMExec(str(aircraft.aircraft_path.parent))
        self.fdm.set_debug_level(0)
        try:
            ok = self.fdm.load_model_with_paths(aircraft.model, str(aircraft.aircraft_path),
                                                str(aircraft.engine_path), str(aircraft.systems_path))
        except jsbsim.BaseError as exc:
            ok, why = False, " ".join(str(exc).split())  # one line: JSBSim's messages span several
        else:
            why = " ".join(" ".join(_LOGGER.lines[-3:]).split())
        if not ok:
            where = aircraft.aircraft_path / aircraft.model
            msg = f"truth: {label}: JSBSim cannot load {where}: {why or 'no reason given'}"
            raise TruthError(msg)
        self.fdm.set_dt(dt)
        self.engines = self.fdm.get_propulsion().get_num_engines()
        pm = self.fdm.get_property_manager()
        nodes = {}
        for prop in (P.AILERON, P.ELEVATOR, P.RUDDER, P.LAT, P.LON, P.H_AGL, P.V_NORTH, P.V_EAST, P.V_DOWN, P.VT,
                     P.PHI, P.THETA, P.PSI, P.P_RATE, P.Q_RATE, P.R_RATE, P.ALPHA, P.BETA, P.WOW,
                     P.TOTAL_WIND_NORTH, P.TOTAL_WIND_EAST, P.WIND_NORTH, P.WIND_EAST):
            node = pm.get_node(prop.name)
            if node is None:
                msg = f"truth: {label}: the model has no property {prop.name}"
                raise TruthError(msg)
            nodes[prop.name] = node
        self._nodes = nodes
        # the autopilot's inputs read at 120 Hz through bound getters, in one call (``airframe``): the same float
        # products as ``_get``, without a dictionary and a method lookup each (issue 26: a third of the truth's time)
        self._air = tuple((nodes[p.name].get_double_value, p.si) for p in (
            P.PHI, P.THETA, P.P_RATE, P.Q_RATE, P.R_RATE, P.BETA, P.V_NORTH, P.V_EAST, P.H_AGL, P.V_DOWN))
        self._controls = (nodes[P.AILERON.name].set_double_value, nodes[P.ELEVATOR.name].set_double_value,
                          nodes[P.RUDDER.name].set_double_value)
        self._throttles = []
        for i in range(max(self.engines, 1)):
            throttle = pm.get_node(f"{P.THROTTLE.name}[{i}]", True)
            if throttle is None:
                msg = f"truth: {label}: the model has no property {P.THROTTLE.name}[{i}]"
                raise TruthError(msg)
            self._throttles.append(throttle)

    def _get(self, prop: Prop) -> float:
        return float(self._nodes[prop.name].get_double_value()) * prop.si

    def _set(self, prop: Prop, value_si: float) -> None:
        self.fdm.set_property_value(prop.name, value_si / prop.si)

    def start(self, x: float, y: float, speed: float, track: float, altitude: float,
              wind: tuple[float, float] = (0.0, 0.0)) -> Trim:
        """Place the aircraft at X, Y [m] (east, north), ``altitude`` [m] above the ground, flying level at
        ``speed`` [m/s] on ``track`` [rad, counter-clockwise from east]; trim it there (JSBSim's full trim:
        throttle, elevator, ailerons, rudder, pitch). Returns the trim, whose surfaces the controls now hold.
        In a steady ``wind`` (north, east) [m/s], ``speed`` and ``track`` are the airspeed and heading (the
        velocity over the ground is set to the air's plus the wind: no sideslip at the start)."""
        for prop, value in ((P.IC_TERRAIN, 0.0), (P.IC_LAT, y / WGS84_M0), (P.IC_LON, x / WGS84_A),
                            (P.IC_H_AGL, altitude), (P.IC_VT, speed), (P.IC_PSI, math.pi / 2.0 - track),
                            (P.IC_FLIGHT_PATH, 0.0), (P.IC_PHI, 0.0)):
            self._set(prop, value)
        if wind != (0.0, 0.0):  # the wind keeps the ground velocity; the ground velocity then keeps the wind
            self._set(P.IC_WIND_MAG, math.hypot(*wind))
            self._set(P.IC_WIND_DIR, math.atan2(wind[1], wind[0]))
            self._set(P.IC_V_NORTH, speed * math.sin(track) + wind[0])
            self._set(P.IC_V_EAST, speed * math.cos(track) + wind[1])
        self.fdm.set_property_value(P.SET_RUNNING.name, -1)
        self.fdm.set_property_value(P.MIXTURE.name, 1.0)
        if not self.fdm.run_ic():
            msg = f"truth: {self.label}: JSBSim refused the initial conditions (run_ic)"
            raise TruthError(msg)
        try:
            self.fdm.do_trim(1)  # tFull
        except jsbsim.TrimFailureError:
            msg = (f"truth: {self.label}: does not trim in level flight at {speed:.1f} m/s and {altitude:.0f} m "
                   "(outside its envelope? set the scenario's initial speeds or truth.altitude_m)")
            raise TruthError(msg) from None
        fcs = self.fdm.get_property_value
        surfaces = Surfaces(aileron=fcs(P.AILERON.name) + fcs(P.ROLL_TRIM.name),
                            elevator=fcs(P.ELEVATOR.name) + fcs(P.PITCH_TRIM.name),
                            throttle=fcs(P.THROTTLE.name),
                            rudder=fcs(P.RUDDER.name) + fcs(P.YAW_TRIM.name))
        for trim in (P.PITCH_TRIM, P.ROLL_TRIM, P.YAW_TRIM):
            self.fdm.set_property_value(trim.name, 0.0)
        self.command(surfaces)
        return Trim(surfaces, self._get(P.THETA), self._get(P.VT))

    def set_turbulence(self, w20_mps: float, severity: int, seed: int) -> None:
        """MIL-F-8785C turbulence from now on (after the trim): JSBSim's ttMilspec Dryden model with the wind at
        20 ft ``w20_mps`` [m/s] and exceedance row ``severity``, its generator seeded with ``seed`` (an int)."""
        self.fdm.set_property_value(P.TURB_SEED.name, float(seed))
        self.fdm.set_property_value(P.TURB_TYPE.name, 3.0)
        self._set(P.TURB_W20, w20_mps)
        self.fdm.set_property_value(P.TURB_SEVERITY.name, float(severity))

    def air_velocity(self) -> tuple[float, float]:
        """The horizontal velocity relative to the air, north, east [m/s]: over the ground minus the total wind."""
        return (self._get(P.V_NORTH) - self._get(P.TOTAL_WIND_NORTH),
                self._get(P.V_EAST) - self._get(P.TOTAL_WIND_EAST))

    def own(self) -> tuple[float, float]:
        """[V (m/s), gamma (rad, counter-clockwise from east)]: the horizontal velocity over the steady air mass, the
        ground velocity (GNSS) minus the steady wind (an autopilot's slow wind estimate, taken as converged): in a
        steady wind the airspeed and the air velocity's direction; the gusts' effect on the track stays in it."""
        vn = self._get(P.V_NORTH) - self._get(P.WIND_NORTH)
        ve = self._get(P.V_EAST) - self._get(P.WIND_EAST)
        return math.hypot(vn, ve), math.atan2(vn, ve)

    def command(self, s: Surfaces) -> None:
        """Write the four controls (normalized; the throttle to every engine)."""
        ail, ele, rud = self._controls
        ail(s.aileron)
        ele(s.elevator)
        rud(s.rudder)
        for node in self._throttles:
            node.set_double_value(s.throttle)

    def run(self, s: Surfaces) -> None:
        """Hold the controls ``s`` and advance the FDM one step of ``dt``."""
        self.command(s)
        if not self.fdm.run():
            msg = f"truth: {self.label}: JSBSim stopped at t = {self.time:.2f} s"
            raise TruthError(msg)

    @property
    def time(self) -> float:
        """FDM time [s]."""
        return float(self.fdm.get_sim_time())

    def airframe(self) -> AirframeState:
        """What the autopilot measures, SI."""
        (phi, s0), (theta, s1), (p, s2), (q, s3), (r, s4), (beta, s5), (vn, s6), (ve, s7), (h, s8), (vd, s9) = self._air
        v_n, v_e = float(vn()) * s6, float(ve()) * s7
        if self.air_data:  # the velocity over the steady air mass: what the NMPC measures and commands
            v_n, v_e = v_n - self._get(P.WIND_NORTH), v_e - self._get(P.WIND_EAST)
        return AirframeState(float(phi()) * s0, float(theta()) * s1, float(p()) * s2, float(q()) * s3,
                             float(r()) * s4, float(beta()) * s5, math.hypot(v_n, v_e), float(h()) * s8,
                             -(float(vd()) * s9))

    def track(self) -> tuple[float, float, float, float]:
        """The ground track [X (m, east), Y (m, north), V (m/s, ground speed), gamma (rad, track angle)]."""
        vn, ve = self._get(P.V_NORTH), self._get(P.V_EAST)
        return (self._get(P.LON) * WGS84_A, self._get(P.LAT) * WGS84_M0, math.hypot(vn, ve), math.atan2(vn, ve))

    def pose(self) -> tuple[float, ...]:
        """The 6-DOF state in REP 103's frames (``base.POSE_COLUMNS``): altitude [m], roll, pitch, yaw [rad] (yaw
        counter-clockwise from east, pitch > 0 nose down), body rates x forward, y left, z up [rad/s], velocity
        east, north, up [m/s]. JSBSim's body frame is x forward, y right, z down: y and z change sign."""
        return (self._get(P.H_AGL), self._get(P.PHI), -self._get(P.THETA), math.pi / 2.0 - self._get(P.PSI),
                self._get(P.P_RATE), -self._get(P.Q_RATE), -self._get(P.R_RATE),
                self._get(P.V_EAST), self._get(P.V_NORTH), -self._get(P.V_DOWN))

    def airspeed(self) -> float:
        """True airspeed [m/s]."""
        return self._get(P.VT)

    def alpha(self) -> float:
        """Angle of attack [rad]."""
        return self._get(P.ALPHA)

    def on_ground(self) -> bool:
        """Whether a gear unit (or contact point) touches the ground."""
        return self._get(P.WOW) > 0.5
