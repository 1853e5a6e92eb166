"""core.step_latency: per-step latency and missed deadlines from synthetic wall times (no ROS)."""

from __future__ import annotations

import numpy as np
import pytest

from nmpc_formation.core.step_latency import LATE, MISSING, ON_TIME, PENDING, StepLatency

DT = 0.1


def _fly(lat: StepLatency, publish: list[float], delay: dict[str, list[float | None]], apply_after: float = DT) -> None:
    """Publish step k at publish[k], each vehicle's command delay[v][k] s later (None: never), apply step k
    apply_after s after its publication; events fed in time order."""
    events: list[tuple[float, int, str, int]] = []  # (time, order, what, k): arrivals before an apply at a tie
    for k, p in enumerate(publish):
        events.append((p, 0, "publish", k))
        if k < lat.steps:
            events.append((p + apply_after, 2, "apply", k))
            for v, d in delay.items():
                if d[k] is not None:
                    events.append((p + d[k], 1, f"cmd:{v}", k))
    for t, _, what, k in sorted(events):
        if what == "publish":
            lat.published(k, t)
        elif what == "apply":
            lat.applied(k, t)
        else:
            lat.arrived(what[4:], k, t)


def test_latency_is_arrival_minus_that_steps_publication() -> None:
    lat = StepLatency(["F1", "F2"], 3, DT)
    _fly(lat, [0.0, 0.1, 0.2, 0.3], {"F1": [0.010, 0.020, 0.030], "F2": [0.005, 0.005, 0.050]})
    np.testing.assert_allclose(lat.latencies_s(), [[0.010, 0.005], [0.020, 0.005], [0.030, 0.050]], atol=1e-12)
    f1 = lat.vehicle("F1")
    assert (f1.steps, f1.on_time, f1.late, f1.missing, f1.missed) == (3, 3, 0, 0, 0)
    s = lat.summary()["vehicles"]["F1"]
    assert s["latency_p50_ms"] == pytest.approx(20.0)
    assert s["latency_max_ms"] == pytest.approx(30.0)
    assert s["latency_p99_ms"] == pytest.approx(29.8)  # linear interpolation between 20 and 30 ms
    assert lat.summary()["deadline_ms"] == pytest.approx(100.0)


def test_a_simulator_that_lags_once_makes_no_later_step_look_late() -> None:
    """Step 2 is published 0.5 s late, every later step keeps that offset; each command comes 10 ms after its
    step's truth. The old reference (the fastest /clock ever seen) read 510 ms for every step from 2 on."""
    publish = [0.0, 0.1, 0.7, 0.8, 0.9, 1.0, 1.1]
    lat = StepLatency(["F1"], 6, DT)
    _fly(lat, publish, {"F1": [0.01] * 6})
    np.testing.assert_allclose(lat.latencies_s()[:, 0], 0.01, atol=1e-12)
    assert lat.vehicle("F1").missed == 0
    assert (lat.status() == ON_TIME).all()
    old = [publish[k] + 0.01 - (k * DT + min(p - j * DT for j, p in enumerate(publish[: k + 1]))) for k in range(6)]
    assert old[2] == pytest.approx(0.51) and old[5] == pytest.approx(0.51)  # what the old figure said


def test_late_and_missing_are_counted_apart() -> None:
    # step 0 on time, 1 late (150 ms, the step applied at 200 ms), 2 never, 3 after its step was applied
    lat = StepLatency(["F1"], 4, DT)
    _fly(lat, [0.0, 0.2, 0.4, 0.6, 0.8], {"F1": [0.02, 0.15, None, 0.25]}, apply_after=0.2)
    assert lat.status()[:, 0].tolist() == [ON_TIME, LATE, MISSING, MISSING]
    f1 = lat.vehicle("F1")
    assert (f1.on_time, f1.late, f1.missing, f1.missed) == (1, 1, 2, 3)
    np.testing.assert_allclose(f1.latencies_s, [0.02, 0.15, 0.25], atol=1e-12)  # the one after apply kept
    assert lat.summary()["vehicles"]["F1"]["commands_arrived"] == 3


def test_a_stopped_follower_misses_exactly_the_steps_it_was_stopped() -> None:
    lat = StepLatency(["F1", "F2"], 10, DT)
    f2: list[float | None] = [0.02] * 10
    for k in (4, 5, 6):
        f2[k] = None
    _fly(lat, [DT * k for k in range(11)], {"F1": [0.02] * 10, "F2": f2})
    st = lat.status()
    assert np.flatnonzero(st[:, 1] == MISSING).tolist() == [4, 5, 6]
    assert (st[:, 0] == ON_TIME).all()
    assert lat.vehicle("F2").missed == 3 and lat.vehicle("F1").missed == 0


def test_deadline_boundary_and_order_of_events() -> None:
    lat = StepLatency(["F1"], 2, 0.05)
    lat.published(0, 0.0)
    assert lat.arrived("F1", 0, 0.05)  # exactly at the deadline: on time
    assert not lat.arrived("F1", 0, 0.01)  # a second command of the step: the first counts
    lat.applied(0, 0.06)
    lat.published(1, 0.1)
    lat.applied(1, 0.101)
    assert lat.arrived("F1", 1, 0.1005)  # 0.5 ms after P(1), but reported after step 1 was applied
    assert lat.status()[:, 0].tolist() == [ON_TIME, MISSING]


def test_unapplied_steps_are_pending_and_not_counted() -> None:
    lat = StepLatency(["F1"], 3, DT)
    lat.published(0, 0.0)
    lat.arrived("F1", 0, 0.01)
    lat.applied(0, 0.1)
    lat.published(1, 0.1)
    assert lat.status()[:, 0].tolist() == [ON_TIME, PENDING, PENDING]
    assert lat.vehicle("F1").steps == 1 and lat.vehicle("F1").missed == 0


def test_refuses_what_it_cannot_time() -> None:
    lat = StepLatency(["F1"], 2, DT)
    assert not lat.arrived("F1", 0, 0.0)  # step 0 not published yet
    lat.published(0, 0.0)
    assert not lat.arrived("F9", 0, 0.0)  # not a vehicle of the run
    assert not lat.arrived("F1", 2, 0.0)  # the final state has no command
    assert lat.vehicle("F1").summary()["latency_p50_ms"] is None
    with pytest.raises(ValueError, match="deadline_s"):
        StepLatency(["F1"], 2, 0.0)
    with pytest.raises(ValueError, match="steps"):
        StepLatency(["F1"], -1, DT)
