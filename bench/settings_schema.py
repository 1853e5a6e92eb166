"""Scenario schema candidates (issue 11): import + model-definition time and validation time of paper.yaml.

Each candidate runs in fresh interpreters (``--runs``) that first import numpy, yaml and the solver (what
every node imports anyway: the
solver, dynamics and profiles), then time (1) importing the candidate and defining its models, (2) validating
the paper scenario's YAML mapping (median of ``--repeat`` calls). Candidates:

- ``table``: the project's loader (``core.scenario``: a declarative field table in plain Python); it
  validates and builds the ``Scenario`` (profiles, radians, numpy states, cross-key checks);
- ``pydantic``: pydantic v2 models of the same keys and bounds (``extra='forbid'``, strict numbers);
- ``msgspec``: msgspec Structs of the same keys and bounds (``forbid_unknown_fields``, ``Meta`` bounds);
- ``before`` (with ``--before 267802d``): the single-module loader that the table replaced.

The two libraries only validate into their models (no ``Scenario``, no cross-key checks): a lower bound
of what they would cost. They are not dependencies of the project; the figures in BENCHMARKS.md were
taken with them installed beside it::

    python -m venv /tmp/schema && /tmp/schema/bin/pip install pydantic msgspec
    .venv/bin/python bench/settings_schema.py --site /tmp/schema/lib/python3.11/site-packages
"""

from __future__ import annotations

import argparse
import json
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "config" / "scenarios" / "paper.yaml"

PRELUDE = """
import sys, time
sys.path.append({site!r})
import numpy, yaml
import nmpc_formation.core.solver, nmpc_formation.core.dynamics, nmpc_formation.core.profiles
data = yaml.safe_load(open({paper!r}, encoding="utf-8"))
t0 = time.perf_counter()
"""

TABLE = """
from nmpc_formation.core.scenario import parse_scenario
def validate(d):
    return parse_scenario(d, "paper.yaml")
"""

PYDANTIC = """
from typing import Annotated, Literal, Optional, Union
from pydantic import BaseModel, ConfigDict, Field, StrictFloat, StrictInt

class M(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

Num = Union[StrictFloat, StrictInt]
Acc = Annotated[Num, Field(ge=-100, le=100)]

class Constant(M):
    type: Literal["constant"]
    value: Acc
class DampedSine(M):
    type: Literal["damped_sine"]
    c: Acc = 0.0
    amplitude: Acc = 0.0
    tau_s: Annotated[Num, Field(gt=0)] = float("inf")
    omega_radps: Annotated[Num, Field(ge=-100, le=100)] = 1.0
    phi_rad: Annotated[Num, Field(ge=-6.2832, le=6.2832)] = 0.0
class Piecewise(M):
    type: Literal["piecewise_constant"]
    times_s: Annotated[list[Num], Field(min_length=1, max_length=10000)]
    values: list[Acc]
Axis = Annotated[Union[Constant, DampedSine, Piecewise], Field(discriminator="type")]
class Acceleration(M):
    tangential: Axis
    normal: Axis
Initial = Annotated[list[Num], Field(min_length=4, max_length=4)]
Name = Annotated[str, Field(pattern=r"^[A-Za-z_][A-Za-z0-9_]{0,62}$")]
class Leader(M):
    name: Name = "leader"
    initial: Initial
    acceleration: Acceleration
class Follower(M):
    initial: Initial
class Slot(M):
    rho_d_m: Annotated[Num, Field(gt=0, le=1e4)]
    theta_d_deg: Annotated[Num, Field(ge=-180, le=180)]
class Mission(M):
    name: Optional[str] = None
    start_s: Num
    end_s: Num
    slots: dict[Name, Slot]
class Controller(M):
    dt_s: Annotated[Num, Field(ge=1e-3, le=1)] = 0.1
    horizon_steps: Annotated[StrictInt, Field(ge=1, le=1000)] = 50
    u_max_g: Annotated[Num, Field(gt=0, le=10)] = 2.0
    p0_diag: Annotated[list[Annotated[Num, Field(ge=0, le=1e8)]], Field(min_length=2, max_length=2)] = [1.0, 5000.0]
    collision_radius_m: Annotated[Num, Field(ge=0, le=1000)] = 30.0
    collision_buffer_m: Annotated[Num, Field(ge=0, le=100)] = 5.0
    mu: Annotated[Num, Field(ge=0, le=1e8)] = 1e4
    speed_min_mps: Annotated[Num, Field(ge=0, lt=340)] = 15.0
    speed_max_mps: Annotated[Num, Field(gt=0, le=340)] = 60.0
    mu_speed: Annotated[Num, Field(ge=0, le=1e8)] = 1e4
    tolerance: Annotated[Num, Field(gt=0, lt=1)] = 1e-7
    max_iterations: Annotated[StrictInt, Field(ge=1, le=1000)] = 200
    method: Literal["gradient", "bb", "lbfgs"] = "lbfgs"
class Estimator(M):
    type: Literal["ekf", "paper"] = "ekf"
    gain: Annotated[Num, Field(gt=0, le=1)] = 1.0
    jerk_psd_m2ps5: Annotated[Num, Field(gt=0, le=1e4)] = 1.0
    maneuver_tau_s: Annotated[Num, Field(gt=0)] = 10.0
    margin_sigmas: Annotated[Num, Field(ge=0, le=10)] = 3.0
class Sensors(M):
    range_noise_m: Annotated[Num, Field(ge=0, le=1000)] = 0.0
    los_noise_deg: Annotated[Num, Field(ge=0, le=30)] = 0.0
    dropout_probability: Annotated[Num, Field(ge=0, lt=1)] = 0.0
    rates: Literal["measured", "estimated"] = "measured"
    max_range_m: Annotated[Num, Field(gt=0, le=1e4)] = 1e4
class Communication(M):
    failure_at_s: Optional[Annotated[Num, Field(ge=0, le=86400)]] = None
class Metrics(M):
    terminal_distance_m: Optional[Annotated[Num, Field(ge=0, le=1e6)]] = None
    min_distance_m: Optional[Annotated[Num, Field(ge=0, le=1e6)]] = None
class Scenario(M):
    name: str = "scenario"
    description: str = ""
    duration_s: Annotated[Num, Field(gt=0, le=86400)]
    seed: Annotated[StrictInt, Field(ge=0, lt=2**32)] = 0
    leader: Leader
    followers: Annotated[dict[Name, Follower], Field(min_length=1, max_length=16)]
    controller: Controller = Controller()
    estimator: Estimator = Estimator()
    sensors: Sensors = Sensors()
    communication: Communication = Communication()
    missions: Annotated[list[Mission], Field(min_length=1, max_length=10000)]
    truth_substeps: Annotated[StrictInt, Field(ge=1, le=100)] = 1
    reference: dict[Literal["nmpcf", "nmpcf-m", "nmpcf-zero"], dict[str, dict[str, Metrics]]] = {}
validate = Scenario.model_validate
"""

