"""Several hosts: network namespaces joined by veth pairs and a bridge (scripts/netns_hosts.sh).

Host 1 runs the simulator, the leader and the sensor emulator; F1 and F2 run on hosts 2 and 3 of their
own. Discovery goes over multicast between the namespaces (ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET, each
host's veth has the route 224.0.0.0/4); the namespaces carry only private 10.x addresses and no traffic
leaves them. In lockstep the run equals the in-process (= single-host) run bit for bit. In realtime F1's
link is cut for 3 s (``ip link set ... down`` on its switch port): its vehicle falls back to the simulator's
hold-then-straight, F2 flies on its estimate of F1, and F1 rejoins when the link is back, with no crash.
Nothing is left behind: every process and namespace goes in the fixture's teardown, which is checked.
"""

from __future__ import annotations

import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from nmpc_formation.core.metrics import mission_metrics
from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.launch import truncate_scenario
from support.faults.system import Domain, FormationRun
from support.paths import ROOT
from support.procs import command_lines_of

pytestmark = pytest.mark.ros

NETNS = str(ROOT / "scripts" / "netns_hosts.sh")
PAPER = str(ROOT / "config" / "scenarios" / "paper.yaml")
PLACE = {"simulator": 1, "leader": 1, "sensor_emulator": 1, "follower F1": 2, "follower F2": 3}


@pytest.fixture()
def hosts(tmp_path: Path):
    domain = Domain(discovery_range="SUBNET")
    prefix = f"hs{domain.id}"
    subprocess.run([NETNS, "down", prefix], check=True)
    subprocess.run([NETNS, "up", prefix, "3", str(domain.id)], check=True)
    try:
        yield prefix, domain
    finally:
        subprocess.run([NETNS, "down", prefix], check=True)
        domain.close()
        left = subprocess.run([NETNS, "list", prefix], capture_output=True, text=True, check=True).stdout
        assert left.strip() == "", f"namespaces left behind: {left}"
        assert command_lines_of(str(tmp_path)) == []


def _run(prefix: str, domain: Domain, sc_path: str, run_dir: Path, timing: str) -> FormationRun:
    return FormationRun(sc_path, run_dir, domain.env, timing=timing,
                        prefix={name: [NETNS, "exec", prefix, str(h)] for name, h in PLACE.items()})


def test_hosts_have_private_addresses_and_a_multicast_route(hosts: tuple[str, Domain]) -> None:
    prefix, domain = hosts
    for h in (1, 2, 3):
        addr = subprocess.run([NETNS, "exec", prefix, str(h), "ip", "-4", "-o", "addr", "show", "dev", "eth0"],
                              capture_output=True, text=True, check=True).stdout
        assert f"10.{domain.id}.0.{h}/24" in addr
        routes = subprocess.run([NETNS, "exec", prefix, str(h), "ip", "route"], capture_output=True, text=True,
                                check=True).stdout
        assert "224.0.0.0/4 dev eth0" in routes
        assert "default" not in routes  # nothing routes out of the emulated network


def test_lockstep_across_hosts_equals_the_single_host_run(hosts: tuple[str, Domain], tmp_path: Path) -> None:
    prefix, domain = hosts
    sc_path = truncate_scenario(PAPER, 20.0, tmp_path / "scenario.yaml")
    run = _run(prefix, domain, sc_path, tmp_path, "lockstep")
    try:
        run.start()
        code = run.wait(180.0)
        run.wait_reports()
    finally:
        run.stop()
    assert code == 0, run.logs()
    rep = run.report()
    ref = run_scenario(load_scenario(sc_path), "auto")
    np.testing.assert_array_equal(rep.commands, ref.commands)
    np.testing.assert_array_equal(rep.states, ref.states)
    assert (rep.source == 0).all()
    assert all(f["rejected_inputs"] == 0 and f["steps_solved"] == 200 for f in rep.followers.values())


def test_follower_link_cut_for_3_s_falls_back_and_rejoins(hosts: tuple[str, Domain], tmp_path: Path) -> None:
    prefix, domain = hosts
    sc_path = truncate_scenario(PAPER, 20.0, tmp_path / "scenario.yaml")
    sc = load_scenario(sc_path)
    dt = sc.controller.dt
    run = _run(prefix, domain, sc_path, tmp_path, "realtime")
    sim_log = tmp_path / "simulator.log"
    try:
        run.start()
        end = time.monotonic() + 60.0
        while "every node ready" not in (sim_log.read_text(encoding="utf-8") if sim_log.exists() else ""):
            assert time.monotonic() < end, run.logs()
            time.sleep(0.1)
        time.sleep(6.0)  # realtime: t ~ 6 s
        subprocess.run([NETNS, "cut", prefix, "2"], check=True)
        time.sleep(3.0)
        subprocess.run([NETNS, "join", prefix, "2"], check=True)
        code = run.wait(60.0)
        run.wait_reports(10.0)
        alive = [p.name for p in run.procs if p.returncode is None]
    finally:
        run.stop()
    assert code == 0, run.logs()
    assert sorted(alive) == ["follower F1", "follower F2", "leader", "sensor_emulator"]  # no crash
    rep = run.report()
    f1 = sc.names.index("F1")
    src = rep.source[:, f1]
    out = np.flatnonzero(src == 2)
    assert out.size >= 15  # F1's vehicle flew straight for most of the 3 s cut (after the 0.5 s hold)
    k0, k1 = int(out[0]), int(out[-1]) + 1
    assert 30 <= k0 <= 120 and k1 - k0 <= 80  # one outage, ~6 s in, the 3 s cut and the reconnection
    assert set(src[k0:k1].tolist()) == {2}
    np.testing.assert_array_equal(rep.commands[k0:k1, f1], 0.0)
    assert (src[k1:] == 0).mean() > 0.5  # its own commands again after the link is back
    # F1 missed the steps of the cut and went on with the newest; F2 lost F1's intent, then had it back
    assert rep.followers["F1"]["skipped_steps"] >= 15
    f2_links = [s for s in rep.followers["F2"]["switches"] if s.get("link") == "F1"]
    assert [s["state"] for s in f2_links][:2] == ["lost", "up"]
    mm = mission_metrics(sc, rep.states, rep.commands)
    sep = min(m["team_min_distance_m"] for m in mm)
    assert sep > sc.controller.collision_radius
    print(f"link cut: F1 straight from t = {k0 * dt:.1f} s to {k1 * dt:.1f} s ({k1 - k0} steps), skipped "
          f"{rep.followers['F1']['skipped_steps']} steps, F2 link switches {f2_links}, min separation {sep:.2f} m, "
          f"F1 terminal range error {mm[-1]['followers']['F1']['terminal_range_error_m']:.2f} m")
