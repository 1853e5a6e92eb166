"""Which intents a follower node listens to: the senders core ``step_inputs.listening`` names after each step
(the leader, and every follower not lost from sight), each taken up as a vehicle comes into sight and dropped as
it leaves. The readers are the process's ``IntentHub``'s: one per topic for every follower of the process."""

from __future__ import annotations

from typing import Any

from rclpy.node import Node

from ..core.step_inputs import IntentInbox, listening
from ..interfaces import topics
from .intent_hub import Deliver, IntentCheck, IntentHub

__all__ = ["IntentSubscriptions"]


class IntentSubscriptions:
    """The senders a node listens to (``subs``: sender -> the hub's subscription of its topic)."""

    def __init__(self, node: Node, team: str, on_intent: Deliver, first: tuple[str, ...], hub: IntentHub,
                 check: IntentCheck) -> None:
        self.node, self.team, self.on_intent, self.hub, self.check = node, team, on_intent, hub, check
        self.subs: dict[str, Any] = {s: self._subscribe(s) for s in first}

    def _topic(self, sender: str) -> str:
        return topics.in_team(self.team, topics.intent(sender))

    def _subscribe(self, sender: str) -> Any:
        return self.hub.listen(self.node, self._topic(sender), sender, self.check, self.on_intent)

    def listen(self, inbox: IntentInbox, senders: tuple[str, ...], leader: str,
               lost: tuple[str, ...]) -> tuple[list[str], list[str]]:
        """After a step with ``lost`` vehicles: the inbox and the readers follow core ``listening``.

        Returns (added, dropped) senders."""
        added, dropped = inbox.listen(listening(senders, leader, lost))
        for s in dropped:
            self.subs.pop(s)
            self.hub.stop(self._topic(s), self.on_intent)
        for s in added:
            self.subs[s] = self._subscribe(s)
        return list(added), list(dropped)
