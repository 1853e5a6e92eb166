"""The inner loop between the NMPC and an airframe: (a_T, a_N) -> aileron, elevator, throttle, rudder.

Successive loop closure as in Beard & McLain, *Small Unmanned Aircraft* (2012), ch. 6 (roll attitude, sideslip,
pitch attitude, altitude with commanded pitch, airspeed with throttle):

- lateral: a coordinated level turn of normal acceleration a_N needs the bank phi = atan(a_N / g) (a_N > 0
  turns counter-clockwise seen from above, which is a left turn, phi < 0 in the aircraft's right-wing-down
  convention); a PI-D roll loop on it drives the ailerons (the integral finds the aileron a steady turn needs
  off the trim); the rudder drives the sideslip to zero with a PI loop and damps the yaw rate off the
  coordinated turn's: the turn is coordinated;
- longitudinal: altitude hold by a PI on the altitude (with the climb rate as damping) that commands the pitch,
  a PI-D pitch loop on the elevator with the turn's pitch rate and a 1/cos(phi) elevator term as feed-forward
  (a level turn at bank phi needs the load factor n = 1/cos(phi));
- speed: a reference V_ref integrated from the commanded a_T, followed by a PI on the throttle with a_T as
  feed-forward; an underspeed protection (as TECS's): with the throttle full and the speed below
  ``speed_protect_mps`` the pitch command comes down in proportion, the altitude yielding to the speed (in
  turbulence the altitude loop otherwise pitched a J3Cub up into a stall, docs/wind.md);
- energy trade (TECS's split, optional: ``energy_band_m`` > 0): the part of a commanded a_T the throttle alone
  cannot give (beyond ``a_t_throttle_min`` / ``a_t_throttle_max``) comes from height: the held altitude moves at
  h_dot = -(a_T - a_T,throttle) V / g, within +-``energy_band_m`` of the trim's altitude and ``climb_rate_max_mps``,
  with the flight-path angle h_dot / V as the pitch's feed-forward; the throttle is asked for the total energy
  rate, a_T + g h_dot / V. When the command is inside the throttle's range the height borrowed is paid back
  (time constant ``energy_return_s``) with what the throttle has left. A dive gains speed, a zoom climb sheds it:
  a join at +-1.5 m/s^2 instead of the J3Cub's +0.7 / -0.5 (docs/jsbsim.md, "Trading height for speed").

Every integrator has conditional anti-windup (it stops while its output is saturated in the direction the error
pushes), every output is clipped to the FDM's normalized range, and V_ref stays within ``speed_lead_mps`` of
the speed flown, so that a reference the airframe cannot follow does not run away.

The autopilot is plain arithmetic on an ``AirframeState`` (SI, from the FDM wrapper): it knows no JSBSim.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

__all__ = ["AirframeState", "Surfaces", "AutopilotGains", "Autopilot", "bank_for"]

G = 9.81
"""Gravity [m/s^2] (the scenario's)."""


class AirframeState(NamedTuple):
    """What the autopilot measures, SI, at the FDM rate."""

    phi: float
    """Bank [rad], right wing down positive."""
    theta: float
    """Pitch [rad], nose up positive."""
    p: float
    """Body roll rate [rad/s]."""
    q: float
    """Body pitch rate [rad/s]."""
    r: float
    """Body yaw rate [rad/s]."""
    beta: float
    """Sideslip [rad]."""
    speed: float
    """Ground speed, horizontal [m/s] (the V of the NMPC's model); in wind the speed over the steady air mass, the
    ground velocity minus the steady wind: the airspeed less the gust (docs/wind.md)."""
    altitude: float
    """Altitude above the ground [m]."""
    climb_rate: float
    """Rate of climb [m/s]."""


class Surfaces(NamedTuple):
    """Normalized commands: aileron, elevator, rudder in [-1, 1], throttle in [0, 1] (JSBSim's signs: positive
    aileron rolls right, positive elevator pitches down, positive rudder yaws left)."""

    aileron: float
    elevator: float
    throttle: float
    rudder: float


@dataclass(frozen=True)
class AutopilotGains:
    """Gains and limits of the inner loop; defaults tuned on the J3Cub at 30 m/s (docs/jsbsim.md)."""

    phi_max: float = math.radians(50.0)
    """Largest bank commanded [rad]: n = 1/cos(50 deg) = 1.56, a_N up to g tan(50 deg) = 11.7 m/s^2."""
    kp_phi: float = 6.0
    """Roll: aileron per rad of bank error."""
    ki_phi: float = 2.0
    """Roll: aileron per rad s of integrated bank error (the aileron a steady turn needs off the trim's)."""
    kd_phi: float = 0.8
    """Roll: aileron per rad/s of roll rate (damping)."""
    kp_beta: float = 2.0
    """Sideslip: rudder per rad of sideslip."""
    ki_beta: float = 1.0
    """Sideslip: rudder per rad s of integrated sideslip."""
    kr_yaw: float = 0.3
    """Yaw damper: rudder per rad/s of yaw rate off the turn's."""
    kp_h: float = 0.02
    """Altitude: pitch [rad] per m of altitude error."""
    ki_h: float = 0.002
    """Altitude: pitch [rad] per m s of integrated altitude error."""
    kd_h: float = 0.04
    """Altitude: pitch [rad] per m/s of climb rate (damping)."""
    theta_max: float = math.radians(15.0)
    """Largest pitch change from trim the altitude loop commands [rad]."""
    kp_theta: float = 3.0
    """Pitch: elevator per rad of pitch error."""
    ki_theta: float = 1.0
    """Pitch: elevator per rad s of integrated pitch error."""
    kd_theta: float = 0.6
    """Pitch: elevator per rad/s of pitch rate off the turn's (damping)."""
    k_turn: float = 0.3
    """Elevator per unit of load factor above 1 (the 1/cos(phi) term)."""
    kp_v: float = 0.15
    """Speed: throttle per m/s of speed error."""
    ki_v: float = 0.05
    """Speed: throttle per m of integrated speed error."""
    k_at: float = 0.4
    """Speed: throttle per m/s^2 of commanded a_T (feed-forward)."""
    speed_lead_mps: float = 3.0
    """V_ref stays within this of the speed flown [m/s] (anti-windup of the reference)."""
    speed_min_mps: float = 20.0
    """V_ref floor [m/s] (above the stall)."""
    speed_max_mps: float = 45.0
    """V_ref ceiling [m/s]."""
    speed_protect_mps: float = 22.0
    """Underspeed protection: below this speed [m/s] with the throttle full, the altitude yields to the speed."""
    k_protect: float = 0.05
    """Underspeed protection: pitch command taken off [rad] per m/s below ``speed_protect_mps``."""
    energy_band_m: float = 0.0
    """Energy trade: the height [m] above or below the trim's altitude the speed may borrow; 0: off, the altitude
    held (every result before the trade)."""
    a_t_throttle_min: float = -0.5
    """Energy trade: the a_T [m/s^2] idle gives in level flight (the J3Cub at 30 m/s: -0.53)."""
    a_t_throttle_max: float = 0.7
    """Energy trade: the a_T [m/s^2] full throttle gives in level flight (the J3Cub at 30 m/s: +0.74)."""
    climb_rate_max_mps: float = 4.0
    """Energy trade: the largest climb or sink rate [m/s] it asks."""
    energy_return_s: float = 10.0
    """Energy trade: the time constant [s] of the return to the trim's altitude, with the throttle's margin."""


def bank_for(a_n: float, phi_max: float) -> float:
    """Bank [rad] of a coordinated level turn of normal acceleration ``a_n`` [m/s^2] (> 0: counter-clockwise, a
    left turn, so a negative bank), clipped to +-``phi_max``."""
    return max(-phi_max, min(phi_max, -math.atan(a_n / G)))


def _clip(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else hi if x > hi else x


def _integrate(acc: float, err: float, dt: float, raw: float, lo: float, hi: float, sign: float = 1.0) -> float:
    """acc + err dt, unless the output ``raw`` is beyond [lo, hi] and the error (times ``sign``, the integrator's
    sign in the output) would push it further: conditional anti-windup."""
    push = sign * err
    if (raw >= hi and push > 0.0) or (raw <= lo and push < 0.0):
        return acc
    return acc + err * dt


class Autopilot:
    """One vehicle's inner loop, stepped at the FDM rate; holds its integrators and speed reference.

    ``trim`` are the surfaces of the trimmed level flight at ``altitude_m`` (the altitude held) and speed
    ``speed_mps`` (the first V_ref).
    """

    def __init__(self, trim: Surfaces, theta_trim: float, altitude_m: float, speed_mps: float,
                 gains: AutopilotGains | None = None) -> None:
        self.gains = gains or AutopilotGains()
        self.trim = trim
        self.theta_trim = theta_trim
        self.altitude_ref = altitude_m
        self.altitude_hold = altitude_m
        """The trim's altitude [m]; with the energy trade ``altitude_ref`` moves within the band about it."""
        self.climb_ref = 0.0
        """The climb rate [m/s] the energy trade asks (0 without it)."""
        self.speed_ref = speed_mps
        self.i_phi = 0.0
        self.i_beta = 0.0
        self.i_h = 0.0
        self.i_theta = 0.0
        self.i_v = 0.0
        self.phi_cmd = 0.0
        """The last bank commanded [rad] (for logs and plots)."""
        self.last_throttle = trim.throttle
        """The last throttle commanded (the underspeed protection's test)."""

    def step(self, a_t: float, a_n: float, s: AirframeState, dt: float) -> Surfaces:
        """Surfaces for commands a_t, a_n [m/s^2] in state ``s``, then the integrators advance by dt [s]."""
        g = self.gains
        # lateral: bank for the turn, PI-D on the ailerons; rudder on sideslip and yaw rate off the turn's
        phi_c = self.phi_cmd = bank_for(a_n, g.phi_max)
        e_phi = phi_c - s.phi
        aileron_raw = self.trim.aileron + g.kp_phi * e_phi + g.ki_phi * self.i_phi - g.kd_phi * s.p
        aileron = _clip(aileron_raw, -1.0, 1.0)
        v = max(s.speed, 1.0)
        r_turn = G / v * math.sin(s.phi)  # body yaw rate of a coordinated turn at bank phi
        rudder_raw = (self.trim.rudder - g.kp_beta * s.beta - g.ki_beta * self.i_beta
                      + g.kr_yaw * (s.r - r_turn))
        rudder = _clip(rudder_raw, -1.0, 1.0)
        # longitudinal: altitude -> pitch (PI with climb-rate damping) -> elevator (PI-D, turn feed-forward)
        a_t_energy = a_t
        if g.energy_band_m > 0.0:
            a_t_energy = self._trade(a_t, v, dt)
        e_h = self.altitude_ref - s.altitude
        theta_raw = g.kp_h * e_h + g.ki_h * self.i_h - g.kd_h * (s.climb_rate - self.climb_ref)
        # + the flight-path angle of the climb the energy trade asks (0 without it)
        theta_c = self.theta_trim + _clip(theta_raw, -g.theta_max, g.theta_max) + self.climb_ref / v
        # underspeed protection (TECS's): throttle full and still too slow, the nose comes down, the altitude yields
        deficit = g.speed_protect_mps - s.speed
        protect = deficit > 0.0 and self.last_throttle >= 1.0
        if protect:
            theta_c -= g.k_protect * deficit
        e_theta = theta_c - s.theta
        cos_phi = max(math.cos(s.phi), 0.2)
        q_turn = G / v * math.sin(s.phi) * math.tan(s.phi)  # body pitch rate of the level turn
        elevator_raw = (self.trim.elevator - g.kp_theta * e_theta - g.ki_theta * self.i_theta
                        - g.kd_theta * (q_turn - s.q) - g.k_turn * (1.0 / cos_phi - 1.0))
        elevator = _clip(elevator_raw, -1.0, 1.0)
        # speed: V_ref from a_T (kept near the speed flown), PI on the throttle with a_T feed-forward
        self.speed_ref = _clip(self.speed_ref + a_t * dt, max(g.speed_min_mps, s.speed - g.speed_lead_mps),
                               min(g.speed_max_mps, s.speed + g.speed_lead_mps))
        e_v = self.speed_ref - s.speed
        throttle_raw = self.trim.throttle + g.k_at * a_t_energy + g.kp_v * e_v + g.ki_v * self.i_v
        throttle = _clip(throttle_raw, 0.0, 1.0)
        # integrators, each frozen while its output is saturated the way its error pushes
        self.i_phi = _integrate(self.i_phi, e_phi, dt, aileron_raw, -1.0, 1.0)
        self.i_beta = _integrate(self.i_beta, s.beta, dt, rudder_raw, -1.0, 1.0, sign=-1.0)
        self.i_theta = _integrate(self.i_theta, e_theta, dt, elevator_raw, -1.0, 1.0, sign=-1.0)
        if abs(theta_raw) < g.theta_max and -1.0 < elevator_raw < 1.0 and not protect:
            self.i_h += e_h * dt
        self.i_v = _integrate(self.i_v, e_v, dt, throttle_raw, 0.0, 1.0)
        self.last_throttle = throttle
        return Surfaces(aileron, elevator, throttle, rudder)

    def _trade(self, a_t: float, v: float, dt: float) -> float:
        """The energy trade's step: moves ``altitude_ref`` and ``climb_ref``; returns the a_T [m/s^2] the throttle
        is asked for (the total energy rate over V)."""
        g = self.gains
        if a_t > g.a_t_throttle_max and v < g.speed_max_mps:  # more than full throttle gives: dive for the rest
            climb = -(a_t - g.a_t_throttle_max) * v / G
        elif a_t < g.a_t_throttle_min and v > g.speed_protect_mps:  # more braking than idle: climb for the rest
            climb = -(a_t - g.a_t_throttle_min) * v / G
        else:  # pay the height back with the throttle's margin (none beyond the speed limits)
            a = _clip(a_t, g.a_t_throttle_min, g.a_t_throttle_max)
            climb = _clip(-(self.altitude_ref - self.altitude_hold) / g.energy_return_s,
                          (g.a_t_throttle_min - a) * v / G, (g.a_t_throttle_max - a) * v / G)
        climb = _clip(climb, -g.climb_rate_max_mps, g.climb_rate_max_mps)
        lo, hi = self.altitude_hold - g.energy_band_m, self.altitude_hold + g.energy_band_m
        if (self.altitude_ref <= lo and climb < 0.0) or (self.altitude_ref >= hi and climb > 0.0):
            climb = 0.0
        self.altitude_ref = _clip(self.altitude_ref + climb * dt, lo, hi)
        self.climb_ref = climb
        return a_t + G * climb / v
