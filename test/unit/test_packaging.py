"""Static checks of the ROS packaging: package.xml, setup.py/setup.cfg, docker/ (no colcon, no Docker here).

What is checked and what cannot be checked here: docs/packaging.md.
"""

from __future__ import annotations

import ast
import configparser
import re
import shlex
import sys
import tomllib
import types
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import pytest
import yaml

from support.paths import ROOT

PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
PROJECT = PYPROJECT["project"]
NAME = PROJECT["name"]
SCRIPTS: dict[str, str] = PROJECT["scripts"]

ROSDEP_KEYS = {
    # import root -> package.xml key. ROS packages are their own rosdep keys.
    "rclpy": "rclpy",
    "rcl_interfaces": "rcl_interfaces",
    "builtin_interfaces": "builtin_interfaces",
    "ament_index_python": "ament_index_python",
    "diagnostic_msgs": "diagnostic_msgs",
    "geometry_msgs": "geometry_msgs",
    "nav_msgs": "nav_msgs",
    "rosgraph_msgs": "rosgraph_msgs",
    "sensor_msgs": "sensor_msgs",
    "std_msgs": "std_msgs",
    "std_srvs": "std_srvs",
    "trajectory_msgs": "trajectory_msgs",
    "visualization_msgs": "visualization_msgs",
    "tf2_msgs": "tf2_msgs",
    "numpy": "python3-numpy",
    "yaml": "python3-yaml",
    "matplotlib": "python3-matplotlib",
}
PIP_ONLY = {
    # import root -> pip name, for modules without a rosdep key on Jazzy's Ubuntu 24.04
    "numba": "numba",  # python3-numba: Debian and Ubuntu bionic/focal only
    "rosbags": "rosbags",
    "mcap": "mcap",
    "dask": "dask",  # formation-campaign only
    "distributed": "distributed",
    "pyarrow": "pyarrow",
    "foxglove": "foxglove-sdk",  # the viz node's --foxglove only
    "jsbsim": "jsbsim",  # truth.model: jsbsim only (core/truth/jsbsim_fdm.py)
}
REQUIRED_EXEC = {"rclpy", "nav_msgs", "geometry_msgs", "sensor_msgs", "trajectory_msgs", "rosgraph_msgs",
                 "diagnostic_msgs", "std_msgs", "std_srvs", "python3-numpy", "python3-yaml"}


# ---------------------------------------------------------------- helpers

def package_xml() -> tuple[ET.Element, list[str]]:
    """The root element of package.xml and the text of its comments."""
    parser = ET.XMLParser(target=ET.TreeBuilder(insert_comments=True))
    root = ET.fromstring((ROOT / "package.xml").read_text(encoding="utf-8"), parser=parser)
    comments = [el.text or "" for el in root.iter() if el.tag is ET.Comment]
    return root, comments


def depends(root: ET.Element, *tags: str) -> list[str]:
    return [(el.text or "").strip() for tag in tags for el in root.findall(tag)]


def requirement_names() -> set[str]:
    names = set()
    for line in (ROOT / "requirements.txt").read_text(encoding="utf-8").splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            names.add(re.split(r"[\[=<>~! ;]", line, maxsplit=1)[0].lower().replace("_", "-"))
    return names


