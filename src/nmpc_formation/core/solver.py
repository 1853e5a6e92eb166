"""NMPCF solver (paper Sec. 2.2-2.3): configured once, ``solve(problem) -> SolveResult``, shifted warm start."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from . import kernels as K
from .lbfgs import solve_lbfgs
from .offset_free import slot_reference

__all__ = ["SolverSettings", "Problem", "SolveResult", "NmpcSolver", "STATUS_NAMES"]

Method = Literal["gradient", "bb", "lbfgs"]
STATUS_NAMES = {K.STATUS_CONVERGED: "converged", K.STATUS_MAX_ITER: "max_iterations",
                K.STATUS_STEP_TOO_SMALL: "step_too_small"}
METHOD_LBFGS = 2
_METHODS = {"gradient": K.METHOD_GRADIENT, "bb": K.METHOD_BB, "lbfgs": METHOD_LBFGS}


@dataclass(frozen=True)
class SolverSettings:
    """Controller settings; defaults are the ones the paper reproduction uses."""

    dt: float = 0.1
    """Sampling time Delta T [s] (Eq. 12)."""
    horizon: int = 50
    """Prediction horizon N [steps]."""
    u_max: float = 2.0 * 9.81
    """Input bound |u_i| <= u_max [m/s^2] (Eq. 17, 21-22)."""
    a_t_min: float | None = None
    """The airframe's envelope (ours, issue 26): lower bound of the tangential command a_T [m/s^2], in
    [-u_max, 0); None: -u_max (Eq. 21-22 as the paper has it)."""
    a_t_max: float | None = None
    """Upper bound of a_T [m/s^2], in (0, u_max]; None: u_max."""
    a_n_max: float | None = None
    """Bound of abs(a_N) [m/s^2] (symmetric: a turn either way), in (0, u_max]; None: u_max."""
    p0_diag: tuple[float, float] = (1.0, 5000.0)
    """Terminal weight P0 = rho_d * diag(p0_diag) (Table 3)."""
    collision_radius: float = 30.0
    """R_c [m] (Eq. 18): the closed loop must never come closer than this."""
    collision_buffer: float = 5.0
    """Extra radius the penalty acts at beyond R_c [m] (ours): the penalty is soft, so a vehicle pressed by
    it settles a little inside the radius it penalises; the buffer keeps that inside the buffer, not R_c."""
    closing_margin: float = 0.0
    """Reaction time [s] (ours, off by default): the radius around another vehicle grows by this times its
    closing speed max(0, -rho_dot) [m/s]. 0.3 s kept a noisy head-on pair 10 m further apart, but over 76
    seeds of the four-follower scenario it let 3 runs below R_c where the squeeze of three followers left no
    room (ROBUSTNESS.md), so it is not the default."""
    mu: float = 1.0e4
    """Collision penalty weight mu_j (Eq. 19), the same for every vehicle [1/m^2 cost units]."""
    tol: float = 1.0e-7
    """Stop when the accepted decrease dJ <= tol * (1 + |J|)."""
    max_iter: int = 200
    """Iteration cap (accepted steps) per solve."""
    method: Method = "lbfgs"
    """'gradient': the paper's plain gradient iteration; 'bb': Barzilai-Borwein step size; 'lbfgs': projected
    L-BFGS on the same adjoint gradient (``lbfgs.py``)."""
    speed_min: float = 15.0
    """Lower end of the follower's speed envelope [m/s] (not in the paper: a fixed wing cannot hover)."""
    speed_max: float = 60.0
    """Upper end of the follower's speed envelope [m/s]."""
    mu_speed: float = 1.0e4
    """Weight of the speed-envelope penalty mu_v (V outside the envelope)^2, per predicted state."""
    safety_filter: bool = False
    """Fly every command through the safety filter (``core.safety_filter``, docs/safety_filter.md): the
    smallest change that keeps a backup manoeuvre clear of every tracked vehicle's reachable set. Off by
    default: it does not act in the paper's scenario (Table 4), but it does in four_followers.yaml's swap,
    where tests pin the flights without it (docs/safety_filter.md, Default)."""
    safety_horizon: float = 1.5
    """The filter's backup horizon T_b [s]: a backup must keep R_c for this long whatever the others do."""
    safety_sigma_k: float = 3.0
    """The filter's radius grows by this many sigma of each track's position estimate."""
    safety_other_accel_max: float = 2.0 * 9.81
    """Acceleration bound the filter assumes for every other vehicle [m/s^2] (2 g: unknown)."""
    safety_teammate_accel_max: float | None = None
    """The bound the filter assumes for a teammate (the leader, another follower) from the end of the commanded
    step on [m/s^2] (None: ``safety_other_accel_max``); over the commanded step it keeps ``safety_other_accel_max``."""
    safety_teammate_envelope_residual: float | None = None
    """With a number r [m/s^2]: the filter also bounds a teammate by the team's envelope (this box: ``a_t_min`` ..
    ``a_t_max``, abs(a_N) <= ``a_n_max``, else u_max) as a fixed wing flies it, off it by at most r
    (``core.reach``'s box), besides the disc. None: the disc alone."""
    safety_best_effort: str = "longest_clear"
    """What the filter flies where no command keeps its barrier: 'longest_clear' (the worst case's longest-clear
    backup) or 'command' (the NMPC's command, in the envelope)."""
    safety_teammate_horizon: float | None = None
    """How long [s] the filter's backups must keep a teammate outside R_c while no other vehicle is near, at most
    ``safety_horizon`` (None: ``safety_horizon``, as every other vehicle; with another near, all over it)."""
    safety_teammate_maneuver_probability: float | None = None
    """With a teammate bound: a teammate whose track's IMM puts more than this probability on its manoeuvring model
    gets ``safety_other_accel_max`` back too (core.teammate_monitor; None: its estimate and intent only)."""
    offset_free: bool = False
    """Offset-free slot tracking (ours, issue 26 item 4; ``core.offset_free``, docs/offset_free.md): Eq. 16's
    control cost on the deviation from the input that holds the slot along the leader's predicted path instead of
    on the input itself. Off: the paper's formulation (Table 4)."""
    terminal_braking_weight: float = 0.0
    """Weight w of the braking-aware terminal speed term (ours, docs/offset_free.md), times rho_d as P0: at the
    horizon's end, the follower's speed excess over the slot's beyond what it can still shed at the envelope's
    a_t_min within its along-track distance to the slot. 0: off."""
    airframe_lag_t: float = 0.0
    """Time constant [s] of a first-order lag between the commanded and the flown a_T in the prediction (ours, issue
    26: an airframe's inner loop, identified from its step response; docs/jsbsim.md). 0 (with airframe_lag_n 0):
    none, the paper's point mass. Not with command_delay."""
    airframe_lag_n: float = 0.0
    """The same for a_N [s] (a fixed wing rolls into a turn: 0.7 s for the J3Cub)."""
    command_delay: float = 0.0
    """The airframe's response to a command as a pure delay [s] in the prediction (ours, docs/offset_free.md): the
    input flown at step i is the one commanded round(command_delay / dt) steps earlier. 0: none (the paper's)."""
    v_min: float = 1.0
    """Speed floor in the gamma-rate denominators of the prediction [m/s] (numerical guard)."""
    rho_min: float = 1.0
    """Range floor in the lambda-rate denominator of the prediction [m] (numerical guard)."""

    @property
    def lagged(self) -> bool:
        """Whether the prediction flies the commands through an airframe lag (``airframe_lag_t/n``)."""
        return self.airframe_lag_t > 0.0 or self.airframe_lag_n > 0.0

    @property
    def envelope(self) -> tuple[float, float, float, float]:
        """(a_T min, a_T max, a_N min, a_N max) [m/s^2]: the box the solver projects onto (Eq. 21-22 per
        axis) and the simulator checks commands against; +-u_max on an axis whose bound is None."""
        u = self.u_max
        lo_t = -u if self.a_t_min is None else self.a_t_min
        hi_t = u if self.a_t_max is None else self.a_t_max
        n = u if self.a_n_max is None else self.a_n_max
        return (lo_t, hi_t, -n, n)

    def __post_init__(self) -> None:
        checks = [
            (self.dt > 0, "dt", self.dt, "> 0 s"),
            (self.horizon >= 1, "horizon", self.horizon, "an integer >= 1"),
            (self.u_max > 0, "u_max", self.u_max, "> 0 m/s^2"),
            (self.a_t_min is None or -self.u_max <= self.a_t_min < 0, "a_t_min", self.a_t_min,
             f"in [-u_max, 0) = [{-self.u_max:.4g}, 0) m/s^2, or None"),
            (self.a_t_max is None or 0 < self.a_t_max <= self.u_max, "a_t_max", self.a_t_max,
             f"in (0, u_max] = (0, {self.u_max:.4g}] m/s^2, or None"),
            (self.a_n_max is None or 0 < self.a_n_max <= self.u_max, "a_n_max", self.a_n_max,
             f"in (0, u_max] = (0, {self.u_max:.4g}] m/s^2, or None"),
            (all(w >= 0 for w in self.p0_diag) and len(self.p0_diag) == 2, "p0_diag", self.p0_diag,
             "two weights >= 0"),
            (self.collision_radius >= 0, "collision_radius", self.collision_radius, ">= 0 m"),
            (self.collision_buffer >= 0, "collision_buffer", self.collision_buffer, ">= 0 m"),
            (0 <= self.closing_margin < math.inf, "closing_margin", self.closing_margin, "finite, >= 0 s"),
            (self.mu >= 0, "mu", self.mu, ">= 0"),
            (0 <= self.airframe_lag_t <= 10 and 0 <= self.airframe_lag_n <= 10, "airframe_lag_t/airframe_lag_n",
             (self.airframe_lag_t, self.airframe_lag_n), "in [0, 10] s"),
            (not (self.lagged and self.command_delay > 0.0), "command_delay", self.command_delay,
             "0 with an airframe lag (airframe_lag_t/n: one model of the airframe's response)"),
            (0 <= self.command_delay <= 5.0 and round(self.command_delay / self.dt) < self.horizon, "command_delay",
             self.command_delay, "in [0, 5] s and shorter than the horizon"),
            (0 <= self.terminal_braking_weight < math.inf, "terminal_braking_weight", self.terminal_braking_weight,
             "finite, >= 0"),
            (0 <= self.speed_min < self.speed_max, "speed_min/speed_max", (self.speed_min, self.speed_max),
             "0 <= speed_min < speed_max (m/s)"),
            (self.mu_speed >= 0, "mu_speed", self.mu_speed, ">= 0"),
            (self.tol > 0, "tol", self.tol, "> 0"),
            (self.max_iter >= 1, "max_iter", self.max_iter, "an integer >= 1"),
            (self.method in _METHODS, "method", self.method, f"one of {sorted(_METHODS)}"),
            (0 < self.safety_horizon <= 60, "safety_horizon", self.safety_horizon, "in (0, 60] s"),
            (0 <= self.safety_sigma_k <= 10, "safety_sigma_k", self.safety_sigma_k, "in [0, 10]"),
            (0 <= self.safety_other_accel_max <= 100, "safety_other_accel_max", self.safety_other_accel_max,
             "in [0, 100] m/s^2"),
        ]
        for ok, key, value, allowed in checks:
            if not ok:
                msg = f"solver setting '{key}' = {value!r}: must be {allowed}"
                raise ValueError(msg)


