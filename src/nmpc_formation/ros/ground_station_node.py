"""Ground station node: publishes one slot request to the leader (topics.FORMATION_SLOTS) and watches the leader's
relay (topics.slots) for it, and the leader's /diagnostics for a request it did not relay (no intent on the air:
its count ``slot_requests_not_relayed`` went up); what ``formation-slots`` runs (docs/ros.md, Formation changes).
A refusal is not read from /diagnostics: it cannot be told from another station's (the tool validates first)."""

from __future__ import annotations

import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from sensor_msgs.msg import JointState

from ..core.errors import FormationError
from ..core.slot_changes import Slots
from ..interfaces import topics
from . import convert, qos

__all__ = ["GroundStationNode", "request_slots"]


class GroundStationNode(Node):
    """Publishes ``slots`` from ``t_s`` [s] (0: the leader's next steps) for ``leader``; keeps the relays it sees."""

    def __init__(self, leader: str, slots: Slots, t_s: float) -> None:
        super().__init__("ground_station")
        self.leader = leader
        self.slots = dict(slots)
        self.t_ns = max(0, int(round(t_s * 1e9)))
        self.relayed: list[int] = []  # stamps [ns] of relays that carry our slots
        self.pub = self.create_publisher(JointState, topics.relative(topics.FORMATION_SLOTS), qos.SLOTS)
        self.sub = self.create_subscription(JointState, topics.relative(topics.slots(leader)), self._on_relay,
                                            qos.SLOTS)
        ns = self.get_namespace().rstrip("/")
        self.leader_node = f"{ns}/leader"  # the leader node's full name: its /diagnostics status
        self.not_relayed = 0  # the leader's count of slot requests it did not relay, as last seen
        self.sent_at: int | None = None  # that count when we published
        self.outcome = ""  # why not relayed, once the leader's count says so
        self.sub_diag = self.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, self._on_diag, qos.DIAGNOSTICS)

    def publish(self) -> None:
        self.pub.publish(convert.slots_to_msg(self.leader, self.t_ns, self.slots))
        self.sent_at = self.not_relayed

    def _on_diag(self, msg: DiagnosticArray) -> None:
        for st in msg.status:
            if st.name != self.leader_node:
                continue
            vals = {kv.key: kv.value for kv in st.values}
            try:
                self.not_relayed = int(vals.get("slot_requests_not_relayed", 0))
            except ValueError:
                continue
            if self.sent_at is not None and not self.relayed and self.not_relayed > self.sent_at:
                self.outcome = "not relayed: the leader's intent is off the air"

    def _on_relay(self, msg: JointState) -> None:
        try:
            t_ns, names, rho, theta = convert.slots_from_msg(msg, self.leader)
        except FormationError:
            return
        if t_ns >= self.t_ns and dict(zip(names, zip(rho, theta))) == self.slots:
            self.relayed.append(t_ns)


def request_slots(leader: str, slots: Slots, t_s: float, timeout_s: float) -> tuple[int | None, str]:
    """Publish the request once the leader's subscription is matched and wait up to ``timeout_s`` (wall) for its
    relay; returns (the relayed stamp [ns], i.e. the effective time, or None; why not, '' when unknown).
    rclpy must be initialised."""
    node = GroundStationNode(leader, slots, t_s)
    try:
        end = time.monotonic() + timeout_s
        sent = False
        while time.monotonic() < end and not node.relayed and not node.outcome:
            if not sent and node.pub.get_subscription_count() > 0:
                node.publish()  # transient local: a leader that matches later still gets it
                sent = True
            rclpy.spin_once(node, timeout_sec=0.05)
        if not sent:
            node.publish()  # no leader yet: published anyway, for a leader that comes while we wait (none did)
        return (node.relayed[0], "") if node.relayed else (None, node.outcome)
    finally:
        node.destroy_node()
