"""Safety filter between the NMPC and the airframe: the smallest change to a command that keeps a backup.

A backup-set barrier (Gurriet et al. 2020; for fixed wings Squires, Pierpaoli, Egerstedt, CCTA 2018), in
discrete time, for one follower against M tracked vehicles; ``docs/safety_filter.md`` states what it
guarantees and under which assumptions. In short:

* the follower is the point mass of ``core.dynamics`` ([X, Y, V, gamma], inputs [a_T, a_N] in the box
  abs(a_i) <= u_max of Eq. 17, 21-22) that cannot stop: its speed stays in [speed_min, speed_max];
* another vehicle m is where its track says (relative position p_m, velocity v_m) within k sigma of its
  position and velocity covariances, and may then accelerate in any direction by up to a_m (2 g when unknown):
  at time t it is inside the disc of centre p_m + v_m t and radius R_m(t) = R_c + k (sigma_m + sigma_v,m t)
  + a_m t^2 / 2;
* a backup is one of nine constant-input manoeuvres (a_T in {a_T min, 0, a_T max}, a_N in {-a_N max, 0,
  a_N max}: hard turns either way, straight on, each speeding up, holding or slowing within the speed envelope);
  the box is the airframe's envelope when it has one (``a_t_min``, ``a_t_max``, ``a_n_max``), else abs(a_i) <=
  u_max; with an airframe lag (``lag_t``, ``lag_n``) the commands are flown through it from the lag's state, as
  the NMPC's prediction flies them;
* the barrier of a state x is h(x) = max over backups of min over others and over t in (0, T_b] of
  (distance from the backup's path to the disc's centre - R_m(t)) [m]: h(x) >= 0 means that some backup keeps
  every vehicle outside R_c for the next T_b seconds whatever they do within their bounds;
* the filter keeps h >= 0 one step ahead: the NMPC's command u is flown if h(x after u for dt) >= 0 (then it
  is returned bit for bit), else the nearest command that keeps it (an enumerated QP over a grid of the box,
  refined on the segment towards u), else - where no command can (an intruder faster or more agile than the
  follower, seen too late) - the command whose backup stays clear longest, flagged infeasible.

No rclpy, no solver: numpy, and numba for the loops (the screen and the backup paths). Positions are relative
to the follower at the time of the call.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numba import njit
from numpy.typing import NDArray

from .reach import box_extents
from .teammate_monitor import TeammateMonitor

if TYPE_CHECKING:
    from .solver import SolverSettings

__all__ = ["SafetySettings", "SafetyStatus", "SafetyFilter", "safety_parts", "relative_tracks", "dist_to", "G_ACCEL",
           "SIGMA_CAP_M", "SIGMA_V_CAP_MPS", "POS_CAP_M", "VEL_CAP_MPS"]

G_ACCEL = 9.81
"""Gravity [m/s^2] (the paper's)."""
BEST_EFFORTS = ("longest_clear", "command")
"""What the filter may fly where no command keeps its barrier (``SafetySettings.best_effort``)."""
SIGMA_CAP_M = 100.0
"""1-sigma [m] taken for a track whose position covariance is not finite (and the largest used for any track)."""
SIGMA_V_CAP_MPS = 50.0
"""1-sigma [m/s] taken for a track whose velocity covariance is not finite (and the largest used)."""
POS_CAP_M = 1.0e7
"""abs(relative position) [m] beyond which a coordinate is clipped (the arithmetic stays finite)."""
VEL_CAP_MPS = 1.0e4
"""abs(relative velocity) [m/s] beyond which a component is clipped."""
_GRID = 9
"""Candidate commands per axis of the box when the NMPC's command is refused (spacing u_max / 4)."""
_SEGMENT = 16
"""Points on the segment from the refused command to the nearest safe grid point, per refinement round."""


@dataclass(frozen=True)
class SafetySettings:
    """What the filter assumes of the follower and of the others."""

    collision_radius: float
    """R_c [m]: the separation to keep."""
    u_max: float
    """Input bound abs(a_T), abs(a_N) <= u_max [m/s^2] (Eq. 17)."""
    speed_min: float
    """The follower's lowest speed [m/s] (a fixed wing cannot stop)."""
    speed_max: float
    """Its highest speed [m/s]."""
    dt: float
    """The step the command is held for [s]."""
    horizon: float = 1.5
    """Backup horizon T_b [s]: how long a backup must keep every vehicle outside R_c."""
    sigma_k: float = 3.0
    """The radius grows by this many sigma of each track's position estimate."""
    other_accel_max: float = 2.0 * G_ACCEL
    """Acceleration bound of another vehicle when the caller gives none [m/s^2] (2 g)."""
    teammate_accel_max: float | None = None
    """What the filter assumes a teammate (the leader, another follower: a vehicle that flies the formation) may
    fly from the end of the commanded step on [m/s^2]; over the commanded step itself every vehicle keeps
    ``other_accel_max``, so that the step's end is kept clear whatever a teammate does (docs/safety_filter.md).
    None: teammates are bounded as any other vehicle."""
    sample: float = 0.1
    """Sampling time of the backup paths [s]; the dip between samples is added to the radius."""
    a_t_min: float | None = None
    """The airframe's envelope: lowest a_T [m/s^2], in [-u_max, 0) (None: -u_max). The candidates, backups and
    output stay in the envelope's box."""
    a_t_max: float | None = None
    """Highest a_T [m/s^2], in (0, u_max] (None: u_max)."""
    a_n_max: float | None = None
    """Bound of abs(a_N) [m/s^2], in (0, u_max] (None: u_max)."""
    lag_t: float = 0.0
    """Time constant [s] of the airframe's first-order lag on a_T (0: none): the command is flown as the NMPC's
    prediction flies it, flown(k) = a flown(k - 1) + (1 - a) command(k), a = exp(-step / lag_t), held over the
    step (``core.kernels``)."""
    lag_n: float = 0.0
    """The same for a_N [s]."""
    teammate_envelope_residual: float | None = None
    """With a number r [m/s^2]: a teammate (one of the filter's first ``teammates`` rows) flies the team's airframe,
    inside the envelope's box but for a residual acceleration r: it is then also where ``core.reach`` puts such a
    vehicle - a box in its velocity frame, as deep as braking and turning cost it progress and as wide as it can
    turn, grown by r t^2 / 2 - and not only in the disc (docs/safety_filter.md, "Teammates in the envelope").
    None: the disc alone, bit for bit."""
    best_effort: str = "longest_clear"
    """What is flown where no command keeps the barrier: ``longest_clear`` (the grid's command whose backup stays
    clear longest against the worst case, then the largest barrier) or ``command`` (the caller's command, in the
    box and the speed envelope: the NMPC's likely-case avoidance). Flagged infeasible either way."""
    teammate_horizon: float | None = None
    """How long [s] a backup must keep a teammate (one of the first ``teammates`` rows) outside R_c while no other
    vehicle is near, in (0, ``horizon``]; with one near, every vehicle is checked over ``horizon`` (evading it may
    mean turning towards a teammate). None: ``horizon`` always. docs/safety_filter.md, "A teammate's horizon"."""

    @property
    def box(self) -> tuple[float, float, float]:
        """(a_T min, a_T max, a_N max) [m/s^2]: the command box (abs(a_N) <= a_N max)."""
        u = self.u_max
        return (-u if self.a_t_min is None else self.a_t_min, u if self.a_t_max is None else self.a_t_max,
                u if self.a_n_max is None else self.a_n_max)

    @property
    def lagged(self) -> bool:
        """Whether commands are flown through an airframe lag."""
        return self.lag_t > 0.0 or self.lag_n > 0.0

    def lag_coefficients(self, step: float) -> tuple[float, float]:
        """(a_T, a_N) = exp(-step / tau) of the lag over ``step`` [s] (0 on an axis without one)."""
        return (math.exp(-step / self.lag_t) if self.lag_t > 0.0 else 0.0,
                math.exp(-step / self.lag_n) if self.lag_n > 0.0 else 0.0)

    def __post_init__(self) -> None:
        checks = [
            (0.0 <= self.collision_radius < math.inf, "collision_radius", ">= 0 m, finite"),
            (0.0 < self.u_max < math.inf, "u_max", "> 0 m/s^2, finite"),
            (0.0 <= self.speed_min < self.speed_max < math.inf, "speed_min/speed_max", "0 <= speed_min < speed_max"),
            (0.0 < self.dt < math.inf, "dt", "> 0 s, finite"),
            (0.0 < self.horizon <= 60.0, "horizon", "in (0, 60] s"),
            (0.0 <= self.sigma_k <= 10.0, "sigma_k", "in [0, 10]"),
            (0.0 <= self.other_accel_max <= 100.0, "other_accel_max", "in [0, 100] m/s^2"),
            (self.teammate_accel_max is None or 0.0 <= self.teammate_accel_max <= self.other_accel_max,
             "teammate_accel_max", "in [0, other_accel_max] m/s^2 or None"),
            (0.0 < self.sample <= 1.0, "sample", "in (0, 1] s"),
            (self.a_t_min is None or -self.u_max <= self.a_t_min < 0.0, "a_t_min", "in [-u_max, 0) m/s^2 or None"),
            (self.a_t_max is None or 0.0 < self.a_t_max <= self.u_max, "a_t_max", "in (0, u_max] m/s^2 or None"),
            (self.a_n_max is None or 0.0 < self.a_n_max <= self.u_max, "a_n_max", "in (0, u_max] m/s^2 or None"),
            (0.0 <= self.lag_t <= 10.0, "lag_t", "in [0, 10] s"),
            (0.0 <= self.lag_n <= 10.0, "lag_n", "in [0, 10] s"),
            (self.teammate_envelope_residual is None or 0.0 <= self.teammate_envelope_residual <= 100.0,
             "teammate_envelope_residual", "in [0, 100] m/s^2 or None"),
            (self.teammate_horizon is None or 0.0 < self.teammate_horizon <= self.horizon,
             "teammate_horizon", "in (0, horizon] s or None"),
            (self.best_effort in BEST_EFFORTS, "best_effort", f"one of {', '.join(BEST_EFFORTS)}"),
        ]
        for ok, key, allowed in checks:
            if not ok:
                msg = f"safety setting '{key}' = {getattr(self, key.split('/')[0])!r}: must be {allowed}"
                raise ValueError(msg)


class SafetyStatus(NamedTuple):
    """What the filter did with one command (a named tuple: made every step, it costs a third of a frozen
    dataclass)."""

    active: bool
    """The command was changed: to keep the barrier, or only to keep it finite, in the box and in the speed
    envelope (``envelope``); counted either way (``FollowerOutput.safety_interventions``)."""
    infeasible: bool
    """No command keeps the barrier (or the own state is not finite): the output is the filter's best effort."""
    barrier: float
    """h after the output command [m] (>= 0: a backup keeps R_c for T_b); +inf when no vehicle is near,
    -inf when the own state is not finite."""
    vehicle: int = -1
    """Index of the vehicle that bounds ``barrier`` (-1: none): a row of the call (in ``FollowerOutput.safety``
    an index of ``FollowerConfig.others``)."""
    near: int = 0
    """Vehicles close enough to be checked this step."""
    ignored: int = 0
    """Rows refused for a non-finite position or velocity."""
    envelope: bool = False
    """The command's a_T was limited so that one step keeps the speed in [speed_min, speed_max] (or no further
    out): the NMPC's speed bound is a penalty, the airframe's is not."""


def relative_tracks(polar: NDArray[np.float64], motion: NDArray[np.float64], own: NDArray[np.float64],
                    cov: NDArray[np.float64] | None = None) -> tuple[
        NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Cartesian relative tracks from the follower's polar ones.

    ``polar`` (M, 4) [rho (m), lambda (rad), rho_dot (m/s), lambda_dot (rad/s)], ``motion`` (M, 2) [V_m (m/s),
    gamma_m (rad)] (Eq. 7), ``own`` (2,) [V_F, gamma_F], ``cov`` (M, 4, 4) covariance of polar (None: exact).
    Returns relative position (M, 2) [m], relative velocity (M, 2) [m/s] (the other's minus the follower's),
    and their covariances (M, 2, 2) [m^2], [m^2/s^2]: J P J', J the Jacobian of rho (cos, sin) lambda and of
    its time derivative rho_dot (cos, sin) lambda + rho lambda_dot (-sin, cos) lambda.
    """
    m = polar.shape[0]
    out = np.empty((m, 2)), np.empty((m, 2)), np.zeros((m, 2, 2)), np.zeros((m, 2, 2))
    exact = cov is None
    _relative_kernel(np.ascontiguousarray(polar, dtype=np.float64), np.ascontiguousarray(motion, dtype=np.float64),
                     float(own[0]), float(own[1]), np.zeros((m, 4, 4)) if exact else np.ascontiguousarray(
                         cov, dtype=np.float64), exact, *out)
    return out


@njit(cache=True)
def _relative_kernel(polar: NDArray[np.float64], motion: NDArray[np.float64], v_f: float,  # noqa: PLR0913
                     gamma_f: float, cov: NDArray[np.float64], exact: bool, pos: NDArray[np.float64],
                     vel: NDArray[np.float64], pcov: NDArray[np.float64], vcov: NDArray[np.float64]) -> None:
    """``relative_tracks`` row by row (``_relative_row``)."""
    jp, jv = np.zeros((2, 4)), np.zeros((2, 4))
    for m in range(polar.shape[0]):
        pos[m, 0], pos[m, 1], vel[m, 0], vel[m, 1] = _relative_row(
            polar[m, 0], polar[m, 1], polar[m, 2], polar[m, 3], motion[m, 0], motion[m, 1], v_f, gamma_f, cov, m,
            exact, jp, jv, pcov[m], vcov[m])


@njit(cache=True)
def _relative_row(rho: float, lam: float, rd: float, ld: float, v_m: float,  # noqa: PLR0913 - a kernel
                  gamma_m: float, v_f: float, gamma_f: float, cov: NDArray[np.float64], m: int, exact: bool,
                  jp: NDArray[np.float64], jv: NDArray[np.float64], pc: NDArray[np.float64],
                  vc: NDArray[np.float64]) -> tuple[float, float, float, float]:
    """One track's relative position and velocity (returned: x, y, v_x, v_y) and, unless ``exact``, their (2, 2)
    covariances J P J' into pc and vc (P: cov[m, :4, :4]; J the (2, 4) Jacobians of position and velocity; jp, jv
    scratch)."""
    c, s = math.cos(lam), math.sin(lam)
    px, py = rho * c, rho * s
    qx = v_m * math.cos(gamma_m) - v_f * math.cos(gamma_f)
    qy = v_m * math.sin(gamma_m) - v_f * math.sin(gamma_f)
    if exact:
        return px, py, qx, qy
    jp[0, 0], jp[0, 1], jp[1, 0], jp[1, 1] = c, -rho * s, s, rho * c
    jv[0, 0], jv[1, 0] = -ld * s, ld * c
    jv[0, 1], jv[1, 1] = -rd * s - rho * ld * c, rd * c - rho * ld * s
    jv[0, 2], jv[1, 2] = c, s
    jv[0, 3], jv[1, 3] = -rho * s, rho * c
    for jac, out in ((jp, pc), (jv, vc)):
        for i in range(2):
            for j in range(2):
                acc = 0.0
                for a in range(4):
                    for b in range(4):
                        acc += jac[i, a] * cov[m, a, b] * jac[j, b]
                out[i, j] = acc
    return px, py, qx, qy


def _clamp(x: float, lo: float, hi: float) -> float:
    """x within [lo, hi], NaN as 0 and an infinity as its bound (numpy's nan_to_num then clip, on a float: a
    quarter of the filter's pass cost went into the two on 1-element arrays)."""
    return min(max(0.0 if math.isnan(x) else x, lo), hi)


def dist_to(cands: NDArray[np.float64], cmd: NDArray[np.float64]) -> NDArray[np.float64]:
    """(C,) distance of each candidate (C, 2) from cmd (2,) [m/s^2]."""
    return np.asarray(np.hypot(cands[:, 0] - cmd[0], cands[:, 1] - cmd[1]))


_ROW = 13
"""Columns of a near vehicle's row (``_Work.rows``): [p_x, p_y (m), v_x, v_y (m/s), radius (m), acc (m/s^2),
growth (m/s)], then its box in the envelope (``_BOX``)."""
_RADIUS, _ACC, _GROWTH, _BOX = 4, 5, 6, 7
"""Column of the disc's radius, acceleration bound and growth, and the first of the box's six: [e_x, e_y (its
heading's unit vector), radius [m], growth [m/s], heading bound [rad] (-1: no box, ``_box_row``), the row's last
sample checked (its horizon)]."""
_HEADING, _LAST = _BOX + 4, _BOX + 5


class _Work(NamedTuple):
    """The screen kernel's inputs and outputs for m others (``SafetyFilter._work``)."""

    default_acc: NDArray[np.float64]
    """(m,) ``other_accel_max`` for each (read only)."""
    zero_cov: NDArray[np.float64]
    """(m, 2, 2) zeros: the velocity covariance of exact tracks (read only)."""
    zero_cov4: NDArray[np.float64]
    """(m, 4, 4) zeros: the polar covariance of exact tracks (read only)."""
    rows: NDArray[np.float64]
    """(m, ``_ROW``) the near vehicles, compacted to the first rows: disc and box (``_ROW``, ``_BOX``)."""
    near: NDArray[np.int64]
    """(m,) the index of each near row among the call's rows."""
    stat: NDArray[np.float64]
    """(7,) the screen's results: [h0 (the command's barrier [m]), near count, rows ignored (non-finite), the
    vehicle bounding h0, command changed (0 / 1), a_T limited by the speed envelope (0 / 1)], then the backup
    that bounded h0 (where the next call's barrier starts: ``_barrier_kernel``)."""
    extent: NDArray[np.float64]
    """(m, J, 4) the box at each sample time: [lo, hi, w, the heading bound's radius] [m] (``core.reach``)."""


class SafetyFilter:
    """Configured once; ``filter(command, own, pos, vel, cov, accel_max) -> (command, status)`` every step.
    ``teammates``: the first rows of every call that are teammates (``SafetySettings.teammate_envelope_residual``,
    ``teammate_horizon``)."""

    def __init__(self, settings: SafetySettings, teammates: int = 0) -> None:
        self.settings = s = settings
        self.teammates = max(int(teammates), 0)
        lo_t, hi_t, n_max = s.box
        self._backups = np.array([[at, an] for an in (-n_max, 0.0, n_max)
                                  for at in (lo_t, 0.0, hi_t)])  # (B, 2) [a_T, a_N]
        axis_t, axis_n = np.linspace(lo_t, hi_t, _GRID), np.linspace(-n_max, n_max, _GRID)
        self._grid = np.array([[at, an] for at in axis_t for an in axis_n])  # (G, 2)
        self._n_first: int = max(int(math.ceil(s.dt / s.sample - 1e-9)), 1)  # sub-steps of the commanded step
        self._n_backup = max(int(math.ceil(s.horizon / s.sample - 1e-9)), 1)
        self._h_first = s.dt / self._n_first
        # times of the samples: the end of the commanded step, then every ``sample`` along the backup
        self._t: NDArray[np.float64] = np.asarray(s.dt + s.sample * np.arange(self._n_backup + 1), dtype=np.float64)
        # the own acceleration's bound in the screen (sqrt(2) x the box's largest: u_max's as before without one)
        own_acc = math.sqrt(2.0) * max(-lo_t, hi_t, n_max)
        self._params = np.array([s.u_max, s.speed_min, s.speed_max, s.dt, s.collision_radius, s.sigma_k,
                                 s.other_accel_max, s.sample, float(self._t[-1]), lo_t, hi_t, n_max, own_acc,
                                 float(self._n_first), self._h_first, float(self._n_backup), float(s.lagged),
                                 0.0 if s.teammate_accel_max is None else s.other_accel_max,
                                 0.0 if s.teammate_envelope_residual is None else float(self.teammates),
                                 0.0 if s.teammate_envelope_residual is None else s.teammate_envelope_residual,
                                 float(self.teammates),
                                 float(self._n_backup if s.teammate_horizon is None else max(int(math.ceil(
                                     s.teammate_horizon / s.sample - 1e-9)), 1))])
        # the lag: its coefficient over the commanded step and over a backup's sample, per axis
        self._lag = np.array([*s.lag_coefficients(s.dt), *s.lag_coefficients(s.sample)])
        self._buffers: dict[int, _Work] = {}
        self._no_lag = np.zeros(2)  # the lag's state without one (read only: the kernels do not write it)

    def teammate_bounds(self, others: int, teammates: int) -> NDArray[np.float64] | None:
        """(others,) the bound of each of a follower's others [m/s^2]: the first ``teammates`` rows (the leader and
        the other followers) at ``teammate_accel_max``, the rest (intruders) at ``other_accel_max``; None without a
        teammate bound (every row at ``other_accel_max``)."""
        s = self.settings
        if s.teammate_accel_max is None:
            return None
        out = np.full(others, s.other_accel_max)
        out[:min(max(teammates, 0), others)] = s.teammate_accel_max
        return out

    def _work(self, m: int) -> _Work:
        """The screen's inputs of defaults and its buffers for m others, made once per m (the kernel overwrites the
        buffers every call; nothing returned refers to them)."""
        if m not in self._buffers:
            self._buffers[m] = _Work(np.full(m, self.settings.other_accel_max), np.zeros((m, 2, 2)),
                                     np.zeros((m, 4, 4)), np.full((m, _ROW), -1.0), np.empty(m, dtype=np.int64),
                                     np.zeros(7), np.zeros((m, self._t.size, 4)))
        return self._buffers[m]

    def filter(self, command: NDArray[np.float64], own: NDArray[np.float64], pos: NDArray[np.float64],
               vel: NDArray[np.float64], cov: NDArray[np.float64],
               accel_max: NDArray[np.float64] | None = None,
               vel_cov: NDArray[np.float64] | None = None,
               flown: NDArray[np.float64] | None = None) -> tuple[NDArray[np.float64], SafetyStatus]:
        """The command to fly and what was done to it.

        ``command`` (2,) [a_T, a_N] [m/s^2] (the NMPC's); ``own`` (2,) [V_F (m/s), gamma_F (rad)]; per other
        vehicle relative position ``pos`` (M, 2) [m], relative velocity ``vel`` (M, 2) [m/s], position
        covariance ``cov`` (M, 2, 2) [m^2], acceleration bound ``accel_max`` (M,) [m/s^2] (None or non-finite:
        ``other_accel_max``), velocity covariance ``vel_cov`` (M, 2, 2) [m^2/s^2] (None: exact; the disc's
        radius grows by k sigma_v t), ``flown`` (2,) [a_T, a_N] [m/s^2] the airframe lag's state, what it flew
        over the last step (None or non-finite: 0; used only with a lag). Never raises on values, never returns a
        non-finite command or one outside the box (the envelope's, else abs(a_i) <= u_max); a_T never drives the
        speed out of [speed_min, speed_max] (nor further out).
        """
        raw = np.ascontiguousarray(command, dtype=np.float64).reshape(2)
        v, gam = float(own[0]), float(own[1])
        if not (math.isfinite(v) and math.isfinite(gam)):
            return self._in_box(raw), SafetyStatus(active=False, infeasible=True, barrier=-math.inf)
        v = min(max(v, 0.0), VEL_CAP_MPS)
        pos = np.ascontiguousarray(pos, dtype=np.float64).reshape(-1, 2)
        m_all = pos.shape[0]
        vel = np.ascontiguousarray(vel, dtype=np.float64).reshape(m_all, 2)
        cov = np.ascontiguousarray(cov, dtype=np.float64).reshape(m_all, 2, 2)
        work = self._work(m_all)
        vcov = work.zero_cov if vel_cov is None else np.ascontiguousarray(vel_cov, dtype=np.float64).reshape(
            m_all, 2, 2)
        acc_in = work.default_acc if accel_max is None else np.ascontiguousarray(accel_max, dtype=np.float64).reshape(
            m_all)
        cmd = np.empty(2)  # returned: its own array every step
        self._flown = self._lag_state(flown)
        _screen_kernel(raw, v, gam, pos, vel, cov, vcov, acc_in, self._params, self._backups, cmd, work.rows,
                       work.near, work.stat, self._lag, self._flown, self._t, work.extent)
        return self._decide(raw, cmd, v, gam, work)

    def filter_tracks(self, command: NDArray[np.float64], own: NDArray[np.float64], states: NDArray[np.float64],
                      cov: NDArray[np.float64] | None, lost: NDArray[np.bool_],
                      flown: NDArray[np.float64] | None = None,
                      accel_max: NDArray[np.float64] | None = None) -> tuple[NDArray[np.float64], SafetyStatus]:
        """``filter`` on the follower's polar tracks, converted as ``relative_tracks`` converts them, in one
        compiled call: the follower's every step (a step that passes the command on costs the solve little).

        ``states`` (M, >= 6) [rho (m), lambda (rad), rho_dot (m/s), lambda_dot (rad/s), V_m (m/s), gamma_m (rad)],
        ``cov`` (M, >= 4, >= 4) their covariance (the first four; None: exact), ``lost`` (M,) the rows not to check
        (tracks lost), ``accel_max`` (M,) each row's acceleration bound [m/s^2] (None: ``other_accel_max``; the
        follower's ``teammate_bounds``). The same command and status as ``filter`` on the other rows, bit for bit,
        except that ``status.vehicle`` is a row of ``states``.
        """
        raw = np.ascontiguousarray(command, dtype=np.float64).reshape(2)
        v, gam = float(own[0]), float(own[1])
        if not (math.isfinite(v) and math.isfinite(gam)):
            return self._in_box(raw), SafetyStatus(active=False, infeasible=True, barrier=-math.inf)
        v = min(max(v, 0.0), VEL_CAP_MPS)
        states = np.ascontiguousarray(states, dtype=np.float64)
        m_all = states.shape[0]
        exact = cov is None
        work = self._work(m_all)
        cmd = np.empty(2)  # returned: its own array every step
        self._flown = self._lag_state(flown)
        _tracks_kernel(raw, v, gam, states, work.zero_cov4 if exact else np.ascontiguousarray(cov, dtype=np.float64),
                       exact, np.ascontiguousarray(lost, dtype=np.bool_),
                       work.default_acc if accel_max is None else np.ascontiguousarray(accel_max, dtype=np.float64),
                       self._params, self._backups, cmd, work.rows, work.near, work.stat, self._lag, self._flown,
                       self._t, work.extent)
        return self._decide(raw, cmd, v, gam, work)

    def _decide(self, raw: NDArray[np.float64], cmd: NDArray[np.float64], v: float, gam: float,
                work: _Work) -> tuple[NDArray[np.float64], SafetyStatus]:
        """After the screen: cmd as it is where it keeps the barrier (or no vehicle is near), else the nearest
        safe one. ``work`` the buffers the screen kernel filled (``_Work.stat``)."""
        h0, near_f, ignored_f, who_f, changed, envelope, _ = work.stat.tolist()
        n_near, ignored = int(near_f), int(ignored_f)
        if n_near == 0:
            return cmd, SafetyStatus(changed > 0.0, False, math.inf, -1, 0, ignored, envelope > 0.0)
        if h0 >= 0.0:
            return cmd, SafetyStatus(changed > 0.0, False, h0, int(who_f), n_near, ignored, envelope > 0.0)
        others = (work.rows[:n_near], work.extent[:n_near])
        out, h, who, infeasible = self._nearest_safe(cmd, v, gam, others)
        return out, SafetyStatus(active=bool(np.any(out != raw)), infeasible=infeasible, barrier=h,
                                 vehicle=int(work.near[who]), near=n_near, ignored=ignored, envelope=envelope > 0.0)

    def _lag_state(self, flown: NDArray[np.float64] | None) -> NDArray[np.float64]:
        """(2,) the lag's state as the kernels take it: finite, within abs(a) <= u_max (zeros without a lag)."""
        s = self.settings
        if flown is None or not s.lagged:
            return self._no_lag
        f = np.nan_to_num(np.asarray(flown, dtype=np.float64).reshape(2), nan=0.0, posinf=0.0, neginf=0.0)
        return np.clip(f, -s.u_max, s.u_max)

    def _in_box(self, cmd: NDArray[np.float64]) -> NDArray[np.float64]:
        """cmd with NaN as 0 and every entry within the box (a_T in [a_T min, a_T max], abs(a_N) <= a_N max; the
        same values if it is)."""
        lo_t, hi_t, n_max = self.settings.box
        return np.array([_clamp(float(cmd[0]), lo_t, hi_t), _clamp(float(cmd[1]), -n_max, n_max)])

    def _rows_in_envelope(self, cands: NDArray[np.float64], v: float) -> NDArray[np.float64]:
        """cands (C, 2) with a_T limited so that one step does not take the speed v out of the envelope (or
        further out); a new array."""
        s = self.settings
        out = cands.copy()
        out[:, 0] = np.clip(out[:, 0], (min(s.speed_min, v) - v) / s.dt, (max(s.speed_max, v) - v) / s.dt)
        return out

    def _nearest_safe(self, cmd: NDArray[np.float64], v: float, gam: float,
                      others: tuple[NDArray[np.float64], ...]) -> tuple[
            NDArray[np.float64], float, int, bool]:
        """The refused command's nearest safe one: (command, its h, bounding vehicle, infeasible)."""
        grid = self._rows_in_envelope(self._grid, v)
        h, who, kept = self._barrier(grid, v, gam, others)
        safe = h >= 0.0
        if not safe.any() and self.settings.best_effort == "command":  # the command itself, in the envelope
            h1, who1, _ = self._barrier(cmd[None], v, gam, others)
            return cmd.copy(), float(h1[0]), int(who1[0]), True
        if not safe.any():  # best effort: clear for the longest time, then the largest barrier
            best = int(np.lexsort((-dist_to(grid, cmd), h, kept))[-1])
            return grid[best].copy(), float(h[best]), int(who[best]), True
        dist = dist_to(grid, cmd)
        best = int(np.argmin(np.where(safe, dist, np.inf)))
        lo, hi = 0.0, 1.0  # the segment cmd + f (grid[best] - cmd): unsafe at lo, safe at hi
        out, h_out, who_out = grid[best].copy(), float(h[best]), int(who[best])
        for _ in range(2):
            f = np.linspace(lo, hi, _SEGMENT + 1)[1:-1]
            seg = self._rows_in_envelope(cmd[None] + f[:, None] * (grid[best] - cmd)[None], v)
            hs, ws, _ = self._barrier(seg, v, gam, others)
            ok = np.flatnonzero(hs >= 0.0)
            if ok.size == 0:
                break
            i = int(ok[0])
            hi, lo = float(f[i]), float(f[i - 1]) if i > 0 else lo
            out, h_out, who_out = seg[i].copy(), float(hs[i]), int(ws[i])
        return self._in_box(out), h_out, who_out, False

    def _barrier(self, cands: NDArray[np.float64], v: float, gam: float,
                 others: tuple[NDArray[np.float64], ...]) -> tuple[
            NDArray[np.float64], NDArray[np.int64], NDArray[np.int64]]:
        """For each candidate command (C, 2): h (C,) [m], which of ``others`` (the near rows and their extents,
        ``_Work``) bounds it (C,), and how many samples (C,) its backup keeps clear before the first violation (J:
        all). The backup chosen is the one clear longest, then with the largest h: h >= 0 exactly when some backup
        keeps every sample clear."""
        s = self.settings
        rows, extent = others
        n = cands.shape[0]
        h, who, kept = np.empty(n), np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64)
        _barrier_kernel(np.ascontiguousarray(cands), float(v), float(gam), self._backups, self._n_first,
                        self._h_first, self._n_backup, s.sample, min(s.speed_min, v), max(s.speed_max, v),
                        rows, h, who, kept, self._lag, self._flown, s.lagged, extent, 0)
        return h, who, kept


@njit(cache=True)
def _sigma_max(c00: float, c01: float, c10: float, c11: float, cap: float) -> float:
    """Square root of the largest eigenvalue of a (2, 2) covariance; ``cap`` if not finite, at most cap."""
    b = 0.5 * (c01 + c10)
    lam = 0.5 * (c00 + c11) + math.sqrt(0.25 * (c00 - c11) ** 2 + b * b)
    sig = math.sqrt(max(lam, 0.0))
    return min(sig, cap) if math.isfinite(sig) else cap


@njit(cache=True)
def _command_in_envelope(raw: NDArray[np.float64], v: float, prm: NDArray[np.float64],
                         cmd: NDArray[np.float64]) -> float:
    """raw into cmd, NaN as 0, in the box and a_T in the speed envelope (a value already in them copied as it is);
    returns a_T as boxed, before the speed envelope."""
    box_lo, box_hi = (prm[9], -prm[11]), (prm[10], prm[11])
    for i in range(2):
        x, lo_i, hi_i = raw[i], box_lo[i], box_hi[i]
        cmd[i] = 0.0 if math.isnan(x) else (hi_i if x > hi_i else (lo_i if x < lo_i else x))
    boxed_t: float = cmd[0]
    lo, hi = (min(prm[1], v) - v) / prm[3], (max(prm[2], v) - v) / prm[3]
    if not lo <= cmd[0] <= hi:
        cmd[0] = min(max(cmd[0], lo), hi)
    return boxed_t


@njit(cache=True)
def _disc_row(px: float, py: float, qx: float, qy: float, pc: NDArray[np.float64],  # noqa: PLR0913 - a kernel
              vc: NDArray[np.float64], a: float, v: float, cg: float, sg: float, prm: NDArray[np.float64], m: int,
              n: int, rows: NDArray[np.float64], near: NDArray[np.int64], times: NDArray[np.float64],
              extent: NDArray[np.float64]) -> int:
    """Vehicle m's disc from its relative position, velocity, their (2, 2) covariances pc, vc and its acceleration
    bound, made finite and screened: -1 ignored (a non-finite position or velocity), 0 too far to matter, 1 near
    (written to rows[n] and extent[n], and m to near[n]; a teammate's box in the envelope at ``times`` (J,) when
    m < prm[18], ``_box_row``)."""
    if not (math.isfinite(px) and math.isfinite(py) and math.isfinite(qx) and math.isfinite(qy)):
        return -1
    sig = _sigma_max(pc[0, 0], pc[0, 1], pc[1, 0], pc[1, 1], SIGMA_CAP_M)
    grow = prm[5] * _sigma_max(vc[0, 0], vc[0, 1], vc[1, 0], vc[1, 1], SIGMA_V_CAP_MPS)
    v_hi, r_c, k, a_def, sample, t_end, own_acc = prm[2], prm[4], prm[5], prm[6], prm[7], prm[8], prm[12]
    a = min(max(a, 0.0), 100.0) if math.isfinite(a) else a_def
    # with a teammate bound: over the commanded step (dt) the vehicle may still fly prm[17] (other_accel_max), and
    # the speed it gains there stays: for t >= dt, a1 dt^2 / 2 + a1 dt (t - dt) + a (t - dt)^2 / 2 = a t^2 / 2 +
    # (a1 - a) dt t - (a1 - a) dt^2 / 2 (the disc at the step's end as at a1; 0 without a teammate bound: bit for bit)
    first = max(prm[17] - a, 0.0) * prm[3]
    grow = grow + first
    px, py = min(max(px, -POS_CAP_M), POS_CAP_M), min(max(py, -POS_CAP_M), POS_CAP_M)
    ox = min(max(qx, -VEL_CAP_MPS), VEL_CAP_MPS) + v * cg
    oy = min(max(qy, -VEL_CAP_MPS), VEL_CAP_MPS) + v * sg
    r = r_c + k * sig - 0.5 * first * prm[3]
    closing = math.hypot(ox, oy) + max(v, v_hi) + a * t_end + grow  # the dip between two samples
    r = r + (closing * sample) ** 2 / (8.0 * max(r, 1.0))
    reach = ((min(math.hypot(qx, qy), VEL_CAP_MPS) + grow) * t_end
             + 0.5 * (a + own_acc) * t_end * t_end)
    if math.hypot(px, py) - r > reach:
        return 0
    row = rows[n]
    row[0], row[1], row[2], row[3] = px, py, ox, oy
    row[_RADIUS], row[_ACC], row[_GROWTH], near[n] = r, a, grow, m
    row[_HEADING] = -1.0
    row[_LAST] = prm[21] if m < prm[20] else prm[15]  # its horizon: the last backup sample checked
    if m < prm[18]:
        _box_row(ox, oy, r + 0.5 * first * prm[3], grow - first, prm, times, row[_BOX:], extent[n])
    return 1


@njit(cache=True)
def _box_row(ox: float, oy: float, r: float, grow: float, prm: NDArray[np.float64],  # noqa: PLR0913 - a kernel
             times: NDArray[np.float64], box: NDArray[np.float64], extent: NDArray[np.float64]) -> None:
    """A teammate's box in the envelope (``core.reach``) into box[0:5] and extent (J, 4), from its velocity (ox, oy)
    [m/s] known within ``grow`` = k sigma_v [m/s] and the radius r [m] its position's k sigma and R_c give. The box
    is taken in the estimated heading's frame for a speed within +-grow; the true heading is within eps = asin(grow
    / V) of it, so every point of the box may be turned by eps: the radius grows by eps times the box's farthest
    point. Without a heading (grow >= V) there is no box (box[4] = -1)."""
    speed = math.hypot(ox, oy)
    if not grow < speed:
        return
    eps = math.asin(grow / speed)
    box_extents(speed - grow, speed + grow, times, prm[9], prm[10], prm[11], prm[19], extent[:, :3])
    for j in range(times.shape[0]):
        extent[j, 3] = eps * math.hypot(max(-extent[j, 0], extent[j, 1]), extent[j, 2])
    box[0], box[1], box[2], box[3], box[4] = ox / speed, oy / speed, r, grow, eps


@njit(cache=True)
def _screen_end(raw: NDArray[np.float64], cmd: NDArray[np.float64], boxed_t: float,  # noqa: PLR0913 - a kernel
                v: float, gam: float, n: int, ignored: int, prm: NDArray[np.float64], backups: NDArray[np.float64],
                rows: NDArray[np.float64], near: NDArray[np.int64], stat: NDArray[np.float64],
                lag: NDArray[np.float64], flown: NDArray[np.float64], extent: NDArray[np.float64]) -> None:
    """The barrier of cmd against the n near vehicles and the screen's counts, into stat (``_Work.stat``)."""
    stat[1], stat[2] = n, ignored
    # made finite, boxed or kept in the speed envelope (NaN != NaN); a_T limited by the speed envelope
    stat[4] = 1.0 if cmd[0] != raw[0] or cmd[1] != raw[1] else 0.0
    stat[5] = 1.0 if cmd[0] != boxed_t else 0.0
    if prm[21] < prm[15]:  # a shorter teammate horizon holds only while no other vehicle is near: evading one
        for i in range(n):  # may mean turning towards a teammate, which is then checked over the whole backup
            if near[i] >= prm[20]:
                rows[:n, _LAST] = prm[15]
                break
    stat[0], stat[3] = math.inf, -1.0
    if n > 0:
        h, who, kept = np.empty(1), np.empty(1, dtype=np.int64), np.empty(1, dtype=np.int64)
        best = _barrier_kernel(cmd.reshape(1, 2), v, gam, backups, int(prm[13]), prm[14], int(prm[15]), prm[7],
                               min(prm[1], v), max(prm[2], v), rows[:n], h, who, kept, lag, flown, prm[16] > 0.0,
                               extent[:n], int(stat[6]))
        stat[0], stat[3], stat[6] = h[0], near[who[0]], best


@njit(cache=True)
def _screen_kernel(raw: NDArray[np.float64], v: float, gam: float,  # noqa: PLR0913 - a kernel
                   pos: NDArray[np.float64], vel: NDArray[np.float64], cov: NDArray[np.float64],
                   vcov: NDArray[np.float64], acc_in: NDArray[np.float64], prm: NDArray[np.float64],
                   backups: NDArray[np.float64], cmd: NDArray[np.float64], rows: NDArray[np.float64],
                   near: NDArray[np.int64], stat: NDArray[np.float64], lag: NDArray[np.float64],
                   flown: NDArray[np.float64], times: NDArray[np.float64], extent: NDArray[np.float64]) -> None:
    """The command in the box and the envelope (into cmd), the others made finite and screened (the near ones
    compacted to the first rows of rows and extent; their indices in near), and the barrier of cmd against them:
    into stat [h0, near count, rows ignored (non-finite), the vehicle bounding h0, command changed, a_T limited by
    the speed envelope] (``_Work``)."""
    boxed_t = _command_in_envelope(raw, v, prm, cmd)
    cg, sg = math.cos(gam), math.sin(gam)
    n, ignored = 0, 0
    for m in range(pos.shape[0]):
        row = _disc_row(pos[m, 0], pos[m, 1], vel[m, 0], vel[m, 1], cov[m], vcov[m], acc_in[m], v, cg, sg, prm, m,
                        n, rows, near, times, extent)
        ignored, n = ignored + (row < 0), n + (row > 0)
    _screen_end(raw, cmd, boxed_t, v, gam, n, ignored, prm, backups, rows, near, stat, lag, flown, extent)


@njit(cache=True)
def _tracks_kernel(raw: NDArray[np.float64], v: float, gam: float,  # noqa: PLR0913 - a kernel
                   states: NDArray[np.float64], cov: NDArray[np.float64], exact: bool, lost: NDArray[np.bool_],
                   acc_in: NDArray[np.float64], prm: NDArray[np.float64], backups: NDArray[np.float64],
                   cmd: NDArray[np.float64], rows: NDArray[np.float64], near: NDArray[np.int64],
                   stat: NDArray[np.float64], lag: NDArray[np.float64], flown: NDArray[np.float64],
                   times: NDArray[np.float64], extent: NDArray[np.float64]) -> None:
    """``_screen_kernel`` on the rows of ``states`` not lost, converted as ``relative_tracks`` converts them (the same
    arithmetic, ``_relative_row``); the vehicle indices (stat[3], near) are rows of ``states``."""
    boxed_t = _command_in_envelope(raw, v, prm, cmd)
    cg, sg = math.cos(gam), math.sin(gam)
    jp, jv, pc, vc = np.zeros((2, 4)), np.zeros((2, 4)), np.zeros((2, 2)), np.zeros((2, 2))
    n, ignored = 0, 0
    for m in range(states.shape[0]):
        if lost[m]:
            continue
        px, py, qx, qy = _relative_row(states[m, 0], states[m, 1], states[m, 2], states[m, 3], states[m, 4],
                                       states[m, 5], v, gam, cov, m, exact, jp, jv, pc, vc)
        row = _disc_row(px, py, qx, qy, pc, vc, acc_in[m], v, cg, sg, prm, m, n, rows, near, times, extent)
        ignored, n = ignored + (row < 0), n + (row > 0)
    _screen_end(raw, cmd, boxed_t, v, gam, n, ignored, prm, backups, rows, near, stat, lag, flown, extent)


@njit(cache=True)
def _advance(x: float, y: float, sp: float, g: float, a_t: float, a_n: float, h: float, lo: float,  # noqa: PLR0913
             hi: float, gm0: float, cs0: tuple[float, float]) -> tuple[
        float, float, float, float, float, tuple[float, float]]:
    """One midpoint step of the point mass [X, Y, V, gamma] under [a_T, a_N] for h [s], V held in [lo, hi]; returns
    the new state, its midpoint heading and that heading's (cos, sin). gm0 and cs0 are the last step's: kept where
    the heading did not change (a straight backup's every step; NaN: none)."""
    sp1 = min(max(sp + a_t * h, lo), hi)
    vm = 0.5 * (sp + sp1)
    g1 = g + a_n / max(vm, 1.0) * h
    gm = 0.5 * (g + g1)
    cs = cs0 if gm == gm0 else (math.cos(gm), math.sin(gm))
    return x + vm * cs[0] * h, y + vm * cs[1] * h, sp1, g1, gm, cs


@njit(cache=True)
def _box_gap(cx: float, cy: float, t: float, row: NDArray[np.float64], ext: NDArray[np.float64]) -> float:
    """Distance [m] from the point (cx, cy) (relative to the straight-line centre at t) to the box ext [lo, hi, w,
    heading radius] in the frame of the row's box (``_BOX``: e_x, e_y), less its radius + growth t + ext[3]."""
    ex, ey = row[_BOX], row[_BOX + 1]
    along, across = cx * ex + cy * ey, cy * ex - cx * ey
    da = max(ext[0] - along, along - ext[1], 0.0)
    dc = max(abs(across) - ext[2], 0.0)
    return float(math.hypot(da, dc) - (row[_BOX + 2] + row[_BOX + 3] * t + ext[3]))


@njit(cache=True)
def _barrier_kernel(cands: NDArray[np.float64], v: float, gam: float,  # noqa: PLR0913 - a kernel
                    backups: NDArray[np.float64], n_first: int, h_first: float, n_backup: int, sample: float,
                    lo: float, hi: float, rows: NDArray[np.float64], out_h: NDArray[np.float64],
                    out_who: NDArray[np.int64], out_kept: NDArray[np.int64], lag: NDArray[np.float64],
                    flown: NDArray[np.float64], lagged: bool, extent: NDArray[np.float64], first: int) -> int:
    """``SafetyFilter._barrier`` in scalar loops: each candidate held for dt, then each backup; the gap to
    every other's disc (a row of ``rows``: centre p + v t, radius + growth t + acc t^2 / 2) at t = dt + j sample,
    j = 0 .. its last sample (``_LAST``), for a teammate with a box (heading bound >= 0) the larger of that and
    the gap to its box (``_box_gap``): the vehicle is in both.
    ``lagged``: the airframe flies each command through its lag from ``flown`` [a_T, a_N], over the commanded
    step a = lag[0:2] (flown' = a flown + (1 - a) command, held over the step), over each sample lag[2:4].
    The backups are tried from ``first`` on, each candidate's from the best of the one before; returns the last
    candidate's best backup (a hint for the next call: the results do not depend on it)."""
    n_o = rows.shape[0]
    dt = h_first * n_first
    for c in range(cands.shape[0]):
        x0, y0, sp0, g0 = 0.0, 0.0, v, gam
        ft, fn = cands[c, 0], cands[c, 1]
        if lagged:
            ft = lag[0] * flown[0] + (1.0 - lag[0]) * cands[c, 0]
            fn = lag[1] * flown[1] + (1.0 - lag[1]) * cands[c, 1]
        for _ in range(n_first):
            x0, y0, sp0, g0, _, _ = _advance(x0, y0, sp0, g0, ft, fn, h_first, lo, hi, math.nan, (1.0, 0.0))
        n_b = backups.shape[0]
        best_kept, best_h, best_who, best_b = -1, -math.inf, 0, n_b
        for i in range(n_b):  # from the last best backup on: the others are then mostly left early
            b = (first + i) % n_b
            x, y, sp, g = x0, y0, sp0, g0
            bt, bn = ft, fn
            worst, who, kept = math.inf, 0, n_backup + 1
            gm, cs = math.nan, (1.0, 0.0)  # the last heading's cosine and sine (a straight backup keeps it)
            for j in range(n_backup + 1):
                if j > 0:
                    if lagged:
                        bt = lag[2] * bt + (1.0 - lag[2]) * backups[b, 0]
                        bn = lag[3] * bn + (1.0 - lag[3]) * backups[b, 1]
                    else:
                        bt, bn = backups[b, 0], backups[b, 1]
                    x, y, sp, g, gm, cs = _advance(x, y, sp, g, bt, bn, sample, lo, hi, gm, cs)
                t = dt + j * sample
                for m in range(n_o):
                    row = rows[m]
                    if j > row[_LAST]:  # beyond this vehicle's horizon (a teammate's)
                        continue
                    cx, cy = x - row[0] - row[2] * t, y - row[1] - row[3] * t
                    gap = math.hypot(cx, cy) - (row[_RADIUS] + row[_GROWTH] * t + 0.5 * row[_ACC] * t * t)
                    if row[_HEADING] >= 0.0:
                        gap = max(gap, _box_gap(cx, cy, t, row, extent[m, j]))
                    if math.isnan(gap):  # counts as a violation
                        gap = -math.inf
                    if gap < 0.0 and kept > j:
                        kept = j
                    if gap < worst:
                        worst, who = gap, m
                # kept and worst only fall: a backup that can no longer beat the best so far is left (the same
                # best, its h and who, as flying it to its end)
                if kept < best_kept or (kept == best_kept and (worst < best_h or (worst == best_h and b > best_b))):
                    break
            # the best is the largest (kept, worst), the lowest index among equals: whatever the order they came in
            if kept > best_kept or (kept == best_kept and (worst > best_h or (worst == best_h and b < best_b))):
                best_kept, best_h, best_who, best_b = kept, worst, who, b
        out_h[c] = best_h if best_kept > n_backup or best_h < 0.0 else -math.inf
        out_who[c] = best_who
        out_kept[c] = best_kept
        first = best_b
    return first


def safety_parts(s: SolverSettings, others: int, teammates: int) -> tuple[SafetyFilter, NDArray[np.float64] | None,
                                                                         TeammateMonitor | None]:
    """The filter of a vehicle flying with the controller's settings ``s`` (its ``safety_*`` keys, its envelope and
    lag) against ``others`` tracked vehicles, the first ``teammates`` of them teammates: the filter, the (others,)
    static bounds (``SafetyFilter.teammate_bounds``: None without a teammate bound) and the monitor that raises a
    teammate seen flying harder (None without a teammate bound). A follower's and the leader's (core.leader_guard)."""
    filt = SafetyFilter(SafetySettings(
        collision_radius=s.collision_radius, u_max=s.u_max, speed_min=s.speed_min, speed_max=s.speed_max,
        dt=s.dt, horizon=s.safety_horizon, sigma_k=s.safety_sigma_k, other_accel_max=s.safety_other_accel_max,
        teammate_accel_max=s.safety_teammate_accel_max,
        a_t_min=s.a_t_min, a_t_max=s.a_t_max, a_n_max=s.a_n_max, lag_t=s.airframe_lag_t, lag_n=s.airframe_lag_n,
        teammate_envelope_residual=s.safety_teammate_envelope_residual,
        teammate_horizon=s.safety_teammate_horizon, best_effort=s.safety_best_effort), teammates)
    bounds = filt.teammate_bounds(others, teammates)
    team = s.safety_teammate_accel_max
    monitor = None if bounds is None or team is None else TeammateMonitor(
        bounds, team, s.safety_other_accel_max, s.safety_horizon,
        int(math.ceil((s.dt + s.safety_horizon) / s.dt - 1e-9)) + 1, s.safety_teammate_maneuver_probability)
    return filt, bounds, monitor
