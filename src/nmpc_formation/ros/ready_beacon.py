"""An observer's own readiness on /diagnostics, so that the simulator waits for it before step 0.

A reader that joins a domain after the nodes may be matched only at the next DDS participant announcement: with
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` a participant created about 2 s after another was matched 1.4-1.6 s
later in five of five trials here (docs/ros.md, "Observers in the wait set"). The volatile /clock and
/diagnostics of the steps flown before that are lost to it. An observer that must see the whole run (the
launcher's monitor, a test's listener) keeps a ``ReadyBeacon``: once it has heard one status from every node it
watches (which proves that node's writer reaches it) it says ``ready: true`` under its own node name, and it is
put in the simulator's ``wait_for``: the simulator, too, hears that status only over a matched writer.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from typing import Any

from ..interfaces import topics
from . import qos
from .common import OK, WARN, diagnostic, status

__all__ = ["ReadyBeacon", "BEACON_PERIOD_S"]

BEACON_PERIOD_S = 0.1
"""Wall period of the beacon's status [s]: the simulator polls its wait set at 20 Hz."""


class ReadyBeacon:
    """The readiness status of observer ``node``: ready once every name of ``watch`` was heard on /diagnostics
    and ``also()`` holds (e.g. its /clock reader matched)."""

    def __init__(self, node: Any, watch: Iterable[str], also: Callable[[], bool] = lambda: True) -> None:
        from diagnostic_msgs.msg import DiagnosticArray

        self.name = node.get_fully_qualified_name()
        self.waiting = set(watch) - {self.name}
        self.also = also
        self.pub = node.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, qos.DIAGNOSTICS)
        self.last = -BEACON_PERIOD_S

    def heard(self, status_name: str) -> None:
        """A status of ``status_name`` came in on /diagnostics."""
        self.waiting.discard(status_name)

    @property
    def ready(self) -> bool:
        return not self.waiting and self.also()

    def tick(self) -> None:
        """Publish the status when its period is due (call it from the observer's spin loop until step 0)."""
        now = time.monotonic()
        if now - self.last < BEACON_PERIOD_S:
            return
        self.last = now
        ready = self.ready
        missing = ",".join(sorted(self.waiting))
        self.pub.publish(diagnostic(-1, 1.0, [status(
            self.name, "observer", OK if ready else WARN, "hears every node" if ready else f"waiting for {missing}",
            {"ready": ready, "not_heard": missing})]))