def third_party_imports() -> dict[str, list[str]]:
    """Import roots of src/ that are neither stdlib nor the package itself -> files importing them."""
    found: dict[str, list[str]] = {}
    for path in sorted((ROOT / "src").rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                roots = [alias.name.split(".")[0] for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                roots = [node.module.split(".")[0]]
            else:
                continue
            for r in roots:
                if r in sys.stdlib_module_names or r in ("__future__", NAME):
                    continue
                found.setdefault(r, []).append(str(path.relative_to(ROOT)))
    return found


def _find_packages(where: str) -> list[str]:
    """setuptools.find_packages for a plain src/ tree: folders with __init__.py whose parents have one too."""
    base = Path(where)
    found = []
    for init in base.rglob("__init__.py"):
        parts = init.parent.relative_to(base).parts
        if all((base.joinpath(*parts[:i]) / "__init__.py").is_file() for i in range(1, len(parts))):
            found.append(".".join(parts))
    return sorted(found)


def run_setup_py(monkeypatch: pytest.MonkeyPatch, setuptools_version: str) -> dict[str, Any]:
    """The keyword arguments setup.py passes to setup(), under a stand-in setuptools of that version."""
    captured: dict[str, Any] = {}
    fake = types.ModuleType("setuptools")
    fake.__version__ = setuptools_version  # type: ignore[attr-defined]
    fake.setup = lambda **kw: captured.update(kw)  # type: ignore[attr-defined]
    fake.find_packages = lambda where=".": _find_packages(where)  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "setuptools", fake)
    code = compile((ROOT / "setup.py").read_text(encoding="utf-8"), str(ROOT / "setup.py"), "exec")
    exec(code, {"__file__": str(ROOT / "setup.py"), "__name__": "__main__"})
    return captured


# ---------------------------------------------------------------- package.xml

def test_package_xml_is_format_3_ament_python_with_pyproject_metadata() -> None:
    text = (ROOT / "package.xml").read_text(encoding="utf-8")
    assert 'href="http://download.ros.org/schema/package_format3.xsd"' in text
    root, _ = package_xml()
    assert root.tag == "package" and root.get("format") == "3"
    assert root.findtext("name") == NAME
    assert root.findtext("version") == PROJECT["version"]
    assert (root.findtext("description") or "").strip() == PROJECT["description"]
    assert (root.findtext("license") or "").strip() == "Apache-2.0"
    maintainers = root.findall("maintainer")
    assert maintainers and all(m.get("email") and (m.text or "").strip() for m in maintainers)
    assert root.findtext("export/build_type") == "ament_python"
    deps = depends(root, "depend", "exec_depend", "build_depend", "buildtool_depend", "test_depend")
    assert len(deps) == len(set(deps)), f"duplicate dependencies in package.xml: {sorted(deps)}"


def test_package_xml_lists_required_runtime_dependencies() -> None:
    root, _ = package_xml()
    missing = REQUIRED_EXEC - set(depends(root, "exec_depend", "depend"))
    assert not missing, f"package.xml lacks <exec_depend> for {sorted(missing)}"


def test_every_import_of_src_has_a_dependency_in_package_xml() -> None:
    root, comments = package_xml()
    exec_deps = set(depends(root, "exec_depend", "depend"))
    pip_comment = " ".join(c for c in comments if "pip" in c)
    reqs = requirement_names()
    problems = []
    for module, files in sorted(third_party_imports().items()):
        where = f"'{module}' (imported by {files[0]})"
        if module in ROSDEP_KEYS:
            if ROSDEP_KEYS[module] not in exec_deps:
                problems.append(f"{where}: add <exec_depend>{ROSDEP_KEYS[module]}</exec_depend> to package.xml")
        elif module in PIP_ONLY:
            pip_name = PIP_ONLY[module]
            if pip_name not in reqs:
                problems.append(f"{where}: pip-only, but '{pip_name}' is not in requirements.txt")
            if not re.search(rf"\b{re.escape(pip_name)}\b", pip_comment):
                problems.append(f"{where}: pip-only, but package.xml's pip comment does not name '{pip_name}'")
        else:
            problems.append(f"{where}: not in ROSDEP_KEYS nor PIP_ONLY of {Path(__file__).name}; "
                            "add its rosdep key to package.xml (or its pip name to requirements.txt) and the table")
    assert not problems, "\n".join(problems)


def test_pip_only_modules_are_not_also_rosdep_keys() -> None:
    root, _ = package_xml()
    deps = set(depends(root, "exec_depend", "depend"))
    assert not deps & {f"python3-{m}" for m in PIP_ONLY}


# ---------------------------------------------------------------- setup.py, setup.cfg, resource

@pytest.mark.parametrize("setuptools_version", ["68.1.2", "84.2.1"])
def test_setup_py_entry_points_and_names_equal_pyproject(monkeypatch: pytest.MonkeyPatch,
                                                         setuptools_version: str) -> None:
    kw = run_setup_py(monkeypatch, setuptools_version)
    assert kw["name"] == NAME and kw["version"] == PROJECT["version"]
    lines = kw["entry_points"]["console_scripts"]
    parsed = dict(tuple(part.strip() for part in line.split("=", 1)) for line in lines)
    assert parsed == SCRIPTS and len(lines) == len(SCRIPTS)
    assert kw["package_dir"] == {"": "src"}
    assert set(kw["packages"]) >= {NAME, f"{NAME}.ros", f"{NAME}.core"}
    license_key = "license_expression" if setuptools_version.startswith("84") else "license"
    assert kw[license_key] == "Apache-2.0"


def test_pyproject_leaves_to_setup_py_only_what_colcon_cannot_read() -> None:
    assert set(PROJECT.get("dynamic", [])) == {"requires-python", "license"}
    assert "license" not in PROJECT and "requires-python" not in PROJECT


def test_setup_py_installs_index_marker_manifest_and_every_config_file(monkeypatch: pytest.MonkeyPatch) -> None:
    kw = run_setup_py(monkeypatch, "68.1.2")
    installed = {(dest, src) for dest, srcs in kw["data_files"] for src in srcs}
    assert ("share/ament_index/resource_index/packages", f"resource/{NAME}") in installed
    assert (f"share/{NAME}", "package.xml") in installed
    assert (f"share/{NAME}/launch", "launch/formation.launch.py") in installed  # ros2 launch nmpc_formation ...
    for path in [*(ROOT / "config").rglob("*.yaml"), *(ROOT / "config").rglob("*.json"),
                 *(ROOT / "config").rglob("*.rviz")]:
        rel = path.relative_to(ROOT)
        assert (f"share/{NAME}/{rel.parent.as_posix()}", rel.as_posix()) in installed
    for _, src in installed:
        assert (ROOT / src).is_file(), src
    marker = ROOT / "resource" / NAME
    assert marker.is_file() and marker.stat().st_size == 0


def test_setup_cfg_puts_scripts_in_lib_package_and_has_no_metadata_name() -> None:
    cfg = configparser.ConfigParser()
    cfg.read(ROOT / "setup.cfg", encoding="utf-8")
    assert cfg.get("develop", "script_dir") == f"$base/lib/{NAME}"
    assert cfg.get("install", "install_scripts") == f"$base/lib/{NAME}"
    # colcon-ros reads setup.cfg instead of setup.py when it has [metadata] name: no data_files then.
    assert not cfg.has_option("metadata", "name")


# ---------------------------------------------------------------- docker

def dockerfile_instructions() -> list[tuple[str, str]]:
    """(INSTRUCTION, arguments) of docker/Dockerfile, continuation lines joined, comments dropped."""
    text = (ROOT / "docker" / "Dockerfile").read_text(encoding="utf-8")
    logical, out = "", []
    for line in text.splitlines():
        if line.lstrip().startswith("#") and not logical:
            continue
        logical += line.rstrip("\\").strip() + " " if line.rstrip().endswith("\\") else line.strip()
        if not line.rstrip().endswith("\\"):
            if logical.strip():
                word, _, rest = logical.strip().partition(" ")
                out.append((word.upper(), rest.strip()))
            logical = ""
    return out


def test_dockerfile_base_is_a_pinned_python_tag_of_the_tested_minor() -> None:
    ins = dockerfile_instructions()
    args = {k: v for word, rest in ins if word == "ARG" and "=" in rest for k, v in [rest.split("=", 1)]}
    froms = [rest for word, rest in ins if word == "FROM"]
    assert len(froms) == 1
    image = re.sub(r"\$\{?(\w+)\}?", lambda m: args.get(m.group(1), m.group(0)), froms[0].split()[0])
    minor = f"{sys.version_info.major}.{sys.version_info.minor}"
    # the ROS wheels of requirements.txt are built for CPython 3.11 only
    assert re.fullmatch(rf"python:{re.escape(minor)}\.\d+-slim-\w+", image), image


def test_dockerfile_installs_requirements_txt_with_setup_env_sh() -> None:
    ins = dockerfile_instructions()
    copies = [rest for word, rest in ins if word == "COPY"]
    runs = " && ".join(rest for word, rest in ins if word == "RUN")
    assert any("requirements.txt" in c.split() for c in copies)
    assert re.search(r"pip install (-q )?-r requirements\.txt", runs)
    assert "scripts/setup_env.sh" in runs


def test_dockerignore_keeps_host_venv_and_outputs_out_of_the_image() -> None:
    ignored = {line.strip().rstrip("/") for line in (ROOT / ".dockerignore").read_text().splitlines()
               if line.strip() and not line.startswith("#")}
    assert {".venv", ".git", "**/__pycache__"} <= ignored


# ---------------------------------------------------------------- docker compose against the launcher

COMPOSE = yaml.safe_load((ROOT / "docker" / "compose.yaml").read_text(encoding="utf-8"))
SERVICES: dict[str, dict[str, Any]] = COMPOSE["services"]
_VAR = re.compile(r"\$\{(\w+)(:-([^}]*))?\}")


def interpolate(value: str, env: dict[str, str]) -> str:
    """Compose's ${NAME} and ${NAME:-default} substitution (the only forms compose.yaml uses)."""
    assert "$$" not in value
    return _VAR.sub(lambda m: env.get(m.group(1)) or (m.group(3) or ""), value)


def ros_args(argv: list[str]) -> tuple[list[str], list[str], dict[str, Any]]:
    """(--params-file files, -r remaps, -p name -> YAML value) after --ros-args in argv."""
    files, remaps, params = [], [], {}
    rest = argv[argv.index("--ros-args") + 1:]
    for flag, value in zip(rest[::2], rest[1::2]):
        if flag == "--params-file":
            files.append(value)
        elif flag == "-r":
            remaps.append(value)
        elif flag == "-p":
            name, _, raw = value.partition(":=")
            params[name] = yaml.safe_load(raw)
        else:
            pytest.fail(f"unexpected ROS argument {flag} {value} in {argv}")
    return files, remaps, params


def module_of_script(script: str) -> str:
    return SCRIPTS[script].split(":")[0]


def node_name(module: str) -> str:
    """The node name the module gives super().__init__ (how params files address it)."""
    src = (ROOT / "src" / Path(*module.split("."))).with_suffix(".py").read_text(encoding="utf-8")
    found = re.search(r'super\(\).__init__\(\s*"(\w+)"', src)
    assert found, f"{module}: no literal node name"
    return found.group(1)


def service_command(service: str, env: dict[str, str]) -> list[str]:
    return [interpolate(str(part), env) for part in SERVICES[service]["command"]]


def test_compose_has_one_service_per_node_of_the_paper_scenario() -> None:
    assert set(SERVICES) == {"recorder", "sensor_emulator", "leader", "follower_f1", "follower_f2", "simulator"}
    assert set(SERVICES["simulator"]["depends_on"]) == set(SERVICES) - {"simulator"}


@pytest.mark.parametrize("service", sorted(SERVICES))
def test_compose_service_runs_an_entry_point_with_an_existing_params_file_for_it(service: str) -> None:
    argv = service_command(service, {})
    assert argv[0] in SCRIPTS, f"{service}: '{argv[0]}' is not in [project.scripts] of pyproject.toml"
    files, _, _ = ros_args(argv)
    assert len(files) == 1 and files[0].startswith("config/ros/"), files
    path = ROOT / files[0]
    assert path.is_file(), f"{service}: {files[0]} does not exist"
    # the params file must address the node, or ROS silently ignores it
    name = node_name(module_of_script(argv[0]))
    keys = set(yaml.safe_load(path.read_text(encoding="utf-8")))
    assert keys & {name, f"/**/{name}", f"/{name}"}, f"{files[0]}: no section for node '{name}' ({keys})"


def test_compose_services_share_the_image_of_docker_dockerfile_and_ros_environment() -> None:
    for name, svc in SERVICES.items():
        build = svc["build"]
        assert (ROOT / "docker" / build["context"] / build["dockerfile"]).resolve() == ROOT / "docker" / "Dockerfile"
        env = svc["environment"]
        assert {"ROS_DOMAIN_ID", "ROS_AUTOMATIC_DISCOVERY_RANGE"} <= set(env), name
        assert svc["network_mode"] == "host" and svc["ipc"] == "host", name


def test_compose_ros_environment_defaults_agree_with_the_launcher(monkeypatch: pytest.MonkeyPatch) -> None:
    from nmpc_formation.launch import ros_env

    monkeypatch.delenv("ROS_AUTOMATIC_DISCOVERY_RANGE", raising=False)
    launcher = ros_env(1)
    for svc in SERVICES.values():
        env = {k: interpolate(str(v), {}) for k, v in svc["environment"].items()}
        assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == launcher["ROS_AUTOMATIC_DISCOVERY_RANGE"]
        assert not 1 <= int(env["ROS_DOMAIN_ID"]) <= 100  # the launcher reserves ids in 1..100


SWITCHES = [
    ({}, dict(mode="auto", realtime=False, no_intent=False, comm_failure_at=None)),
    ({"COMM_FAILURE_AT": "20"}, dict(mode="auto", realtime=False, no_intent=False, comm_failure_at=20.0)),
    ({"INTENTS": "false", "MODE": "nmpcf-m"}, dict(mode="nmpcf-m", realtime=False, no_intent=True,
                                                   comm_failure_at=None)),
    ({"TIMING": "realtime", "COMM_FAILURE_AT": "35.5"}, dict(mode="auto", realtime=True, no_intent=False,
                                                            comm_failure_at=35.5)),
]


@pytest.mark.parametrize(("env", "launch"), SWITCHES, ids=["default", "comm-failure", "no-intent", "realtime"])
def test_compose_commands_equal_the_launchers_for_the_same_switches(tmp_path: Path, env: dict[str, str],
                                                                    launch: dict[str, Any]) -> None:
    from nmpc_formation.core.scenario import load_scenario
    from nmpc_formation.launch import node_commands

    sc_file = "config/scenarios/paper.yaml"
    # compose always records: the launcher's --record, whose simulator also waits for the recorder
    nodes = node_commands(str((ROOT / sc_file).resolve()), load_scenario(ROOT / sc_file), run_dir=tmp_path,
                          also_wait_for=("/recorder",), **launch)
    services = {}
    for service in SERVICES:
        argv = service_command(service, env)
        _, remaps, _ = ros_args(argv)
        services[(module_of_script(argv[0]), tuple(remaps))] = (service, argv)
    matched = set()
    for label, argv in nodes:
        module = argv[argv.index("-m") + 1]
        files, remaps, params = ros_args(argv)
        key = (module, tuple(remaps))
        assert key in services, f"launcher node '{label}' ({module} {remaps}) has no compose service"
        service, compose_argv = services[key]
        matched.add(service)
        c_files, _, c_params = ros_args(compose_argv)
        assert [Path(f).resolve() for f in files] == [(ROOT / f).resolve() for f in c_files], service
        params.pop("report_path", None)  # the launcher's own bookkeeping in its run folder
        if "comm_failure_at_s" in c_params:  # the launcher leaves it out for "the scenario's" (-1)
            params.setdefault("comm_failure_at_s", -1.0)
        c_params["scenario"] = str((ROOT / c_params["scenario"]).resolve())
        assert c_params == params, f"{service} differs from the launcher's '{label}'"
    assert set(SERVICES) - matched == {"recorder"}


def test_compose_recorder_writes_into_the_mounted_bag_folder() -> None:
    svc = SERVICES["recorder"]
    targets = [interpolate(v, {}).rsplit(":", 1)[1] for v in svc["volumes"]]
    assert targets == ["/bags"]
    _, _, params = ros_args(service_command("recorder", {}))
    assert params["path"] == "/bags/formation"
    assert params["announce_ready"] is True  # as the launcher starts it with --record
    assert "/recorder" in ros_args(service_command("simulator", {}))[2]["wait_for"]
    assert ros_args(service_command("recorder", {"BAG_NAME": "run7"}))[2]["path"] == "/bags/run7"


def test_compose_image_tag_is_the_package_version_and_the_install_script_is_executable() -> None:
    assert {svc["image"] for svc in SERVICES.values()} == {f"{NAME}:{PROJECT['version']}"}
    # the Dockerfile runs scripts/setup_env.sh directly; COPY keeps the mode bits of the checkout
    assert (ROOT / "scripts" / "setup_env.sh").stat().st_mode & 0o111
