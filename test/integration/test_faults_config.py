"""Bad configuration: every parameter of every node and every scenario key, each with invalid values.

Each must stop the node or tool with a non-zero exit status (2; the recorder 1) and one line naming the key, the value and what is
allowed. Node parameters: the list of keys comes from config/ros/<node>.yaml (a new parameter without a
bad value below fails the test); each bad value is given on the command line (``--ros-args -p``) and the
node is constructed in this process, which is where the nodes validate (main() prints the error as one
line and exits 2: checked once per node in real processes, in parallel). Scenario keys: every leaf and
mapping of paper.yaml, through formation-sim's main().
"""

from __future__ import annotations

import copy
import importlib
import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
import rclpy
import yaml

from nmpc_formation.cli import sim
from support.faults.system import Domain
from support.paths import ROOT

pytestmark = pytest.mark.ros

PAPER = ROOT / "config" / "scenarios" / "paper.yaml"

NODES = {  # config file -> (module, class, required extra parameters, exception type main() turns into one line)
    "simulator": ("ros.simulator_node", "SimulatorNode", []),
    "leader": ("ros.leader_node", "LeaderNode", []),
    "follower": ("ros.follower_node", "FollowerNode", ["name:=F1"]),
    "sensor_emulator": ("ros.sensor_emulator_node", "SensorEmulatorNode", []),
    "recorder": ("bag.recorder_node", "RecorderNode", []),
}

BAD: dict[str, dict[str, list[str]]] = {  # -p values (YAML) that must be refused
    "simulator": {
        "scenario": ["/nonexistent/paper.yaml", "42"],
        "timing": ["sometimes", "3"],
        "command_hold_s": ["-1.0", "abc", ".nan"],
        "command_timeout_s": ["0.0", "-2.0", ".inf"],
        "silent_wait_s": ["-1.0", "abc", ".nan"],
        "ready_timeout_s": ["0.0", "abc"],
        "settle_s": ["-0.1", "[1.0]"],
        "realtime_factor": ["0.0", ".inf", "-1.0"],
        "lockstep_pace": ["-1.0", ".inf", "abc"],
        "deadline_s": ["-1.0", "abc"],
        "executor": ["threads", "3"],
        "report_path": ["42"],
        "wait_for": ["[1, 2]", "leader"],
    },
    "leader": {
        "scenario": ["/nonexistent/paper.yaml"],
        "timing": ["sometimes"],
        "intent_enabled": ["maybe", "1"],
        "comm_failure_at_s": ["-5.0", "abc", ".nan"],
        "report_path": ["42"],
        "slot_min_interval_s": ["-1.0", "abc", ".nan"],
        "sensor_grace_s": ["-1.0", "0.0", "abc"],
    },
    "follower": {
        "scenario": ["/nonexistent/paper.yaml"],
        "timing": ["sometimes"],
        "name": ["F9", "leader"],
        "slot": ["F9"],
        "mode": ["fast", "1"],
        "communication": ["maybe", "2"],
        "comm_failure_at_s": ["-2.0", "abc"],
        "intent_timeout_s": ["0.0", "-1.0"],
        "intent_grace_s": ["-1.0", "0.0"],
        "publish_plan": ["maybe", "2"],
        "sensor_grace_s": ["-1.0", "0.0", "abc"],
        "diagnostics_period_s": ["-1.0", "abc", ".nan"],
        "report_path": ["42"],
        "trigger": ["sometimes", "1"],
        "executor": ["threads", "1"],
        "max_range_m": ["0.0", "5000.0", "abc"],  # 5000 m: below the scenario's sensors.max_range_m
        "max_speed_mps": ["0.0", "-1.0", ".inf"],
    },
    "sensor_emulator": {
        "scenario": ["/nonexistent/paper.yaml"],
        "timing": ["sometimes"],
        "seed": ["1.5", "-2", "abc"],
        "report_path": ["42"],
        "executor": ["threads", "1"],
        "publish_order": ["[F1,F1]", "[F9,F1]", "[1,2]"],  # (the paper's followers are F1 and F2)
    },
    "recorder": {
        "path": ["''", "/proc/nonexistent_dir/bag"],
        "storage": ["csv", "1"],
        "topics": ["[1, 2]", "abc"],
        "exclude": ["[1]", "5"],
        "overwrite": ["maybe"],
        "depth": ["0", "-5", "abc"],
        "discovery_period_s": ["0.0", "abc"],
        "timestamp": ["never"],
        "announce_ready": ["maybe"],
        "compression": ["gzip", "1"],
        "flush_period_s": ["-1.0", "abc", "61.0"],
        "max_bag_duration_s": ["-1.0", ".inf"],
        "max_bag_size_mib": ["-1.0", "abc"],
    },
}


