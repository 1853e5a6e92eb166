"""bench/encounter_trace.py prints the filter's own statuses of the flight the campaign flies, and refuses bad input
in one line."""

from __future__ import annotations

import importlib.util
import re
import sys
from typing import Any

import numpy as np
import pytest

from nmpc_formation.campaign.flight import row_axes
from nmpc_formation.campaign.spec import apply_axes, load_campaign
from nmpc_formation.core.scenario import parse_scenario
from nmpc_formation.core.simulator import run_scenario
from support.paths import ROOT

_CAMPAIGN = ROOT / "config" / "campaigns" / "safety_guarantee.yaml"
_RUN = ["--variant", "filter alone", "--seed", "3", "--scenario", "intruder_crossing", "--noise", "2x"]


def _tool() -> Any:
    spec = importlib.util.spec_from_file_location("encounter_trace", ROOT / "bench" / "encounter_trace.py")
    mod = importlib.util.module_from_spec(spec)  # type: ignore[arg-type]
    sys.modules.setdefault("encounter_trace", mod)
    spec.loader.exec_module(mod)  # type: ignore[union-attr]
    return mod


def test_the_trace_is_the_campaigns_flight_and_its_filters_statuses(capsys: pytest.CaptureFixture[str]) -> None:
    assert _tool().main([str(_CAMPAIGN), *_RUN, "--before", "8", "--after", "2"]) == 0
    out = capsys.readouterr().out.splitlines()
    rows = [line.split("|")[1:-1] for line in out if re.match(r"\| \d", line)]
    summary = out[-1]
    # the same flight, flown here as the campaign defines it
    run = next(r for r in load_campaign(_CAMPAIGN).runs if (a := row_axes(r))["variant"] == "filter alone"
               and a["seed"] == 3 and a["scenario"] == "intruder_crossing" and a["noise"] == "2x"
               and a["mode"] == "nmpcf-m")
    sc = parse_scenario(apply_axes(run.config), "test")
    s = run_scenario(sc, "nmpcf-m", seed=3)
    names = list(sc.all_names)
    d = np.hypot(*(s.states[:, names.index("F1"), :2] - s.states[:, names.index("X1"), :2]).T)
    k0 = int(np.argmin(d))
    assert f"F1-X1 closest {d[k0]:.1f} m at t = {s.t[k0]:.1f} s" in summary, summary
    steps: list[int] = s.meta["safety_infeasible_steps"]["F1"]  # type: ignore[index]
    assert steps, "the case must have infeasible steps to check them"  # (2x noise, mu = 0: it has)
    assert f"first infeasible step (any vehicle) t = {s.t[steps[0]]:.1f} s" in summary, summary
    shown = {round(float(r[0]) / s.dt) for r in rows}
    assert shown == set(range(k0 - 80, k0 + 21)) & set(range(len(s.commands)))
    flagged = {round(float(r[0]) / s.dt) for r in rows if r[4].strip() == "yes"}
    assert flagged == set(steps) & shown and flagged  # the infeasible column is the filter's own count
    for r in rows:  # the command column is what F1 flew
        k = round(float(r[0]) / s.dt)
        assert [r[7].strip(), r[8].strip()] == [f"{s.commands[k, 1, 0]:.2f}", f"{s.commands[k, 1, 1]:.2f}"], r


@pytest.mark.parametrize(("extra", "needle"), [
    (["--variant", "nope", "--seed", "3"], "no run with variant 'nope', seed 3 and mode 'nmpcf-m'"),
    (["--variant", "filter alone", "--seed", "3"], "several runs match: give --scenario and --noise, one of"),
    ([*_RUN, "--set", "{1"], "--set '{1': not a JSON object of scenario keys"),
    ([*_RUN, "--set", '{"controller.mu": -1}'], "key 'controller.mu' = -1: must be a number"),
    ([*_RUN, "--intruder", "X9"], "no 'F1' or 'X9'"),
])
def test_bad_input_is_one_line_and_exit_2(capsys: pytest.CaptureFixture[str], extra: list[str], needle: str) -> None:
    assert _tool().main([str(_CAMPAIGN), *extra]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("encounter_trace: ") and needle in err[0], err
