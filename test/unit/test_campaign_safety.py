"""The safety filter's columns of a campaign row and summary (issue 27): steps changed and infeasible, the closest
approach to a follower (an intruder's pass by the leader is not a follower below R_c)."""

from __future__ import annotations

from pathlib import Path

from nmpc_formation.campaign import fly, parse_campaign
from nmpc_formation.campaign.store import SCHEMA
from nmpc_formation.campaign.summary import markdown, summarise


def _campaign(root: Path, scenario: str, variants: list, duration: float = 40.0):
    spec = {"name": "t", "scenario": f"config/scenarios/{scenario}.yaml", "duration_s": duration, "modes": ["nmpcf-m"],
            "seeds": [0], "variants": variants}
    return parse_campaign(spec, "t.yaml", base_dir=root)


def test_a_row_counts_the_filters_steps_and_the_closest_approach_to_a_follower(root: Path) -> None:
    """intruder_head_on to 40 s with mu = 0: the filter alone keeps X1 from F1 (30.9 m, 21 steps changed, 8
    infeasible, as in-process); off, nothing is counted (null, not 0) and X1 passes through F1."""
    camp = _campaign(root, "intruder_head_on", [
        {"name": "alone", "set": {"controller.mu": 0.0}},
        {"name": "neither", "set": {"controller.mu": 0.0, "controller.safety_filter": False}}])
    alone, neither = (fly(r) for r in camp.runs)
    assert {"safety_interventions", "safety_infeasible", "follower_min_separation_m"} <= set(SCHEMA.names)
    assert alone["status"] == "ok" and neither["status"] == "ok"
    assert alone["safety_interventions"] > alone["safety_infeasible"] > 0
    assert alone["follower_min_separation_m"] > 30.0 > neither["follower_min_separation_m"]
    assert neither["safety_interventions"] is None and neither["safety_infeasible"] is None
    assert alone["follower_min_separation_m"] >= alone["min_separation_m"]
    cells = {s["variant"]: s for s in summarise([alone, neither])}
    assert cells["alone"]["below_rc"] == 0 and cells["neither"]["below_rc"] == 1
    assert cells["alone"]["filter_acting"] == 1 and cells["alone"]["filter_infeasible"] == alone["safety_infeasible"]
    assert "filter_runs" not in cells["neither"]
    table = markdown(list(cells.values()))
    assert "filter acted (flights)" in table.splitlines()[0] and "| 1 of 1 |" in table and "| off |" in table


def test_a_summary_without_the_filter_keeps_its_columns(root: Path) -> None:
    camp = _campaign(root, "paper", [{"name": "off", "set": {"controller.safety_filter": False}}], duration=3.0)
    (row,) = (fly(r) for r in camp.runs)
    assert row["follower_min_separation_m"] == row["min_separation_m"]  # no intruder: the same pairs
    assert "filter" not in markdown(summarise([row])).splitlines()[0]


def test_the_leaders_columns_count_its_filter_and_the_closest_to_it(root: Path) -> None:
    """failed_follower_leader (F1 fails in the leader's path): blind, the row's leader_* counts are null and F1 comes
    within R_c of the leader; avoiding, the leader's steps are counted and the closest to it is beyond R_c; the
    summary shows the leader's columns only where some cell flew the key."""
    camp = _campaign(root, "failed_follower_leader", [{"name": "blind", "set": {"leader.safety_filter": False}},
                                                      {"name": "avoids", "set": {"leader.safety_filter": True}}],
                     duration=20.0)
    blind, avoids = (fly(r) for r in camp.runs)
    assert {"leader_safety_interventions", "leader_safety_infeasible", "leader_min_separation_m"} <= set(SCHEMA.names)
    assert blind["leader_safety_interventions"] is None and blind["leader_safety_infeasible"] is None
    assert blind["leader_min_separation_m"] < 30.0 < avoids["leader_min_separation_m"]
    assert avoids["leader_safety_interventions"] > 0 and avoids["leader_safety_infeasible"] == 0
    cells = {s["variant"]: s for s in summarise([blind, avoids])}
    assert "leader_runs" not in cells["blind"] and cells["avoids"]["leader_changed"] == avoids[
        "leader_safety_interventions"]
    head = markdown(list(cells.values())).splitlines()[0]
    assert "closest to the leader (m)" in head and "leader's filter: steps changed (flights)" in head
    assert "closest to the leader" not in markdown(summarise([blind])).splitlines()[0]