def _keys(node: str) -> list[str]:
    doc = yaml.safe_load((ROOT / "config" / "ros" / f"{node}.yaml").read_text(encoding="utf-8"))
    (section,) = doc.values()
    return sorted(section["ros__parameters"])


CASES = [(node, key, value) for node in NODES for key in _keys(node) for value in BAD[node].get(key, [None])]



def _unquote(value: str) -> str:
    return value.strip("'")


@pytest.mark.parametrize(("node", "key", "value"), CASES, ids=[f"{n}.{k}={v}" for n, k, v in CASES])
def test_bad_node_parameter_refused_in_one_line(node: str, key: str, value: str | None, tmp_path: Path,
                                                module_domain: Domain, monkeypatch: pytest.MonkeyPatch) -> None:
    assert value is not None, f"no bad value listed for parameter '{key}' of {node}: add one to BAD"
    module, cls, extra = NODES[node]
    monkeypatch.chdir(ROOT)
    args = ["--ros-args", "--params-file", str(ROOT / "config" / "ros" / f"{node}.yaml")]
    if node == "recorder" and key != "path":
        args += ["-p", f"path:={tmp_path / 'bag'}"]
    for e in extra:
        if not e.startswith(f"{key}:="):
            args += ["-p", e]
    args += ["-p", f"{key}:={value}"]
    mod = importlib.import_module(f"nmpc_formation.{module}")
    rclpy.init(args=["node", *args])
    built = None
    try:
        try:
            built = getattr(mod, cls)()
        except Exception as exc:  # noqa: BLE001 - which one is the point of the test
            err = exc
        else:
            err = None
    finally:
        if built is not None:
            built.destroy_node()
        rclpy.try_shutdown()
    assert err is not None, f"{node}: parameter '{key}' = {value} was accepted"
    # main() prints str(exc) as the one line for these exception types, and a traceback for any other
    handled = _handled_by_main(node)
    assert isinstance(err, handled), f"{node}: '{key}' = {value}: {type(err).__name__} would be a traceback: {err}"
    line = str(err)
    assert "\n" not in line.strip(), line
    assert f"'{key}'" in line or f"{key} " in line, line
    shown = _unquote(value)
    assert shown in line or repr(yaml.safe_load(value)) in line, line
    assert "must" in line or "cannot" in line or "is empty" in line, line


def _handled_by_main(node: str) -> tuple[type[BaseException], ...]:
    from nmpc_formation.core.errors import FormationError
    if node == "recorder":
        from nmpc_formation.bag.errors import BagError
        return (BagError,)
    return (FormationError,)


@pytest.mark.parametrize("node", list(NODES))
def test_one_real_process_per_node_exits_2_with_one_line(node: str, module_domain: Domain) -> None:
    """The constructor's error becomes a non-zero exit and one line on stderr (one key per node)."""
    module, _, extra = NODES[node]
    key = {"recorder": "storage"}.get(node, "timing")
    argv = [sys.executable, "-m", f"nmpc_formation.{module}", "--ros-args", "--params-file",
            str(ROOT / "config" / "ros" / f"{node}.yaml"), "-p", f"{key}:=sometimes", "-p", "path:=/tmp/x"]
    for e in extra:
        argv += ["-p", e]
    res = subprocess.run(argv, env=module_domain.env, capture_output=True, text=True, timeout=60, cwd=str(ROOT))
    lines = [x for x in res.stderr.splitlines() if x.strip()]
    assert res.returncode == (1 if node == "recorder" else 2), res.stderr  # the recorder's usage error is 1
    assert len(lines) == 1 and f"'{key}'" in lines[0] and "'sometimes'" in lines[0], res.stderr


# --- scenario keys, through formation-sim ---------------------------------------------------------------