@dataclass
class Problem:
    """One NMPCF instance at time k (Eq. 15): initial prediction state, others' accelerations, slot."""

    own: NDArray[np.float64]
    """(2,) [V_F (m/s), gamma_F (rad)]."""
    others: NDArray[np.float64]
    """(M, 6) [rho, lambda, rho_dot, lambda_dot, V, gamma] per other vehicle; row 0 is the leader."""
    accel: NDArray[np.float64]
    """(N, M, 2) tangential/normal acceleration of each other vehicle over the horizon [m/s^2]."""
    rho_d: float
    """Desired range to the leader [m] (Eq. 14)."""
    theta_d: float
    """Desired theta = gamma_L - lambda [rad] (Eq. 14)."""
    track: bool = True
    """False when the leader is lost: no terminal cost (the follower holds speed and heading, avoids others)."""
    margin: NDArray[np.float64] | None = None
    """(M,) extra collision radius per other vehicle [m] (its track's uncertainty), on top of R_c + buffer."""
    flown: NDArray[np.float64] | None = None
    """(2,) [a_T, a_N] the airframe flies at the start [m/s^2] (the airframe lag's state; None: zero)."""
    past_inputs: NDArray[np.float64] | None = None
    """(d, 2) the commands already sent that the airframe flies over the first d steps (settings' command_delay;
    oldest first), None: zeros."""

    def radii(self, settings: SolverSettings) -> NDArray[np.float64]:
        """(M,) radius the collision penalty acts at for each other vehicle [m]: R_c + buffer + closing margin
        (reaction time x closing speed) + the track's own margin."""
        m = self.others.shape[0]
        base = settings.collision_radius + settings.collision_buffer + settings.closing_margin * np.maximum(
            -np.asarray(self.others, dtype=np.float64)[:, 2], 0.0)
        if self.margin is None:
            return base
        margin = np.asarray(self.margin, dtype=np.float64)
        if margin.shape != (m,) or not all(0.0 <= x < math.inf for x in margin.tolist()):  # NaN fails both
            msg = f"problem margin {margin!r} must be (M={m},) finite values >= 0 m"
            raise ValueError(msg)
        return base + margin


