#!/usr/bin/env bash
# Build this package with real colcon as a Jazzy workspace would (ament_python, setuptools 68.1.2 as
# on Ubuntu 24.04), plain and --symlink-install, and check what `ros2 run` needs in the install space.
# colcon and setuptools come from PyPI into a throw-away venv (no ROS install needed); the package's
# own imports are run with .venv's Python. Not part of scripts/test.sh: it needs PyPI on first use.
# Usage: scripts/check_colcon_build.sh [WORKDIR]     (default: a new temp dir, removed afterwards)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/setup_env.sh"
work="${1:-}"
if [[ -z "$work" ]]; then work="$(mktemp -d)"; trap 'rm -rf "$work"' EXIT; fi
pkg=nmpc_formation
tools="$work/colcon-venv"
if [[ ! -x "$tools/bin/colcon" ]]; then
  python3 -m venv "$tools"
  "$tools/bin/python" -m pip install -q setuptools==68.1.2 colcon-core==0.21.3 colcon-ros==0.5.0 \
    colcon-python-setup-py==0.2.9 catkin-pkg==1.1.1
fi
fail() { echo "check_colcon_build: $*" >&2; exit 1; }

for mode in plain symlink; do
  ws="$work/ws-$mode"
  rm -rf "$ws" && mkdir -p "$ws/src/$pkg"
  # what a clone holds: the tracked files (plus not yet committed ones, minus ignored ones)
  (cd "$root" && git ls-files --cached --others --exclude-standard -z | xargs -0 -I{} sh -c 'test -e "{}" && printf "%s\0" "{}"' \
    | tar --null -T - -cf -) | tar -xf - -C "$ws/src/$pkg"
  flags=(); [[ "$mode" == symlink ]] && flags=(--symlink-install)
  (cd "$ws" && "$tools/bin/colcon" build "${flags[@]}" > "$ws/build.log" 2>&1) || { tail -30 "$ws/build.log"; fail "colcon build ($mode) failed"; }
  if grep -q "doesn't explicitly install" "$ws/build.log"; then fail "$mode: colcon installed the marker or package.xml implicitly"; fi
  prefix="$ws/install/$pkg"
  for f in share/ament_index/resource_index/packages/$pkg share/$pkg/package.xml share/$pkg/launch/formation.launch.py; do
    [[ -e "$prefix/$f" ]] || fail "$mode: $f missing in the install space"
  done
  for f in "$root"/config/ros/*.yaml "$root"/config/scenarios/*.yaml; do
    rel="${f#"$root"/}"; [[ -e "$prefix/share/$pkg/$rel" ]] || fail "$mode: share/$pkg/$rel missing"
  done
  # the executables `ros2 run nmpc_formation <name>` looks for: <prefix>/lib/<pkg>/<name>
  names="$("$root/.venv/bin/python" -c 'import tomllib; print(" ".join(tomllib.load(open("'"$root"'/pyproject.toml", "rb"))["project"]["scripts"]))')"
  for exe in $names; do [[ -x "$prefix/lib/$pkg/$exe" ]] || fail "$mode: lib/$pkg/$exe missing"; done
  # found through the ament index, importing the installed copy, not the checkout
  out="$(cd "$ws" && set +u && . install/local_setup.sh && "$root/.venv/bin/python" - <<'EOF'
import os, subprocess, sys
from ament_index_python.packages import get_package_prefix, get_package_share_directory
prefix = get_package_prefix("nmpc_formation")
exe = os.path.join(prefix, "lib", "nmpc_formation", "formation-sim")
help_text = subprocess.run([sys.executable, exe, "--help"], capture_output=True, text=True, check=True).stdout
import nmpc_formation
print(prefix, get_package_share_directory("nmpc_formation"), help_text.split()[1], nmpc_formation.__file__)
EOF
)" || fail "$mode: the installed package does not run"
  read -r got_prefix got_share usage_name module_file <<< "$out"
  [[ "$got_prefix" == "$prefix" && "$got_share" == "$prefix/share/$pkg" && "$usage_name" == formation-sim ]] \
    || fail "$mode: ament index lookup gave '$out'"
  [[ "$module_file" == "$ws/"* ]] || fail "$mode: imported $module_file instead of the workspace's copy"
  echo "check_colcon_build: $mode ok (colcon $("$tools/bin/python" -c 'import colcon_core; print(colcon_core.__version__)'), setuptools $("$tools/bin/python" -c 'import setuptools; print(setuptools.__version__)'))"
done