def _leaves(node: Any, path: str = "") -> list[tuple[str, tuple[Any, ...]]]:
    """(key path as the errors spell it, access path) of every entry of the scenario document."""
    out = []
    if isinstance(node, dict):
        for k, v in node.items():
            p = f"{path}.{k}" if path else str(k)
            out.append((p, (k,)))
            out += [(q, (k, *a)) for q, a in _leaves(v, p)]
    elif isinstance(node, list) and node and isinstance(node[0], dict):
        for i, v in enumerate(node):
            p = f"{path}[{i}]"
            out += [(q, (i, *a)) for q, a in _leaves(v, p)]
    return out


SCENARIO = yaml.safe_load(PAPER.read_text(encoding="utf-8"))
FREE_TEXT = {"name", "description", "reference"}
"""Keys whose any string is valid (labels) or that are printed only (the published reference values)."""
RANGE_BAD: dict[str, list[Any]] = {  # values of the right type but out of range, by last key
    "duration_s": [0.0, -1.0, 150.05], "seed": [-1, 1.5], "initial": [[0.0, 0.0, 1.0, 2.0], [30.0, 0.0, 1.0]],
    "type": ["square"], "tau_s": [0.0], "value": [math.inf], "start_s": [5.0], "end_s": [1000.0],
    "rho_d_m": [0.0, -70.0], "theta_d_deg": [200.0], "dt_s": [0.0, -0.1], "horizon_steps": [0, 2.5],
    "u_max_g": [0.0, math.inf], "p0_diag": [[1.0], [-1.0, 5.0]], "collision_radius_m": [-1.0], "mu": [-1.0],
    "tolerance": [0.0, 1.0], "max_iterations": [0], "method": ["newton"], "range_noise_m": [-1.0],
    "los_noise_deg": [-0.5, 180.0], "dropout_probability": [1.0, -0.1], "rates": ["guessed"],
    "failure_at_s": [-3.0], "truth_substeps": [0], "amplitude": [math.nan], "c": [math.inf],
    "omega_radps": [math.inf], "phi_rad": [math.inf], "missions": [[]], "followers": [{}],
}
UPPER_BAD: dict[str, list[Any]] = {  # finite values above each key's upper bound (issue 10 item 5)
    "duration_s": [1e6], "seed": [2**40], "initial": [[1e3, 0.0, 0.0, 0.0], [30.0, 0.0, 1e6, 0.0]],
    "value": [1e3], "rho_d_m": [1e5], "dt_s": [1e-10, 1e-300, 2.0], "horizon_steps": [100000, 10**9],
    "u_max_g": [50.0], "p0_diag": [[1.0, 1e12]], "collision_radius_m": [1e5], "mu": [1e12], "mu_speed": [1e12],
    "speed_min_mps": [1e3, 61.0], "speed_max_mps": [1e3], "max_iterations": [10**6], "range_noise_m": [1e5],
    "los_noise_deg": [90.0], "failure_at_s": [1e7], "truth_substeps": [10**9], "amplitude": [1e4], "c": [1e4],
    "omega_radps": [1e4], "phi_rad": [100.0],
}
for _k, _v in UPPER_BAD.items():
    RANGE_BAD[_k] = RANGE_BAD.get(_k, []) + _v
SCENARIO_CASES = []
for _path, _access in _leaves(SCENARIO):
    _last = str(_access[-1])
    if _last in FREE_TEXT or _path.startswith("reference"):
        continue
    for _bad in ["abc", *RANGE_BAD.get(_last, [])]:
        SCENARIO_CASES.append((_path, _access, _bad))
    if _last in ("leader", "tangential", "controller", "sensors", "communication", "F1", "slots"):
        SCENARIO_CASES.append((f"{_path}.surplus_key", (*_access, "surplus_key"), 1.0))


def _set(doc: Any, access: tuple[Any, ...], value: Any) -> None:
    for a in access[:-1]:
        doc = doc[a]
    doc[access[-1]] = value


@pytest.mark.parametrize(("path", "access", "bad"), SCENARIO_CASES,
                         ids=[f"{p}={b!r}" for p, _, b in SCENARIO_CASES])