@dataclass
class SolveResult:
    """Outcome of one solve: cost, the optimal input sequence, predicted states, effort, status."""

    cost: float
    inputs: NDArray[np.float64]
    """(N, 2) optimal [a_FT, a_FN] [m/s^2]; inputs[0] is applied."""
    own_states: NDArray[np.float64]
    """(N+1, 2) predicted [V_F, gamma_F]."""
    other_states: NDArray[np.float64]
    """(N+1, M, 6) predicted relative states of the other vehicles."""
    iterations: int
    status: str
    solve_time_s: float
    params: NDArray[np.float64] = field(repr=False)

    @property
    def success(self) -> bool:
        return self.status == "converged"


class NmpcSolver:
    """NMPCF solver for one follower: holds settings and the warm start between calls."""

    def __init__(self, settings: SolverSettings) -> None:
        self.settings = settings
        self._warm: NDArray[np.float64] | None = None

    def reset(self) -> None:
        """Forget the warm start (next solve starts from u = 0)."""
        self._warm = None

    def params_for(self, problem: Problem) -> NDArray[np.float64]:
        """Parameter vector of the kernels, with Table 3's variable weights for this rho(k)."""
        s = self.settings
        rho_k = float(problem.others[0, 0]) if problem.track else problem.rho_d
        r = rho_k * rho_k / problem.rho_d  # R = rho(k)/rho_d * diag(rho(k), rho(k))
        p = np.zeros(K.N_PARAMS)
        p[K.P_DT] = s.dt
        p[K.P_RHO_D] = problem.rho_d
        p[K.P_THETA_D] = problem.theta_d
        p[K.P_W_RHO] = problem.rho_d * s.p0_diag[0] if problem.track else 0.0
        p[K.P_W_THETA] = problem.rho_d * s.p0_diag[1] if problem.track else 0.0
        p[K.P_R1] = r
        p[K.P_R2] = r
        p[K.P_MU] = s.mu
        p[K.P_RC] = s.collision_radius + s.collision_buffer  # where the penalty starts, before track margins
        p[K.P_UMAX] = s.u_max
        p[K.P_UT_LO], p[K.P_UT_HI], p[K.P_UN_LO], p[K.P_UN_HI] = s.envelope
        p[K.P_VMIN] = s.v_min
        p[K.P_RHOMIN] = s.rho_min
        p[K.P_V_LO] = s.speed_min
        p[K.P_V_HI] = s.speed_max
        p[K.P_MU_V] = s.mu_speed
        slot = (s.offset_free or s.terminal_braking_weight > 0.0) and problem.track
        if slot or s.command_delay > 0.0:
            p = self._offset_free_params(problem, p, slot)
        if s.lagged:
            p = self._lag_params(problem, p)
        return p

    @property
    def lag_coefficients(self) -> tuple[float, float]:
        """(a_T, a_N) = exp(-dt / tau) of the airframe lag (0: none on that axis)."""
        s = self.settings
        a_t = math.exp(-s.dt / s.airframe_lag_t) if s.airframe_lag_t > 0.0 else 0.0
        a_n = math.exp(-s.dt / s.airframe_lag_n) if s.airframe_lag_n > 0.0 else 0.0
        return a_t, a_n

    def _lag_params(self, problem: Problem, base: NDArray[np.float64]) -> NDArray[np.float64]:
        """``base`` (with or without the offset-free block: zeros where absent) and the lag block
        (``kernels.LAG_LEN``): 1, a_T, a_N, the flown a_T, a_N."""
        n = self.settings.horizon
        p = np.zeros(K.P_OF_UREF + 2 * n + K.LAG_LEN)
        p[:base.shape[0]] = base
        flown = np.zeros(2) if problem.flown is None else np.asarray(problem.flown, dtype=np.float64)
        p[K.P_OF_UREF + 2 * n:] = (1.0, *self.lag_coefficients, float(flown[0]), float(flown[1]))
        return p

    @property
    def delay_steps(self) -> int:
        """The command delay of the prediction [steps]."""
        return int(round(self.settings.command_delay / self.settings.dt))

    def _offset_free_params(self, problem: Problem, base: NDArray[np.float64], slot: bool) -> NDArray[np.float64]:
        """``base`` extended by the offset-free entries (``kernels.P_OF_*``): the command delay and the commands
        already sent; with ``slot``, the slot's input over the horizon, its speed and track at the end
        (``core.offset_free``; without, the u_ref and braking terms are off: the leader is lost)."""
        s = self.settings
        lead = np.asarray(problem.others, dtype=np.float64)[0]
        acc = np.asarray(problem.accel, dtype=np.float64)[:, 0]
        u_ref, v_s, psi_s, g_l = slot_reference(lead[4], lead[5], acc, problem.rho_d, problem.theta_d, s.dt,
                                                s.v_min)
        d = self.delay_steps
        n = acc.shape[0]
        p = np.zeros(K.P_OF_UREF + 2 * n + 2 * d)
        p[:K.N_PARAMS] = base
        p[K.P_OF_DELAY] = float(d)
        if d and problem.past_inputs is not None:
            past = np.asarray(problem.past_inputs, dtype=np.float64)
            if past.shape != (d, 2):
                msg = f"problem past_inputs shape {past.shape} must be (d={d}, 2)"
                raise ValueError(msg)
            p[K.P_OF_UREF + 2 * n:] = past.ravel()
        p[K.P_OF_ON_UREF] = 1.0 if s.offset_free and slot else 0.0
        p[K.P_OF_W_BRAKE] = problem.rho_d * s.terminal_braking_weight if slot else 0.0
        p[K.P_OF_V_S] = v_s
        p[K.P_OF_PSI_S] = psi_s
        p[K.P_OF_D_SLOT] = problem.rho_d * math.cos(g_l - problem.theta_d - psi_s)
        p[K.P_OF_UREF:K.P_OF_UREF + 2 * n] = u_ref.ravel()
        return p

    def warm_start(self) -> NDArray[np.float64]:
        """Shifted previous solution {u(k+1), ..., u(k+N-1), u(k+N-1)} (Sec. 2.3), or zeros."""
        n = self.settings.horizon
        if self._warm is None:
            return np.zeros((n, 2))
        w = self._warm
        out = np.empty_like(w)
        out[:-1] = w[1:]
        out[-1] = w[-1]
        return out

    def _run(self, own: NDArray[np.float64], oth: NDArray[np.float64], acc: NDArray[np.float64],
             u: NDArray[np.float64], params: NDArray[np.float64], rc: NDArray[np.float64], step0: float,
             own_tr: NDArray[np.float64], oth_tr: NDArray[np.float64]) -> tuple[float, int, int]:
        """One kernel solve of the configured method from u (in place): (J, iterations, status code)."""
        s = self.settings
        if s.method == "lbfgs":
            j, it, st, _ = solve_lbfgs(own, oth, acc, u, params, rc, s.tol, s.max_iter, step0, own_tr, oth_tr)
        else:
            j, it, st, _ = K.solve_kernel(own, oth, acc, u, params, rc, _METHODS[s.method], s.tol, s.max_iter,
                                          step0, own_tr, oth_tr)
        return float(j), int(it), int(st)

    def solve(self, problem: Problem, u0: NDArray[np.float64] | None = None) -> SolveResult:
        """Solve NMPCF/NMPCF-M for ``problem`` from ``u0`` (default: the shifted warm start)."""
        s = self.settings
        n = s.horizon
        own = np.ascontiguousarray(problem.own, dtype=np.float64)
        oth = np.ascontiguousarray(problem.others, dtype=np.float64)
        acc = np.ascontiguousarray(problem.accel, dtype=np.float64)
        if own.shape != (2,) or oth.ndim != 2 or oth.shape[1] != 6 or oth.shape[0] < 1:
            msg = f"problem shapes: own {own.shape} must be (2,), others {oth.shape} must be (M>=1, 6)"
            raise ValueError(msg)
        if acc.shape != (n, oth.shape[0], 2):
            msg = f"problem accel shape {acc.shape} must be (N={n}, M={oth.shape[0]}, 2)"
            raise ValueError(msg)
        u = self.warm_start() if u0 is None else np.array(u0, dtype=np.float64, order="C")
        if u.shape != (n, 2):
            msg = f"initial input sequence shape {u.shape} must be ({n}, 2)"
            raise ValueError(msg)
        params = self.params_for(problem)
        rc = problem.radii(s)
        own_tr = np.empty((n + 1, 2))
        oth_tr = np.empty((n + 1, oth.shape[0], 6))
        step0 = 1.0 / max(params[K.P_R1], params[K.P_R2], 1e-9)
        t0 = time.perf_counter()
        j, iters, status = self._run(own, oth, acc, u, params, rc, step0, own_tr, oth_tr)
        if status == K.STATUS_MAX_ITER and u0 is None and self._warm is not None:
            # A warm start can sit in a poor local minimum after a slot change (seen: 5.4x IPOPT's cost
            # at t = 40 s); one cold solve from u = 0, keeping the better of the two, gets out of it.
            u_cold = np.zeros((n, 2))
            own_c, oth_c = np.empty_like(own_tr), np.empty_like(oth_tr)
            j_c, it_c, st_c = self._run(own, oth, acc, u_cold, params, rc, step0, own_c, oth_c)
            iters += it_c
            if j_c < j:
                j, status, u, own_tr, oth_tr = j_c, st_c, u_cold, own_c, oth_c
        elapsed = time.perf_counter() - t0
        self._warm = u.copy()
        return SolveResult(cost=float(j), inputs=u, own_states=own_tr, other_states=oth_tr,
                           iterations=int(iters), status=STATUS_NAMES[int(status)],
                           solve_time_s=elapsed, params=params)
