"""What a follower node tells the others about itself: its /diagnostics status and its JSON report, built from the
node's state (``FollowerNode``); the node only publishes and writes them."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from .common import ERROR, OK, WARN, diagnostic, status
from .follower_stats import gate_counts, safety_values, solve_values
from .polled_reader import bell_counts

if TYPE_CHECKING:
    from .follower_node import FollowerNode

__all__ = ["follower_status", "follower_report"]


def follower_status(node: FollowerNode, k: int) -> Any | None:
    """The DiagnosticArray of step ``k`` (k < 0: waiting for the first step, with readiness), or None when the
    status rate says not now (one a second of simulated time, and on every change of level or counts)."""
    out, lost, stats = node.last_output, node.inbox.lost, node.stats
    level = OK
    infeasible = out is not None and out.safety is not None and out.safety.infeasible
    stale = node.ctl.stale_measurements  # polar stamps not newer than the filter's newest: refused (core.sensing)
    if lost or stats.rejected_total or stats.sensor_dropouts or infeasible or stale:  # WARN: the filter infeasible
        level = WARN
    if out is not None and out.leader_lost or stats.solver_failures:
        level = ERROR
    message = (f"{node.active_mode or 'waiting'}" + (f", link lost ({','.join(lost)})" if lost else "")
               + (", safety filter infeasible" if infeasible else ""))
    safety = safety_values(out, stats)
    if k >= 0 and not node.status_rate.due(k, (level, message, stats.rejected_total, stats.sensor_dropouts,
                                               stats.skipped_steps, safety.get("safety_interventions"),
                                               safety.get("safety_infeasible"), stale)):
        return None
    vals: dict[str, Any] = {
        "ready": node.ready() if k < 0 else True, "step": k, "t_s": max(k, 0) * node.dt,
        "mode": node.p.mode, "active_mode": node.active_mode, "timing": node.p.timing,
        "link": ("lost: " + ",".join(lost)) if lost else ("up" if node.senders else "off"),
        **stats.diag_values(),
        "slot_requests": node.slots.accepted,
        "stale_measurements": stale,
    }
    if node.radio is not None:  # the scenario's radio model: the intents its links lost so far
        vals["radio_intents_lost"] = sum(node.radio.lost_count.values())
    if out is not None:
        vals.update(solve_values(out))
        vals.update(safety)
        if out.position_sigma is not None:  # the tracking filter: gate refusals per vehicle
            vals.update(gate_counts(node.ctl.tracker, node.ctl.config.others))
    return diagnostic(k, node.dt, [status(node.get_fully_qualified_name(), node.p.name, level, message, vals)])


def follower_report(node: FollowerNode) -> dict[str, Any]:
    """The JSON summary the node writes at its last step and at shutdown."""
    share = node.clock_share
    return {"name": node.p.name, "slot": node.p.slot, "mode": node.p.mode, "timing": node.p.timing,
            **node.stats.summary(), **gate_counts(node.ctl.tracker, node.ctl.config.others),
            "stale_measurements": node.ctl.stale_measurements,
            "slot_requests": node.slots.kept, "slot_requests_flown": node.slots.accepted,
            "slot_requests_pending": len(node.slots.check.pending),
            "slot_statuses_refused": node.slots.check.statuses_refused,
            "intents_replayed": node.hub.replayed.get(node._on_intent, 0),
            **({"safety_interventions": node.ctl.safety_interventions, "safety_infeasible": node.ctl.safety_infeasible,
                "safety_raised": node.ctl.safety_raised,
                # the worst barrier of the flight [m]; None: nothing ever near (JSON has no infinity)
                "safety_barrier_min_m": None if math.isinf(node.stats.safety_barrier_min)
                else node.stats.safety_barrier_min} if node.ctl.safety is not None else {}),
            # the process's work left until its followers had answered (ros.slack): run so, or after MAX_WAIT_S
            **({"slack_runs": node.slack.runs, "slack_forced": node.slack.forced} if node.slack is not None else {}),
            **radio_values(node),
            **bell_counts([share.reader] if share is not None and share.reader is not None else [])}


def radio_values(node: FollowerNode) -> dict[str, Any]:
    """The report's radio figures ({} without a radio model): intents lost per link, intents dropped unjudged from a
    full buffer, and the age of the leader's intent each step flew with [s] (min / median / max, steps)."""
    if node.radio is None:
        return {}
    ages = sorted(node.leader_intent_ages)
    return {"radio_intents_lost": dict(node.radio.lost_count), "radio_buffer_overflow": node.inbox.overflow,
            "radio_leader_intent_age_s": ({"min": ages[0], "median": ages[len(ages) // 2], "max": ages[-1],
                                           "steps": len(ages)} if ages else None)}