def test_bad_scenario_key_refused_in_one_line(path: str, access: tuple[Any, ...], bad: Any, tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    doc = copy.deepcopy(SCENARIO)
    _set(doc, access, bad)
    f = tmp_path / "bad.yaml"
    f.write_text(yaml.safe_dump(doc), encoding="utf-8")
    code = sim.main(["--scenario", str(f), "--quiet"])
    err = capsys.readouterr().err
    lines = [x for x in err.splitlines() if x.strip()]
    assert code == 2, f"{path} = {bad!r} accepted (exit {code})"
    assert len(lines) == 1, err
    head = path.rsplit(".", 1)[0] if path.endswith("surplus_key") else path
    assert f"'{head}" in lines[0] or f"'{path}'" in lines[0], lines[0]
    assert "must be" in lines[0] or "allowed here" in lines[0], lines[0]


def test_formation_sim_process_exits_2_with_one_line(tmp_path: Path) -> None:
    doc = copy.deepcopy(SCENARIO)
    doc["controller"]["horizon_steps"] = 0
    f = tmp_path / "bad.yaml"
    f.write_text(yaml.safe_dump(doc), encoding="utf-8")
    res = subprocess.run([str(ROOT / ".venv" / "bin" / "formation-sim"), "--scenario", str(f)],
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 2
    assert res.stderr.strip() == (f"formation-sim: scenario {f}: key 'controller.horizon_steps' = 0: "
                                  "must be an integer in [1, 1000]")


@pytest.mark.parametrize("argv,names", [
    (["--kill", "F9@3"], "--kill 'F9@3'"), (["--kill", "F1"], "--kill 'F1'"),
    (["--kill", "F1@-1"], "--kill 'F1@-1'"), (["--kill", "F1@inf"], "--kill 'F1@inf'"),
    (["--kill", "leader@soon"], "--kill 'leader@soon'"), (["--restart-after", "-1"], "--restart-after -1"),
    (["--realtime-factor", "2"], "--realtime-factor 2"), (["--realtime", "--realtime-factor", "0"], "--realtime-factor 0"),
], ids=lambda x: " ".join(x) if isinstance(x, list) else "")
def test_launcher_fault_options_refused_with_the_option_and_what_is_allowed(
        argv: list[str], names: str, capsys: pytest.CaptureFixture[str]) -> None:
    from nmpc_formation.launch import run

    try:
        code = run.main(["--scenario", str(ROOT / "config" / "scenarios" / "paper.yaml"), *argv])
    except SystemExit as exc:  # argparse's own refusals
        code = exc.code
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert code == 2
    assert names in last and "must be" in last, last


# --- issue 10 item 5: what escaped the one line (a traceback, exit 1, a hang, results lost) ---------

UNWRITABLE = "/proc/nonexistent_dir/out.json"  # not creatable, also for root


def _write(tmp_path: Path, name: str, content: bytes) -> Path:
    f = tmp_path / name
    f.write_bytes(content)
    return f


def _bad_files(tmp_path: Path) -> dict[str, tuple[Path, str]]:
    """name -> (file, what the one line must say)."""
    text = PAPER.read_text(encoding="utf-8")
    speed = text.replace("controller:\n", "controller:\n  speed_min_mps: 70.0\n", 1)
    assert speed != text
    return {
        "latin-1": (_write(tmp_path, "latin1.yaml", "name: caf\xe9\n".encode("latin-1")), "is not UTF-8"),
        "deep": (_write(tmp_path, "deep.yaml", b"a: " + b"[" * 5000 + b"]" * 5000), "nested too deeply"),
        "duplicate": (_write(tmp_path, "dup.yaml", (text + "seed: 3\n").encode()), "key 'seed' at line"),
        "speed": (_write(tmp_path, "speed.yaml", speed.encode()), "key 'controller.speed_min_mps' = 70.0"),
        **_unphysical_files(tmp_path),
    }


def _unphysical_files(tmp_path: Path) -> dict[str, tuple[Path, str]]:
    """Issue 25: files every key of which is allowed, that no vehicle can fly (the loader's physics checks)."""
    doc = yaml.safe_load(PAPER.read_text(encoding="utf-8"))
    on_leader = copy.deepcopy(doc)
    on_leader["followers"]["F1"]["initial"] = list(doc["leader"]["initial"])
    fast = copy.deepcopy(doc)
    fast["leader"]["acceleration"]["normal"]["amplitude"] = 100.0
    return {
        "on-leader": (_write(tmp_path, "on_leader.yaml", yaml.safe_dump(on_leader).encode()),
                      "vehicles leader and F1 start 0 m apart, inside R_c = 30 m"),
        "beyond-u-max": (_write(tmp_path, "fast.yaml", yaml.safe_dump(fast).encode()),
                         "profile 'leader.acceleration.normal' peaks at 86.86 m/s^2 (t = 1.5 s), beyond u_max = 19.62"),
    }


@pytest.mark.parametrize("node", ["follower", "simulator"])
def test_a_follower_on_the_leader_stops_the_node_process_with_one_line_not_a_traceback(
        node: str, tmp_path: Path, module_domain: Domain) -> None:
    """Issue 25: both followers died with ZeroDivisionError in core.world.seen_at_start at start."""
    f, says = _unphysical_files(tmp_path)["on-leader"]
    module, _, extra = NODES[node]
    argv = [sys.executable, "-m", f"nmpc_formation.{module}", "--ros-args", "--params-file",
            str(ROOT / "config" / "ros" / f"{node}.yaml"), "-p", f"scenario:={f}"]
    for e in extra:
        argv += ["-p", e]
    res = subprocess.run(argv, env=module_domain.env, capture_output=True, text=True, timeout=60, cwd=str(ROOT))
    lines = [x for x in res.stderr.splitlines() if x.strip()]
    assert res.returncode == 2 and "Traceback" not in res.stderr, res.stderr
    assert len(lines) == 1 and lines[0].startswith(f"{node}: scenario {f}: ") and says in lines[0], lines


@pytest.mark.parametrize("case", ["latin-1", "deep", "duplicate", "speed", "on-leader", "beyond-u-max"])
def test_bad_scenario_files_exit_2_with_one_line_in_both_tools(case: str, tmp_path: Path, module_domain: Domain) -> None:
    f, says = _bad_files(tmp_path)[case]
    for argv in ([str(ROOT / ".venv" / "bin" / "formation-sim"), "--scenario", str(f)],
                 [sys.executable, "-m", "nmpc_formation.launch", "--scenario", str(f)]):
        res = subprocess.run(argv, capture_output=True, text=True, timeout=60, env=module_domain.env, cwd=str(ROOT))
        lines = [x for x in res.stderr.splitlines() if x.strip()]
        assert res.returncode == 2, res.stderr
        assert "Traceback" not in res.stderr and len(lines) == 1, res.stderr
        assert f"scenario {f}: " in lines[0] and says in lines[0], lines[0]


def _sim(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    try:
        code = sim.main(argv)
    except SystemExit as exc:  # argparse's own refusals
        code = exc.code
    return code, capsys.readouterr().err


@pytest.mark.parametrize("opt", ["--json", "--csv"])
def test_formation_sim_refuses_an_unwritable_output_before_the_run(opt: str, capsys: pytest.CaptureFixture[str]) -> None:
    # was found after the whole run: its results lost
    code, err = _sim(["--scenario", str(PAPER), "--quiet", opt, UNWRITABLE], capsys)
    assert code == 2
    assert err.strip() == (f"formation-sim: {opt} {UNWRITABLE}: its folder cannot be created (No such file or "
                           "directory): must be a writable file path"), err


def test_formation_sim_refuses_a_negative_seed_naming_the_option(capsys: pytest.CaptureFixture[str]) -> None:
    code, err = _sim(["--scenario", str(PAPER), "--quiet", "--seed", "-1"], capsys)
    assert code == 2
    assert err.strip().splitlines()[-1].endswith("--seed -1: must be an integer in [0, 2^32 - 1]"), err


def _launch(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str]:
    from nmpc_formation.launch import run

    try:
        code = run.main(["--scenario", str(PAPER), *argv])
    except SystemExit as exc:  # argparse's own refusals
        code = exc.code
    return code, capsys.readouterr().err.strip().splitlines()[-1]


@pytest.mark.parametrize(("argv", "last"), [
    (["--collision-radius", "nan"], "--collision-radius nan: must be a distance in [0, 1000] m"),
    (["--collision-radius", "-5"], "--collision-radius -5.0: must be a distance in [0, 1000] m"),
    (["--collision-radius", "1e9"], "--collision-radius 1000000000.0: must be a distance in [0, 1000] m"),
    (["--duration", "1e-9"], "run_formation: --duration 1e-09: must be a whole number >= 1 of sampling times "
                             "(controller.dt_s = 0.1 s)"),
    (["--duration", "0.15"], "run_formation: --duration 0.15: must be a whole number >= 1 of sampling times "
                             "(controller.dt_s = 0.1 s)"),
    (["--duration", "nan"], "--duration nan: must be in (0, 86400] s"),
    (["--duration", "1e6"], "--duration 1000000.0: must be in (0, 86400] s"),
    (["--duration", "1", "--log-dir", "/proc/nonexistent_dir/logs"],
     "run_formation: --log-dir /proc/nonexistent_dir/logs: cannot be created (No such file or directory): "
     "must be a writable folder"),
    (["--duration", "1", "--json", UNWRITABLE],  # was found after the flight: its results lost
     f"run_formation: --json {UNWRITABLE}: its folder cannot be created (No such file or directory): "
     "must be a writable file path"),
    (["--comm-failure-at", "1e9"], "--comm-failure-at 1000000000.0: must be a time in [0, 86400] s or inf"),
    (["--restart-after", "1e9"], "--restart-after 1000000000.0: must be a wall time in [0, 3600] s"),
    (["--realtime", "--realtime-factor", "1e9"], "--realtime-factor 1000000000.0: must be > 0 and <= 1000, with --realtime"),
    (["--pace", "0"], "--pace 0.0: must be > 0 and <= 1000, in lockstep (not with --realtime: there "
                      "--realtime-factor sets the pace)"),
    (["--realtime", "--pace", "2"], "--pace 2.0: must be > 0 and <= 1000, in lockstep (not with --realtime: there "
                                    "--realtime-factor sets the pace)"),
], ids=lambda x: " ".join(x) if isinstance(x, list) else "")
def test_launcher_arguments_refused_before_the_flight(argv: list[str], last: str, module_domain: Domain,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    code, line = _launch(argv, capsys)
    assert code == 2
    assert line.endswith(last), line


@pytest.mark.parametrize("value", ["abc", "999", "-1"])
def test_launcher_refuses_a_bad_ros_domain_id_in_the_environment(value: str, module_domain: Domain,
                                                                 monkeypatch: pytest.MonkeyPatch,
                                                                 capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setenv("ROS_DOMAIN_ID", value)
    code, line = _launch(["--duration", "0.1"], capsys)
    assert code == 2
    assert line == (f"run_formation: environment ROS_DOMAIN_ID = {value!r}: must be an integer in 0..232 "
                    "(or unset: the launcher reserves a free one)"), line


def test_launcher_process_with_a_bad_ros_domain_id_exits_2_without_a_traceback(module_domain: Domain) -> None:
    env = {**module_domain.env, "ROS_DOMAIN_ID": "abc"}
    res = subprocess.run([sys.executable, "-m", "nmpc_formation.launch", "--duration", "0.1"], env=env,
                         capture_output=True, text=True, timeout=60, cwd=str(ROOT))
    assert res.returncode == 2 and "Traceback" not in res.stderr, res.stderr
    assert res.stderr.strip().splitlines() == [
        "run_formation: environment ROS_DOMAIN_ID = 'abc': must be an integer in 0..232 (or unset: the launcher "
        "reserves a free one)"], res.stderr


@pytest.mark.parametrize(("duration", "kept"), [(2.0, ["I"]), (50.0, ["I", "II"]), (150.0, ["I", "II", "III"])])
def test_launcher_duration_copy_keeps_the_reference_of_its_missions(duration: float, kept: list[str],
                                                                    tmp_path: Path) -> None:
    from nmpc_formation.core.scenario import load_scenario
    from nmpc_formation.launch import truncate_scenario

    sc = load_scenario(truncate_scenario(str(PAPER), duration, tmp_path / "short.yaml"))
    assert [m.name for m in sc.missions] == kept
    assert {mode: sorted(per) for mode, per in sc.reference.items()} == {"nmpcf": kept, "nmpcf-m": kept}
    assert sc.reference["nmpcf"]["I"]["F1"] == {"terminal_distance_m": 2.42, "min_distance_m": 34.20}
