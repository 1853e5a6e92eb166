"""faults.attacks without ROS: what an ``--attack`` string says, and the one line for each thing wrong with it."""

from __future__ import annotations

import pytest

from support.faults.attacks import parse_attack

VEHICLES, FOLLOWERS = ("L", "F1", "F2"), ("F1", "F2")


def test_an_attack_names_its_topic_schedule_and_rate() -> None:
    a = parse_attack("nav:F1:malformed:5:1:30", VEHICLES, FOLLOWERS)
    assert (a.topic, a.vehicle, a.kind, a.rate, a.from_s, a.to_s, a.relative) == ("nav", "F1", "malformed", 5.0,
                                                                                  1.0, 30.0, False)
    assert a.key == "/F1/sensors/nav"
    flood = parse_attack("polar:F2:flood:10x:8:18", VEHICLES, FOLLOWERS)
    assert flood.relative and flood.rate == 10.0
    assert parse_attack("clock:*:forged_clock:2:5:6", VEHICLES, FOLLOWERS).key == "/clock"


@pytest.mark.parametrize(("text", "names"), [
    ("nav:F1:malformed:5:1", "TOPIC:VEHICLE:KIND:RATE:FROM_S:TO_S"),
    ("odom:F1:malformed:5:1:30", "topic 'odom'"),
    ("nav:F1:nasty:5:1:30", "kind 'nasty'"),
    ("nav:L:malformed:5:1:30", "vehicle 'L'"),  # the leader has no sensors
    ("clock:F1:malformed:5:1:30", "vehicle 'F1'"),
    ("nav:F1:malformed:0:1:30", "RATE"), ("nav:F1:malformed:5:30:1", "RATE"), ("nav:F1:malformed:fast:1:30", "RATE"),
])
def test_a_bad_attack_is_refused_naming_the_part(text: str, names: str) -> None:
    with pytest.raises(ValueError, match="--attack") as exc:
        parse_attack(text, VEHICLES, FOLLOWERS)
    assert names in str(exc.value)
