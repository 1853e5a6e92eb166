"""Intent from where it should not come: a second publisher on an intent topic (issue 5, item 5).

Without DDS security anyone who can reach the domain may publish on /leader/intent. What stops what:
* validation (faults.mutate intent mutations: NaN, > 3 g, wrong frame or joint, uneven times, off-grid
  stamps): a rogue process sending hundreds of wild intents is refused message by message, counted, and
  the follower flies exactly as without it;
* a plausible lie (well-formed, in bounds, the current stamp) passes validation and changes the flight:
  validation cannot stop it (RELIABILITY.md, docs/security.md);
* another ROS_DOMAIN_ID: a rogue there never matches;
* ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST: a rogue on another host (network namespace) never matches,
  while one on the same host does.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from trajectory_msgs.msg import MultiDOFJointTrajectory

from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.interfaces import topics
from nmpc_formation.launch import truncate_scenario
from nmpc_formation.ros import convert, qos
from support.faults.harness import FollowerHarness
from support.faults.system import Domain, python_module
from support.paths import ROOT

pytestmark = pytest.mark.ros

PAPER = str(ROOT / "config" / "scenarios" / "paper.yaml")
NETNS = str(ROOT / "scripts" / "netns_hosts.sh")



def _rogue(sc_path: str, env: dict[str, str], *args: str) -> subprocess.Popen[str]:
    return subprocess.Popen(python_module("support.faults.rogue", "--scenario", sc_path, *args), env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=str(ROOT))


def _result(p: subprocess.Popen[str], timeout: float = 60.0) -> dict[str, int]:
    out, err = p.communicate(timeout=timeout)
    assert p.returncode == 0, err
    return json.loads(out.strip().splitlines()[-1])


def test_wild_rogue_refused_counted_and_other_domain_unseen(tmp_path: Path, domain: Domain) -> None:
    sc_path = truncate_scenario(PAPER, 12.0, tmp_path / "scenario.yaml")
    sc = load_scenario(sc_path)
    other = Domain()
    rogues: list[subprocess.Popen[str]] = []
    try:
        with FollowerHarness(sc_path, "F1", tmp_path, domain.env) as h:
            wild = _rogue(sc_path, domain.env, "--mode", "wild", "--count", "300", "--rate", "100")
            elsewhere = _rogue(sc_path, other.env, "--mode", "plausible", "--count", "50", "--rate", "100",
                               "--wait-s", "4")
            rogues = [wild, elsewhere]

            def before(h: FollowerHarness, k: int) -> None:
                if k == 60:  # the wild rogue has sent everything and it was acknowledged
                    h.spin_until(lambda: wild.poll() is not None, 60.0, "the rogue to finish")
            res = h.run(before=before)
        got_wild, got_else = _result(wild), _result(elsewhere)
    finally:
        for p in rogues:
            if p.poll() is None:
                p.kill()
                p.wait()
        other.close()
    assert got_wild["matched"] == 1 and got_wild["sent"] == 300 and got_wild["acked"] is True
    assert got_else == {"mode": "plausible", "sent": 0, "received": 0, "matched": 0}  # another domain: unseen
    assert res.report["rejected_by_input"] == {"intent:leader": 300}
    assert int(res.diag[sc.steps - 1]["rejected_inputs"]) == 300
    np.testing.assert_array_equal(res.commands, run_scenario(sc, "auto").commands)


def test_plausible_lie_on_the_intent_topic_is_accepted(tmp_path: Path, domain: Domain) -> None:
    """A second writer on /leader/intent sends, after the leader's own, a well-formed intent of the same
    step that claims a 1 g turn (the leader flies Eq. 37): accepted, no counter moves, the flight changes."""
    sc_path = truncate_scenario(PAPER, 12.0, tmp_path / "scenario.yaml")
    sc = load_scenario(sc_path)
    lie = np.tile([0.0, 9.81], (sc.controller.horizon, 1))
    with FollowerHarness(sc_path, "F1", tmp_path, domain.env) as h:
        second = h.node.create_publisher(MultiDOFJointTrajectory, topics.intent("leader"), qos.INTENT)

        def after_intents(h: FollowerHarness, k: int) -> None:
            if 40 <= k < 80:
                second.publish(convert.intent_to_msg("leader", k, sc.controller.dt, lie))
        res = h.run(after_intents=after_intents)
    ref = run_scenario(sc, "auto").commands
    du = np.abs(res.commands[:, 1] - ref[:, 1]).max(axis=1)
    assert res.report["rejected_inputs"] == 0
    np.testing.assert_array_equal(res.commands[:40], ref[:40])  # the same flight up to the lie
    assert du[40:80].max() > 0.5  # then F1 flies for a leader that is not there
    assert np.abs(res.commands[:, 1]).max() <= sc.controller.u_max
    print(f"plausible lie (1 g turn) at steps 40-79: F1 command off by up to {du.max():.2f} m/s^2, "
          f"{int((du > 0.01).sum())} steps differ, rejected {res.report['rejected_inputs']}")


@pytest.fixture()
def hosts(domain: Domain):
    prefix = f"ri{domain.id}"
    subprocess.run([NETNS, "down", prefix], check=True)
    subprocess.run([NETNS, "up", prefix, "2", str(100 + domain.id)], check=True)
    try:
        yield prefix
    finally:
        subprocess.run([NETNS, "down", prefix], check=True)
        left = subprocess.run([NETNS, "list", prefix], capture_output=True, text=True, check=True).stdout
        assert left.strip() == ""


def test_discovery_range_localhost_stops_a_rogue_on_another_host(tmp_path: Path, domain: Domain,
                                                                  hosts: str) -> None:
    sc_path = truncate_scenario(PAPER, 12.0, tmp_path / "scenario.yaml")

    def on(host: int, rng: str, *args: str) -> subprocess.Popen[str]:
        env = dict(domain.env, ROS_AUTOMATIC_DISCOVERY_RANGE=rng)
        return subprocess.Popen([NETNS, "exec", hosts, str(host), sys.executable, "-m", "support.faults.rogue",
                                 "--scenario", sc_path, *args], env=env, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True, cwd=str(ROOT))
    procs = []
    try:
        # host 1: two victims listening on /leader/intent, one localhost-only, one subnet
        local = on(1, "LOCALHOST", "--mode", "listen", "--seconds", "12")
        subnet = on(1, "SUBNET", "--mode", "listen", "--seconds", "12")
        # host 2: a rogue with the default range; host 1: a rogue with localhost range
        remote_rogue = on(2, "SUBNET", "--mode", "plausible", "--count", "30", "--rate", "20", "--wait-s", "8")
        local_rogue = on(1, "LOCALHOST", "--mode", "plausible", "--count", "20", "--rate", "20", "--wait-s", "8",
                         "--matches", "2")
        procs = [local, subnet, remote_rogue, local_rogue]
        res = {name: _result(p, 60.0) for name, p in
               zip(("local", "subnet", "remote_rogue", "local_rogue"), procs)}
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait()
    # the remote rogue reached the subnet victim only; the localhost victim heard only its own host
    assert res["remote_rogue"]["matched"] == 1 and res["remote_rogue"]["sent"] == 30
    assert res["local_rogue"]["matched"] == 2
    assert res["local"]["matched"] == 1 and res["local"]["received"] == res["local_rogue"]["sent"] == 20
    assert res["subnet"]["matched"] == 2 and res["subnet"]["received"] == 50
    print(res)
