"""Wind across processes (docs/wind.md): the simulator node flies the scenario's ``wind`` through ``make_truth`` as
``run_scenario`` does (the gusts seeded from the flight's seed and the vehicle's index), the sensor emulator node
gives each follower its velocity over the steady air mass on its nav topic (core ``world.own_states`` and
``nav_orientation``, the floats the in-process followers get): lockstep equals the in-process flight bit for bit,
point mass and JSBSim; a bad ``wind`` key is one line, exit 2, before anything flies."""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from nmpc_formation.core.scenario import load_scenario
from nmpc_formation.core.simulator import run_scenario
from nmpc_formation.core.world import canonical_states, own_states
from support.faults.system import Domain
from support.paths import ROOT
from support.procs import command_lines_of, run_formation

pytestmark = pytest.mark.ros
SCENARIOS = ROOT / "config" / "scenarios"


def _windy(tmp_path: Path, base: str, wind: dict[str, Any], **sensors: object) -> Path:
    doc = yaml.safe_load((SCENARIOS / base).read_text(encoding="utf-8"))
    doc["wind"] = wind
    doc.setdefault("sensors", {}).update(sensors)
    f = tmp_path / f"windy_{base}"
    f.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    return f


def _assert_lockstep_is_in_process(run_dir: Path, mode: str) -> tuple[Any, Any]:
    """The simulator's states and applied commands are run_scenario's bit for bit; every command was fresh."""
    sc = load_scenario(run_dir / "scenario.yaml")  # the launcher's copy, cut to --duration
    ref = run_scenario(sc, mode)
    rep = np.load(run_dir / "simulator.npz")
    assert rep["states"].shape == ref.states.shape
    assert np.array_equal(rep["states"], ref.states) and np.array_equal(rep["commands"], ref.commands)
    assert (rep["command_source"] == 0).all()  # nothing held, nothing lost
    return sc, ref


def test_lockstep_in_a_steady_wind_and_light_turbulence_equals_in_process_bit_for_bit(domain_id: int,
                                                                                      tmp_path: Path) -> None:
    """paper.yaml to 30 s in 5 m/s from the north, 3 m/s from the west, light turbulence, a 200 deg field of view
    (about the heading over the air mass), recorded: run_scenario's flight bit for bit; every follower's nav message
    decodes to its velocity over the steady air mass (not its ground track: the crab is there), float for float."""
    from nmpc_formation.bag.reader import open_bag
    from nmpc_formation.interfaces import codec, topics

    wind = {"north_mps": -5.0, "east_mps": 3.0, "turbulence": "light"}
    path = _windy(tmp_path, "paper.yaml", wind, fov_deg=200.0)
    run_dir, bag = tmp_path / "run", tmp_path / "bag"
    res = run_formation(["--scenario", str(path), "--duration", "30", "--mode", "nmpcf-m", "--record", str(bag)],
                        domain_id, run_dir)
    assert res.returncode == 0, res.stdout + res.stderr
    sc, ref = _assert_lockstep_is_in_process(run_dir, "nmpcf-m")
    assert sc.wind is not None and sc.wind.turbulence == "light" and sc.sensors.fov < 2.0 * math.pi
    assert ref.meta["truth"]["wind"]["gust_max_mps"] > 0.3  # gusts flown  # type: ignore[index]
    calm = run_scenario(dataclasses.replace(sc, wind=None), "nmpcf-m")
    drift = ref.states[-1, 0, :2] - calm.states[-1, 0, :2]  # the leader, carried by the steady wind for 30 s
    assert np.abs(drift - 30.0 * np.array([3.0, -5.0])).max() < 20.0, drift
    navs = {f.name: {} for f in sc.followers}  # type: dict[str, dict[int, np.ndarray]]
    with open_bag(bag) as r:
        for conn, _, raw in r.messages([topics.nav(f) for f in navs]):
            name = next(f for f in navs if topics.nav(f) == conn.topic)
            k, own = codec.nav_from_msg(r.decode(raw, conn.msgtype), name, sc.controller.dt)
            navs[name][k] = own
    crab = 0.0
    for i, f in enumerate(sc.followers, start=1):
        assert len(navs[f.name]) == sc.steps + 1, len(navs[f.name])
        for k, own in navs[f.name].items():
            seen = canonical_states(ref.states[k])
            want = own_states(seen, sc.wind)
            assert want is not None and own.tolist() == want[i].tolist(), (f.name, k, own, want[i])
            crab = max(crab, abs(math.remainder(own[1] - seen[i, 3], 2.0 * math.pi)))
    assert crab > math.radians(5.0), math.degrees(crab)  # the heading over the air mass, not the ground track
    assert command_lines_of(str(tmp_path)) == []


def test_lockstep_cubs_in_a_steady_wind_and_light_turbulence_equal_in_process_bit_for_bit(domain_id: int,
                                                                                          tmp_path: Path) -> None:
    """paper_jsbsim.yaml to 10 s in 5 m/s from the north and light turbulence (JSBSim's own, each aircraft seeded
    from the scenario's seed and its index): run_scenario's flight bit for bit."""
    pytest.importorskip("jsbsim")
    path = _windy(tmp_path, "paper_jsbsim.yaml", {"north_mps": -5.0, "turbulence": "light"})
    run_dir = tmp_path / "run"
    res = run_formation(["--scenario", str(path), "--duration", "10"], domain_id, run_dir)
    assert res.returncode == 0, res.stdout + res.stderr
    sc, ref = _assert_lockstep_is_in_process(run_dir, "auto")
    assert sc.truth.model == "jsbsim" and sc.steps == 100
    calm = run_scenario(dataclasses.replace(sc, wind=None), "auto")
    assert np.abs(ref.states[-1, :, 1] - calm.states[-1, :, 1]).max() > 40.0  # 10 s of 5 m/s south: it flew in it
    assert command_lines_of(str(tmp_path)) == []


@pytest.mark.parametrize(("wind", "says"), [({"turbulence": "gale"}, "wind.turbulence"),
                                            ({"north_mps": "fast"}, "wind.north_mps"),
                                            ({"gusts": 1.0}, "gusts")])
def test_a_bad_wind_key_stops_the_simulator_node_in_one_line(tmp_path: Path, module_domain: Domain,
                                                             wind: dict[str, Any], says: str) -> None:
    """The loader's line (key, value, what is allowed), through the node's parameters: exit 2, no traceback."""
    f = _windy(tmp_path, "paper.yaml", wind)
    argv = [sys.executable, "-m", "nmpc_formation.ros.simulator_node", "--ros-args", "--params-file",
            str(ROOT / "config" / "ros" / "simulator.yaml"), "-p", f"scenario:={f}"]
    res = subprocess.run(argv, env=module_domain.env, capture_output=True, text=True, timeout=60, cwd=str(ROOT))
    lines = [x for x in res.stderr.splitlines() if x.strip()]
    assert res.returncode == 2 and "Traceback" not in res.stderr, res.stderr
    assert len(lines) == 1 and says in lines[0] and str(f) in lines[0], lines


def test_a_bad_wind_key_stops_the_launcher_in_one_line(domain_id: int, tmp_path: Path) -> None:
    f = _windy(tmp_path, "paper.yaml", {"turbulence": "gale"})
    res = run_formation(["--scenario", str(f)], domain_id, tmp_path / "run", timeout=60.0)
    out = [x for x in (res.stdout + res.stderr).splitlines() if x.strip()]
    assert res.returncode == 2, res.stdout + res.stderr
    assert len(out) == 1 and "wind.turbulence" in out[0] and "'gale'" in out[0], out
    assert not (tmp_path / "run" / "simulator.npz").exists()
