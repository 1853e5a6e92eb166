"""What a scenario is, once read: vehicles, missions, sensor and estimator models, the scenario itself."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..profiles import AccelProfile
from ..solver import SolverSettings

__all__ = ["Scenario", "Vehicle", "Intruder", "Pursuit", "Mission", "SensorModel", "EstimatorModel", "TruthModel",
           "Burst", "RadioModel", "G", "WindModel"]

G = 9.81
"""Gravity [m/s^2], as the paper gives it."""


@dataclass(frozen=True)
class Vehicle:
    name: str
    initial: NDArray[np.float64] = field(compare=False)
    """(4,) [X (m), Y (m), V (m/s), gamma (rad)]."""
    fails_at: float | None = None
    """A follower that fails at this time [s] (``followers.<F>.fails_at_s``): from then on it flies on straight
    (command 0: speed and heading held), solves nothing and sends no intent. None: never."""


@dataclass(frozen=True)
class Intruder:
    """A vehicle that is not in the formation: flown by its acceleration profile, no intent, no reaction."""

    name: str
    initial: NDArray[np.float64] = field(compare=False)
    """(4,) [X (m), Y (m), V (m/s), gamma (rad)]."""
    profile: AccelProfile = field(compare=False)
    """Its [a_T, a_N] over time, as the leader's."""
    pursuit: Pursuit | None = None
    """``intruders.<X>.pursuit``: it steers at its target instead (``profile`` unused). None: its profile."""


@dataclass(frozen=True)
class Pursuit:
    """An adversarial intruder's guidance (``intruders.<X>.pursuit``, core ``noncooperative.pursuit_command``):
    proportional navigation at the nearest target's true position (``target``: followers, the leader or both),
    a_N = gain x closing speed x LOS rate within abs(a_N) <= accel, a_T = 0 (its speed held)."""

    accel: float
    """Its acceleration bound [m/s^2] (2 g: the bound the safety filter assumes of any other vehicle)."""
    gain: float
    """Navigation constant N (3-5 in missiles)."""
    target: str = "followers"
    """What it steers at (``schema.PURSUIT_TARGETS``): the nearest follower, the leader, or the nearest of both."""


@dataclass(frozen=True)
class Mission:
    name: str
    start: float
    end: float
    slots: dict[str, tuple[float, float]]
    """follower -> (rho_d [m], theta_d [rad]) in the leader frame (Table 1)."""


@dataclass(frozen=True)
class SensorModel:
    range_noise: float = 0.0
    """1-sigma range noise [m]."""
    los_noise: float = 0.0
    """1-sigma LOS angle noise [rad]."""
    dropout: float = 0.0
    """Probability that one measurement (one follower, one other vehicle, one step) is lost."""
    rates: str = "measured"
    """'measured': rho_dot, lambda_dot come from the sensor (ideal); 'estimated': onboard filter."""
    max_range: float = 10000.0
    """Sensor range [m]: a vehicle measured beyond it is not measured at all (a dropout)."""
    follower_range: float = math.inf
    """Range [m] within which a follower sees another follower (inf: to ``max_range``, as the leader, the formation's
    reference): a follower measures, predicts and listens to the intents of the followers it sees."""
    fov: float = 2.0 * math.pi
    """Field of view [rad] about the own heading (2 pi: all round); a vehicle outside it is not measured."""
    latency_s: float = 0.0
    """Delay [s] from a polar measurement's capture to its delivery (stamped with the capture time), rounded up to
    whole steps (core.sensing); the own nav (speed, heading) is not delayed."""
    rate_hz: float | None = None
    """Capture rate of the polar measurements [Hz] (None: every step, the control rate); 1 / rate_hz a whole number
    of steps. Steps without a fresh measurement predict."""
    range_noise_ref: float | None = None
    """Range [m] beyond which the range noise grows: sigma(rho) = range_noise (rho / range_noise_ref)^exponent
    (None: constant ``range_noise``)."""
    range_noise_exponent: float = 2.0
    """Exponent of that growth (2: an error that grows with the square of the range, as size- or spacing-based
    ranging)."""
    latency_compensation: bool = True
    """The followers predict a late measurement forward to the step they solve (False: used as if it were taken
    now, to measure what the compensation buys)."""


@dataclass(frozen=True)
class EstimatorModel:
    """How every follower estimates the other vehicles (``estimator:`` block of a scenario)."""

    kind: str = "ekf"
    """'ekf': the tracking filter of core.tracker (the default); 'paper': Eq. 29-31 as printed."""
    gain: float = 1.0
    """'paper' only: share of Eq. 30's correction taken per step (1: as printed; < 1 low-pass)."""
    jerk_psd: float = 1.0
    """'ekf': density of the other vehicles' acceleration random walk [m^2/s^5] (the quiet model)."""
    maneuver_jerk_psd: float = 30.0
    """'ekf': jerk density of the manoeuvring model of the two-model IMM [m^2/s^5]; 0: one filter."""
    others_maneuver_jerk_psd: float | None = None
    """'ekf': the manoeuvring model's jerk density of every track but the leader's [m^2/s^5] (None:
    ``maneuver_jerk_psd``); those tracks feed only the collision terms and the safety filter."""
    maneuver_tau: float = 10.0
    """Decay time constant of an estimated acceleration over the horizon [s] (inf: held, Eq. 32)."""
    others_maneuver_tau: float | None = None
    """The same for every vehicle but the leader [s], whose predictions enter only the collision terms (None:
    ``maneuver_tau``); the leader's prediction is the formation's reference and keeps ``maneuver_tau``."""
    margin_sigmas: float = 3.0
    """'ekf': collision radius grows by this many sigma of each track's position estimate."""