MSGSPEC = """
from typing import Annotated, Literal, Optional, Union
import msgspec
from msgspec import Meta, Struct

class S(Struct, forbid_unknown_fields=True, frozen=True):
    pass
Acc = Annotated[float, Meta(ge=-100, le=100)]
class Constant(S, tag_field="type", tag="constant"):
    value: Acc
class DampedSine(S, tag_field="type", tag="damped_sine"):
    c: Acc = 0.0
    amplitude: Acc = 0.0
    tau_s: Annotated[float, Meta(gt=0)] = float("inf")
    omega_radps: Annotated[float, Meta(ge=-100, le=100)] = 1.0
    phi_rad: Annotated[float, Meta(ge=-6.2832, le=6.2832)] = 0.0
class Piecewise(S, tag_field="type", tag="piecewise_constant"):
    times_s: Annotated[list[float], Meta(min_length=1, max_length=10000)]
    values: list[Acc]
Axis = Union[Constant, DampedSine, Piecewise]
class Acceleration(S):
    tangential: Axis
    normal: Axis
Initial = Annotated[list[float], Meta(min_length=4, max_length=4)]
Name = Annotated[str, Meta(pattern=r"^[A-Za-z_][A-Za-z0-9_]{0,62}$")]
class Leader(S):
    initial: Initial
    acceleration: Acceleration
    name: Name = "leader"
class Follower(S):
    initial: Initial
class Slot(S):
    rho_d_m: Annotated[float, Meta(gt=0, le=1e4)]
    theta_d_deg: Annotated[float, Meta(ge=-180, le=180)]
class Mission(S):
    start_s: float
    end_s: float
    slots: dict[Name, Slot]
    name: Optional[str] = None
class Controller(S):
    dt_s: Annotated[float, Meta(ge=1e-3, le=1)] = 0.1
    horizon_steps: Annotated[int, Meta(ge=1, le=1000)] = 50
    u_max_g: Annotated[float, Meta(gt=0, le=10)] = 2.0
    p0_diag: tuple[Annotated[float, Meta(ge=0, le=1e8)], Annotated[float, Meta(ge=0, le=1e8)]] = (1.0, 5000.0)
    collision_radius_m: Annotated[float, Meta(ge=0, le=1000)] = 30.0
    collision_buffer_m: Annotated[float, Meta(ge=0, le=100)] = 5.0
    mu: Annotated[float, Meta(ge=0, le=1e8)] = 1e4
    speed_min_mps: Annotated[float, Meta(ge=0, lt=340)] = 15.0
    speed_max_mps: Annotated[float, Meta(gt=0, le=340)] = 60.0
    mu_speed: Annotated[float, Meta(ge=0, le=1e8)] = 1e4
    tolerance: Annotated[float, Meta(gt=0, lt=1)] = 1e-7
    max_iterations: Annotated[int, Meta(ge=1, le=1000)] = 200
    method: Literal["gradient", "bb", "lbfgs"] = "lbfgs"
class Estimator(S):
    type: Literal["ekf", "paper"] = "ekf"
    gain: Annotated[float, Meta(gt=0, le=1)] = 1.0
    jerk_psd_m2ps5: Annotated[float, Meta(gt=0, le=1e4)] = 1.0
    maneuver_tau_s: Annotated[float, Meta(gt=0)] = 10.0
    margin_sigmas: Annotated[float, Meta(ge=0, le=10)] = 3.0
class Sensors(S):
    range_noise_m: Annotated[float, Meta(ge=0, le=1000)] = 0.0
    los_noise_deg: Annotated[float, Meta(ge=0, le=30)] = 0.0
    dropout_probability: Annotated[float, Meta(ge=0, lt=1)] = 0.0
    rates: Literal["measured", "estimated"] = "measured"
    max_range_m: Annotated[float, Meta(gt=0, le=1e4)] = 1e4
class Communication(S):
    failure_at_s: Optional[Annotated[float, Meta(ge=0, le=86400)]] = None
class Metrics(S):
    terminal_distance_m: Optional[Annotated[float, Meta(ge=0, le=1e6)]] = None
    min_distance_m: Optional[Annotated[float, Meta(ge=0, le=1e6)]] = None
class Scenario(S):
    duration_s: Annotated[float, Meta(gt=0, le=86400)]
    leader: Leader
    followers: Annotated[dict[Name, Follower], Meta(min_length=1, max_length=16)]
    missions: Annotated[list[Mission], Meta(min_length=1, max_length=10000)]
    name: str = "scenario"
    description: str = ""
    seed: Annotated[int, Meta(ge=0, lt=2**32)] = 0
    controller: Controller = Controller()
    estimator: Estimator = Estimator()
    sensors: Sensors = Sensors()
    communication: Communication = Communication()
    truth_substeps: Annotated[int, Meta(ge=1, le=100)] = 1
    reference: dict[Literal["nmpcf", "nmpcf-m", "nmpcf-zero"], dict[str, dict[str, Metrics]]] = {}
def validate(d):
    return msgspec.convert(d, Scenario)
"""

