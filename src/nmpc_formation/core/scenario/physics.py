"""Physics checks of a parsed scenario: what every key allows on its own, but no vehicle could fly (issue 25).

Two checks, each refused with one ``ScenarioError`` line naming what and where:

- **start separation**: two vehicles that start closer than R_c (``controller.collision_radius_m``), or than
  ``MIN_START_SEPARATION_M`` when R_c is smaller, start in collision; at one point, the sensors' range is 0
  and every bearing rate divides by it.
- **leader profile**: the leader commands its profile at every step t = k dt; a command beyond u_max on either
  axis is refused by the simulator (``core.command_check``, Eq. 17), so a profile that asks for one would be
  refused for ever (lockstep waited about 0.5 s a step) in one way of flying and flown in the other. With the
  airframe's envelope (``controller.a_t_min_mps2``, ``a_t_max_mps2``, ``a_n_max_mps2``) the simulator refuses a
  command outside that box, so the leader's profile is checked against it the same way: the leader is one of the
  airframes (the profile is refused, not clipped: a clipped profile is not the one the scenario says it flies,
  and its intent would announce the other).
"""

from __future__ import annotations

import numpy as np

from ..command_check import beyond_envelope, beyond_u_max
from ..errors import ScenarioError
from .model import G, Scenario

__all__ = ["MIN_START_SEPARATION_M", "check_physics", "closest_start_pair", "profile_peak"]

MIN_START_SEPARATION_M = 1.0
"""Two vehicles closer than this [m] at the start are one point, whatever R_c says (R_c may be 0)."""

_AXES = ("tangential", "normal")


def closest_start_pair(sc: Scenario) -> tuple[str, str, float]:
    """(name, name, distance [m]) of the two vehicles closest at the start (leader first in the names)."""
    names = sc.names
    xy = np.array([v.initial[:2] for v in (sc.leader, *sc.followers)], dtype=np.float64)
    d = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1])
    d[np.tril_indices(len(names))] = np.inf  # each pair once, a before b
    i, j = np.unravel_index(int(np.argmin(d)), d.shape)
    return names[int(i)], names[int(j)], float(d[i, j])


def profile_peak(sc: Scenario) -> tuple[str, float, float, float | None]:
    """(axis, signed value [m/s^2], time [s]) of the leader's largest command over the steps it flies, and the
    first time [s] the simulator's command check (per axis) refuses one (None: never)."""
    dt = sc.controller.dt
    accel = sc.leader_profile.horizon(0.0, dt, sc.steps)  # (steps, 2): what the leader commands, t = k dt
    over = beyond_u_max(accel, sc.controller.u_max) | beyond_envelope(accel, sc.controller.envelope)
    k, axis = np.unravel_index(int(np.argmax(np.abs(accel))), accel.shape)
    first = float(int(np.argmax(over)) * dt) if over.any() else None
    return _AXES[int(axis)], float(accel[k, axis]), float(k * dt), first


def check_physics(sc: Scenario) -> None:
    """Refuse (ScenarioError, one line) a scenario whose start or leader profile no vehicle can fly."""
    if len(sc.names) > 1:
        a, b, dist = closest_start_pair(sc)
        r_c = sc.controller.collision_radius
        if dist < max(r_c, MIN_START_SEPARATION_M):
            inside = (f"inside R_c = {r_c:g} m (controller.collision_radius_m)" if dist < r_c
                      else f"closer than {MIN_START_SEPARATION_M:g} m (one point)")
            msg = (f"scenario {sc.source}: vehicles {a} and {b} start {dist:.4g} m apart, {inside}: every pair "
                   f"must start at least R_c and {MIN_START_SEPARATION_M:g} m apart (their 'initial' X, Y)")
            raise ScenarioError(msg)
    axis, value, t, first = profile_peak(sc)
    if first is not None and sc.controller.envelope != (-sc.controller.u_max, sc.controller.u_max,
                                                        -sc.controller.u_max, sc.controller.u_max):
        _refuse_beyond_envelope(sc, first)
    if first is not None:
        u_max = sc.controller.u_max
        msg = (f"scenario {sc.source}: leader {sc.leader.name}: profile 'leader.acceleration.{axis}' peaks at "
               f"{value:.4g} m/s^2 (t = {t:g} s), beyond u_max = {u_max:.4g} m/s^2 (controller.u_max_g = "
               f"{u_max / G:g}) from t = {first:g} s: the simulator refuses such a command (per axis, Eq. 17); "
               "keep each axis within u_max")
        raise ScenarioError(msg)


def _refuse_beyond_envelope(sc: Scenario, first: float) -> None:
    """ScenarioError (one line) for a leader profile outside the envelope (narrower than u_max) from ``first`` [s]:
    names the axis and the value of the first step outside, and the key that bounds it."""
    c = sc.controller
    lo_t, hi_t, _, hi_n = c.envelope
    k = round(first / c.dt)
    a_t, a_n = (float(x) for x in sc.leader_profile.horizon(0.0, c.dt, sc.steps)[k])
    if a_t > hi_t or a_t < lo_t:
        axis, value = "tangential", a_t
        bound = (f"a_T in [{lo_t:.4g}, {hi_t:.4g}] m/s^2 (controller.a_t_min_mps2, a_t_max_mps2)")
    else:
        axis, value = "normal", a_n
        bound = f"abs(a_N) <= {hi_n:.4g} m/s^2 (controller.a_n_max_mps2)"
    if (axis == "tangential" and lo_t == -c.u_max and hi_t == c.u_max) or (axis == "normal" and hi_n == c.u_max):
        return  # beyond u_max itself: the u_max message says it
    msg = (f"scenario {sc.source}: leader {sc.leader.name}: profile 'leader.acceleration.{axis}' is {value:.4g} "
           f"m/s^2 at t = {first:g} s, outside the envelope {bound}: the simulator refuses such a command; keep "
           "the profile inside the envelope or widen it")
    raise ScenarioError(msg)
