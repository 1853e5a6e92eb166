"""Team-relative topic names and the follower's name from its namespace (issue 11), without ROS."""

from __future__ import annotations

import pytest

from nmpc_formation.interfaces import topics
from nmpc_formation.launch.monitor import proc_name, team_status


def test_relative_names_resolve_to_the_interface_table_in_the_root_namespace() -> None:
    for absolute in (topics.CLOCK, topics.SCENARIO, topics.cmd_accel("leader"), topics.truth("F1"),
                     topics.nav("F2"), topics.polar("F2"), topics.intent("F1"), topics.LEADER_INTENT_SWITCH):
        assert "/" + topics.relative(absolute) == absolute == topics.in_team("", absolute)
    assert topics.in_team("/team2", topics.intent("leader")) == "/team2/leader/intent"
    assert topics.in_team("/team2/", topics.CLOCK) == "/team2/clock"
    assert topics.cmd_accel("F1") == f"/F1/{topics.CMD_ACCEL}" and topics.nav("F1") == f"/F1/{topics.NAV}"


@pytest.mark.parametrize(("namespace", "name", "want"), [
    ("/F1", "", ("F1", "")),
    ("/F1", "F1", ("F1", "")),
    ("/F1/", "", ("F1", "")),
    ("/team2/F1", "", ("F1", "/team2")),
    ("/a/b/F3", "F3", ("F3", "/a/b")),
    ("/", "F1", ("F1", "")),  # the root namespace with a name: the absolute /F1/... as before
])
def test_a_follower_is_named_by_its_namespace(namespace: str, name: str, want: tuple[str, str]) -> None:
    assert topics.follower_identity(namespace, name) == want


def test_a_followers_own_topics_are_relative_in_its_namespace_and_absolute_in_the_root_one() -> None:
    assert topics.own_topic("/team2/F1", "F1", topics.CMD_ACCEL) == "cmd_accel"
    assert topics.own_topic("/", "F1", topics.NAV) == "/F1/sensors/nav" == topics.nav("F1")


def test_a_name_that_contradicts_the_namespace_or_no_name_at_all_is_one_sentence() -> None:
    with pytest.raises(ValueError, match=r"parameter 'name' = 'F2' but the node's namespace is /F1: .* "
                                         r"start it with -r __ns:=/F2"):
        topics.follower_identity("/F1", "F2")
    with pytest.raises(ValueError, match=r"no vehicle name: start the follower in its namespace \(-r __ns:=/F1\)"):
        topics.follower_identity("/", "")


def test_the_launcher_reads_only_its_own_teams_statuses() -> None:
    assert team_status("/leader", "") and team_status("/F1/follower", "") and team_status("/simulator", "")
    assert not team_status("/team2/leader", "") and not team_status("/team2/F1/follower", "")
    assert team_status("/team2/leader", "/team2") and team_status("/team2/F1/follower", "/team2")
    assert not team_status("/leader", "/team2") and not team_status("/team22/leader", "/team2")
    assert proc_name("/team2/F1/follower", "/team2") == "follower F1"
    assert proc_name("/team2/leader", "/team2") == "leader"
    assert proc_name("/F1/follower") == "follower F1"
