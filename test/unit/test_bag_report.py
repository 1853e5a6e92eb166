"""formation-report: metrics JSON and table equal the core's; figures exist; bad input is one line."""

from __future__ import annotations

import json

import pytest
import yaml

from nmpc_formation.bag import series_to_bag
from nmpc_formation.bag.report import main, outputs
from nmpc_formation.bag.series import load_run
from nmpc_formation.core.metrics import format_table, mission_metrics
from nmpc_formation.core.scenario import parse_scenario
from nmpc_formation.core.simulator import run_scenario

from test_bag_series import short_text


def assert_same(a, b, where="missions"):
    """Equal structure and values; floats to 1e-12 relative (gamma travels as a quaternion: 1 ulp)."""
    if isinstance(a, dict):
        assert set(a) == set(b), where
        for k in a:
            assert_same(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b)):
            assert_same(x, y, f"{where}[{i}]")
    elif isinstance(a, float):
        assert a == pytest.approx(b, rel=1e-12, abs=1e-12), where
    else:
        assert a == b, where


@pytest.fixture(scope="module")
def three(tmp_path_factory):
    text = short_text()
    sc = parse_scenario(yaml.safe_load(text))
    d = tmp_path_factory.mktemp("modes")
    runs = {}
    for mode in ("nmpcf", "nmpcf-m", "nmpcf-zero"):
        s = run_scenario(sc, mode)
        runs[mode] = (s, series_to_bag(s, sc, text, d / mode))
    return sc, runs


def test_report_matches_core_metrics_and_writes_figures(tmp_path, three, capsys):
    sc, runs = three
    out = tmp_path / "rep"
    assert main([str(runs[m][1]) for m in ("nmpcf", "nmpcf-m", "nmpcf-zero")] + ["--out", str(out)]) == 0
    data = json.loads((out / "metrics.json").read_text())
    assert set(data) == {"NMPCF", "NMPCF-M", "NMPCF, zero assumption"}
    for label, mode in (("NMPCF", "nmpcf"), ("NMPCF-M", "nmpcf-m"), ("NMPCF, zero assumption", "nmpcf-zero")):
        s = runs[mode][0]
        core = mission_metrics(sc, s.states, s.commands)
        assert_same(data[label]["missions"], json.loads(json.dumps(core)))
        assert data[label]["mode"] == mode
        assert format_table(sc, core, mode) in (out / "table.txt").read_text()
    printed = capsys.readouterr().out
    assert "2.42" in printed  # the paper's NMPCF value printed beside ours
    files = json.loads((out / "files.json").read_text())["figures"]
    for name in ("leader_accel.png", "output_errors.png", "follower_commands.png", "output_difference.png",
                 "trajectories_nmpcf.png"):
        assert name in files
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_output_errors_are_zero_in_the_slot(three):
    sc, runs = three
    run = load_run(runs["nmpcf"][1])
    o = outputs(run)
    # step 0: F1 starts at (50, -200), leader at (120, 0): rho = hypot(70, 200)
    assert o["rho"][0, 0] == pytest.approx((70.0**2 + 200.0**2) ** 0.5, rel=1e-12)
    assert o["rho_err"][0, 0] == pytest.approx(70.0 - (70.0**2 + 200.0**2) ** 0.5, rel=1e-12)
    assert o["theta_d"][0, 0] == pytest.approx(-0.25 * 3.141592653589793)


def test_missing_bag_is_one_line_and_exit_2(tmp_path, capsys):
    assert main([str(tmp_path / "nope"), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "does not exist" in err and str(tmp_path / "nope") in err
