"""The slots a follower flies (core ``slot_changes.SlotSchedule``): the scenario's missions, and the slot requests
its leader relayed on ``<leader>/slots`` (topics.slots), read only when it listens to the leader's intent."""

from __future__ import annotations

from sensor_msgs.msg import JointState

from ..core.scenario import Scenario
from ..core.slot_changes import MAX_KEPT, SlotSchedule, validate_slots
from . import convert

__all__ = ["SlotRequests"]


class SlotRequests:
    """The relayed requests, kept by the step they are flown from, and the last MAX_KEPT of them for the report."""

    def __init__(self, sc: Scenario, leader: str) -> None:
        self.sc = sc
        self.leader = leader
        self.schedule = SlotSchedule(sc)
        self.kept: list[dict[str, int]] = []

    def offer(self, msg: JointState, last_done: int) -> tuple[int, int]:
        """(step the request is stamped for, step it is flown from): the later of its own and the one after the
        last solved step (late: the leader relays two steps ahead; never seen in the lockstep measurements of
        docs/ros.md). Raises FormationError, naming what is wrong, for a malformed or impossible request."""
        _, names, rho, theta = convert.slots_from_msg(msg, self.leader)
        k = convert.step_of(msg.header.stamp, self.sc.controller.dt, "slots stamp")
        slots = validate_slots(self.sc, names, rho, theta)
        use = max(k, last_done + 1)
        self.schedule.add(use, slots)
        self.kept = [*self.kept[-(MAX_KEPT - 1):], {"step": k, "from_step": use, "margin_steps": k - last_done}]
        return k, use