TAIL = """
t1 = time.perf_counter()
validate(data)  # a first call (lazy schema building, caches) counts as startup
t2 = time.perf_counter()
times = []
for _ in range({repeat}):
    a = time.perf_counter(); validate(data); times.append(time.perf_counter() - a)
times.sort()
import json
print(json.dumps({{"import_s": t1 - t0, "first_s": t2 - t1, "median_s": times[len(times) // 2]}}))
"""

BEFORE = """
sys.path.insert(0, {folder!r})
from old_scenario import parse_scenario
def validate(d):
    return parse_scenario(d, "paper.yaml")
"""

CANDIDATES = {"table": TABLE, "pydantic": PYDANTIC, "msgspec": MSGSPEC}


def add_before(commit: str, folder: str) -> None:
    """Candidate 'before': core/scenario.py as it was at commit (one module), imports made absolute."""
    src = subprocess.run(["git", "show", f"{commit}:src/nmpc_formation/core/scenario.py"], capture_output=True,
                         text=True, check=True, cwd=str(ROOT)).stdout
    src = re.sub(r"^from \.(\w+) import", r"from nmpc_formation.core.\1 import", src, flags=re.M)
    (Path(folder) / "old_scenario.py").write_text(src, encoding="utf-8")
    CANDIDATES["before"] = BEFORE.format(folder=folder)


def run(name: str, site: str, repeat: int) -> dict[str, float]:
    code = PRELUDE.format(site=site, paper=str(PAPER)) + CANDIDATES[name] + TAIL.format(repeat=repeat)
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=str(ROOT))
    out: dict[str, float] = json.loads(res.stdout.strip().splitlines()[-1])
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--site", default="", help="extra site-packages holding pydantic and msgspec")
    ap.add_argument("--runs", type=int, default=7, help="fresh interpreters per candidate (interleaved)")
    ap.add_argument("--repeat", type=int, default=200, help="validations per interpreter")
    ap.add_argument("--before", default="", help="also time the single-module loader of this commit (267802d)")
    args = ap.parse_args()
    tmp = tempfile.TemporaryDirectory()
    if args.before:
        add_before(args.before, tmp.name)
    res: dict[str, list[dict[str, float]]] = {n: [] for n in CANDIDATES}
    for _ in range(args.runs):
        for name in CANDIDATES:
            try:
                res[name].append(run(name, args.site, args.repeat))
            except subprocess.CalledProcessError as exc:
                print(f"{name}: not measured ({exc.stderr.strip().splitlines()[-1]})", file=sys.stderr)
    print(f"{'candidate':10} {'import+define ms':>17} {'first validation ms':>20} {'validation us':>14}")
    for name, rows in res.items():
        if not rows:
            continue
        med = {k: statistics.median(r[k] for r in rows) for k in rows[0]}
        print(f"{name:10} {med['import_s'] * 1e3:17.1f} {med['first_s'] * 1e3:20.2f} {med['median_s'] * 1e6:14.0f}")


if __name__ == "__main__":
    main()
