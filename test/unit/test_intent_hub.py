"""ros.intent_hub: one reader per intent topic for a process's followers, each message decoded once, a late
listener given what the hub kept of the topic (after the step, at flush), the reader gone with its last listener."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

pytest.importorskip("rclpy")

from rclpy.serialization import serialize_message  # noqa: E402

from nmpc_formation.core.errors import MeasurementError  # noqa: E402
from nmpc_formation.ros import convert  # noqa: E402
from nmpc_formation.ros.intent_hub import HISTORY, IntentCheck, IntentHub  # noqa: E402

DT, N = 0.1, 50
CHECK = IntentCheck(DT, 30.0, N)


class FakeNode:
    """create_subscription / destroy_subscription, recorded; ``push`` plays a message into a subscription."""

    def __init__(self) -> None:
        self.subs: dict[int, tuple[str, Any]] = {}
        self.destroyed: list[str] = []

    def create_subscription(self, _type: Any, topic: str, callback: Any, _qos: Any, raw: bool = False) -> int:
        assert raw
        self.subs[len(self.subs) + len(self.destroyed)] = (topic, callback)
        return len(self.subs) + len(self.destroyed) - 1

    def destroy_subscription(self, sub: int) -> None:
        self.destroyed.append(self.subs.pop(sub)[0])

    def push(self, topic: str, data: bytes) -> None:
        for t, cb in list(self.subs.values()):
            if t == topic:
                cb(data)


def _intent(k: int, accel: float = 1.0) -> bytes:
    return bytes(serialize_message(convert.intent_to_msg("leader", k, DT, np.full((N, 2), accel))))


class Member:
    def __init__(self) -> None:
        self.got: list[tuple[str, Any]] = []

    def __call__(self, sender: str, decoded: Any) -> None:
        self.got.append((sender, decoded))


def test_two_members_share_one_reader_and_one_decode() -> None:
    node, hub, a, b = FakeNode(), IntentHub(), Member(), Member()
    sa = hub.listen(node, "/leader/intent", "leader", CHECK, a)
    sb = hub.listen(node, "/leader/intent", "leader", CHECK, b)
    assert sa == sb and len(node.subs) == 1
    node.push("/leader/intent", _intent(3))
    assert hub.decodes == 1 and hub.deliveries == 2
    (sender, (k, it)), = a.got
    assert sender == "leader" and k == 3 and np.array_equal(it.accel, np.full((N, 2), 1.0))
    assert b.got[0][1][1] is it  # the same decoded intent, which no member can change under the others
    with pytest.raises(ValueError, match="read-only"):
        it.accel[0, 0] = 0.0
    node.push("/leader/intent", _intent(4, accel=99.0))  # |a| over the limit: both members get the refusal
    assert isinstance(a.got[1][1], MeasurementError) and a.got[1][1] is b.got[1][1]
    assert "must be <=" in str(a.got[1][1])


def test_another_check_is_decoded_apart() -> None:
    node, hub, a, b = FakeNode(), IntentHub(), Member(), Member()
    hub.listen(node, "/leader/intent", "leader", CHECK, a)
    hub.listen(node, "/leader/intent", "leader", IntentCheck(DT, 0.5, N), b)
    node.push("/leader/intent", _intent(3))
    assert hub.decodes == 2
    assert a.got[0][1][0] == 3 and isinstance(b.got[0][1], MeasurementError)


def test_a_late_listener_gets_the_kept_messages_at_flush_only() -> None:
    node, hub, a, late = FakeNode(), IntentHub(), Member(), Member()
    hub.listen(node, "/leader/intent", "leader", CHECK, a)
    for k in range(HISTORY + 3):
        node.push("/leader/intent", _intent(k))
    hub.listen(node, "/leader/intent", "leader", CHECK, late)
    assert late.got == []  # never in the middle of the caller's step
    hub.flush()
    assert [d[0] for _, d in late.got] == list(range(3, HISTORY + 3))  # the last HISTORY, in order
    hub.flush()
    assert len(late.got) == HISTORY and hub.replayed == {late: HISTORY}  # once
    node.push("/leader/intent", _intent(99))
    assert late.got[-1][1][0] == 99 and a.got[-1][1][0] == 99


def test_the_last_listener_to_stop_destroys_the_reader() -> None:
    node, hub, a, b = FakeNode(), IntentHub(), Member(), Member()
    hub.listen(node, "/F2/intent", "F2", CHECK, a)
    node.push("/F2/intent", _intent(1))
    hub.listen(node, "/F2/intent", "F2", CHECK, b)
    hub.stop("/F2/intent", b)  # stopped before its replay: nothing delivered to it
    hub.flush()
    assert b.got == [] and node.destroyed == []
    hub.stop("/F2/intent", a)
    assert node.destroyed == ["/F2/intent"] and hub.topics == {}
    hub.listen(node, "/F2/intent", "F2", CHECK, a)  # listening again: a new reader (DDS brings the history)
    assert len(node.subs) == 1


def test_deferred_messages_wait_raw_and_come_once_each_in_order() -> None:
    """Realtime (``defer_to``): a message is kept raw, one deferred call per batch, decoded once at delivery; a
    listener that begins while some are raw gets each of them once (the replay skips them), in order."""
    node, hub, a, late = FakeNode(), IntentHub(), Member(), Member()
    deferred: list[Any] = []
    hub.defer_to(deferred.append)
    hub.listen(node, "/leader/intent", "leader", CHECK, a)
    node.push("/leader/intent", _intent(1))
    hub.deliver_arrived()
    assert [d[0] for _, d in a.got] == [1] and len(deferred) == 1
    node.push("/leader/intent", _intent(2))
    node.push("/leader/intent", _intent(3))
    assert len(a.got) == 1 and hub.decodes == 1 and len(deferred) == 2  # raw, one call for the batch
    hub.listen(node, "/leader/intent", "leader", CHECK, late)
    hub.flush()  # the replay: only what was delivered already (step 1)
    assert [d[0] for _, d in late.got] == [1]
    deferred[-1]()
    assert [d[0] for _, d in a.got] == [1, 2, 3] and [d[0] for _, d in late.got] == [1, 2, 3]
    assert hub.decodes == 4  # 1, 2, 3 once each for both, and 1 again for the replay
    hub.stop("/leader/intent", a)
    node.push("/leader/intent", _intent(4))
    hub.stop("/leader/intent", late)  # stopped with a message still raw: it goes to nobody
    hub.deliver_arrived()
    assert len(a.got) == 3 and len(late.got) == 3


def test_a_deferred_delivery_done_at_once_delivers_the_message_that_asked_for_it() -> None:
    """``Slack.defer`` runs the delivery at once when the group is not busy: the message is already kept by then
    (it was not, once, and waited for the next step's decoding: 13 intents, 3.4 ms in the first member's step)."""
    node, hub, a = FakeNode(), IntentHub(), Member()
    hub.defer_to(lambda work: work())
    hub.listen(node, "/leader/intent", "leader", CHECK, a)
    node.push("/leader/intent", _intent(5))
    node.push("/leader/intent", _intent(6))
    assert [d[0] for _, d in a.got] == [5, 6] and hub.decodes == 2
