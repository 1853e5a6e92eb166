"""Which intents a follower node subscribes to: the senders core ``step_inputs.listening`` names after each step
(the leader, and every follower not lost from sight), each subscription created as a vehicle comes into sight and
destroyed as it leaves (a writer's history, TRANSIENT_LOCAL, brings a new reader the intents it missed)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from rclpy.node import Node
from trajectory_msgs.msg import MultiDOFJointTrajectory

from ..core.step_inputs import IntentInbox, listening
from ..interfaces import topics
from . import qos

__all__ = ["IntentSubscriptions"]


class IntentSubscriptions:
    """The node's intent readers, one per sender listened to (``subs``), raw: decoded from their CDR bytes."""

    def __init__(self, node: Node, team: str, on_intent: Callable[[str, bytes], None], first: tuple[str, ...]) -> None:
        self.node, self.team, self.on_intent = node, team, on_intent
        self.subs: dict[str, Any] = {s: self._subscribe(s) for s in first}

    def _subscribe(self, sender: str) -> Any:
        # raw: intents are decoded from their CDR bytes (interfaces.intent_cdr), 2x cheaper than rosbags', 5x rclpy's
        return self.node.create_subscription(MultiDOFJointTrajectory, topics.in_team(self.team, topics.intent(sender)),
                                             lambda m, s=sender: self.on_intent(s, m), qos.INTENT_READER, raw=True)

    def listen(self, inbox: IntentInbox, senders: tuple[str, ...], leader: str,
               lost: tuple[str, ...]) -> tuple[list[str], list[str]]:
        """After a step with ``lost`` vehicles: the inbox and the readers follow core ``listening``.

        Returns (added, dropped) senders."""
        added, dropped = inbox.listen(listening(senders, leader, lost))
        for s in dropped:
            self.node.destroy_subscription(self.subs.pop(s))
        for s in added:
            self.subs[s] = self._subscribe(s)
        return list(added), list(dropped)