@dataclass(frozen=True)
class TruthModel:
    """What flies the vehicles (``truth:`` block of a scenario; ``core.truth.make_truth`` builds it)."""

    model: str = "point_mass"
    """'point_mass': the controller's own model (Eq. 1); 'jsbsim': a JSBSim 6-DOF aircraft behind an autopilot."""
    aircraft: str = "J3Cub"
    """'jsbsim': a model the jsbsim wheel ships, or a directory of one's own (relative to the scenario file)."""
    altitude: float = 300.0
    """'jsbsim': the altitude every vehicle starts at and holds [m above the ground]."""
    energy_band: float = 0.0
    """'jsbsim': the height [m] each autopilot may trade for speed above or below ``altitude`` (TECS's split,
    ``AutopilotGains.energy_band_m``); 0: the altitude is held."""


@dataclass(frozen=True)
class WindModel:
    """The air the vehicles fly in (``wind:`` block; ``core.truth.wind``); absent: still air (``Scenario.wind``
    None)."""

    north: float = 0.0
    """Steady wind, north component of the air's velocity over the ground [m/s] (> 0: the air moves north, a wind
    from the south)."""
    east: float = 0.0
    """Steady wind, east component [m/s] (> 0: the air moves east, a wind from the west)."""
    turbulence: str = "none"
    """MIL-F-8785C Dryden turbulence: 'none', 'light', 'moderate' or 'severe'."""


@dataclass(frozen=True)
class Burst:
    """Gilbert-Elliott loss bursts (``communication.burst``): per-intent transitions of a link's two-state chain."""

    p_good_to_bad: float = 0.01
    """Probability per intent that a good link turns bad."""
    p_bad_to_good: float = 0.2
    """Probability per intent that a bad link turns good (a bad spell lasts 1 / p_bad_to_good intents on average)."""
    loss_bad: float = 1.0
    """Loss probability of an intent in the bad state (the good state's is ``loss_probability``)."""


@dataclass(frozen=True)
class RadioModel:
    """How the radio carries the intents (``communication:`` block besides ``failure_at_s``; ``core.radio``)."""

    latency_s: float = 0.0
    """Delay of every intent [s], rounded up to whole steps."""
    loss_probability: float = 0.0
    """Loss probability of each intent on each link (with ``burst``: in the good state)."""
    burst: Burst | None = None
    """Gilbert-Elliott bursts (None: independent losses)."""
    intent_max_age_s: float = 1.0
    """The oldest intent a follower still uses [s] (its time - the intent's stamp); older: its estimate."""
    intent_fade_s: float = 0.5
    """auto: over this last part of ``intent_max_age_s`` [s] an ageing intent's share falls to 0, the estimate
    taking the rest; a fresh one's share rises back at the same rate (a bumpless switch)."""

    @property
    def ideal(self) -> bool:
        """No delay and no loss: every intent arrives in the step that uses it."""
        return self.latency_s == 0.0 and self.loss_probability == 0.0 and self.burst is None


@dataclass(frozen=True)
class Scenario:
    name: str
    duration: float
    leader: Vehicle
    leader_profile: AccelProfile
    followers: tuple[Vehicle, ...]
    missions: tuple[Mission, ...]
    controller: SolverSettings
    sensors: SensorModel
    seed: int = 0
    comm_failure_at: float | None = None
    """Time [s] from which no intent is delivered (None: never)."""
    truth_substeps: int = 1
    estimator: EstimatorModel = field(default_factory=EstimatorModel)
    """How the followers estimate the others (NMPCF-M), see EstimatorModel."""
    truth: TruthModel = field(default_factory=TruthModel)
    """What flies the vehicles, see TruthModel."""
    radio: RadioModel = field(default_factory=RadioModel)
    """How the radio delays and loses the intents, see RadioModel."""
    reference: dict[str, Any] = field(default_factory=dict, compare=False)
    """Published results to print beside ours: mode -> mission -> follower -> metric -> value."""
    source: str = "<memory>"
    intruders: tuple[Intruder, ...] = ()
    """Vehicles outside the formation (``intruders:``), flown in-process after the followers."""
    wind: WindModel | None = None
    """The steady wind and turbulence (``wind:``), None: still air (every result as before the key)."""
    leader_safety_filter: bool = False
    """``leader.safety_filter``: the leader sees and avoids (core.leader_guard): its own passive sensor and the
    followers' safety filter on its profile's command. False: it flies its profile whatever comes (as before)."""

    @property
    def names(self) -> tuple[str, ...]:
        """The team's vehicle names, leader first (no intruders)."""
        return (self.leader.name,) + tuple(f.name for f in self.followers)

    @property
    def all_names(self) -> tuple[str, ...]:
        """Every vehicle a follower may see: the team, then the intruders."""
        return self.names + tuple(x.name for x in self.intruders)

    @property
    def steps(self) -> int:
        return int(round(self.duration / self.controller.dt))

    def mission_at(self, t: float) -> Mission:
        """The mission active at time t [s] (the last one stays active past its end)."""
        for m in self.missions:
            if m.start <= t < m.end:
                return m
        return self.missions[-1] if t >= self.missions[-1].end else self.missions[0]
