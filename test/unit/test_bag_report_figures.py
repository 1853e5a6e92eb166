"""formation-report's issue-13 figures: the leader-acceleration estimate from /diagnostics, terminal zooms, mission
labels, the truncated-bag warning beside every terminal figure, file names without '__'. No ROS."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from rosbags.rosbag2 import Reader, Writer
from rosbags.typesys import Stores, get_typestore
from test_bag_series import short_text

from nmpc_formation.bag import series_to_bag
from nmpc_formation.bag.report import _safe, main
from nmpc_formation.bag.report_figures import ZOOM_S, leader_estimates, truncation
from nmpc_formation.bag.series import load_run, reliable_qos
from nmpc_formation.core.scenario import parse_scenario
from nmpc_formation.core.simulator import Series, run_scenario
from nmpc_formation.interfaces import codec
from nmpc_formation.interfaces.rosbags_adapter import TypestoreFactory

TS = get_typestore(Stores.ROS2_JAZZY)
NEW = TypestoreFactory(TS)


def with_diagnostics(src: Path, dst: Path, series: Series, names: tuple[str, ...]) -> Path:
    """A copy of bag ``src`` plus one /diagnostics status per follower and step, as the follower nodes send them
    (keys step, est_leader_a_T_mps2, est_leader_a_N_mps2 from the series' estimate of the leader)."""
    with Reader(src) as r, Writer(dst, version=9) as w:
        conns = {c.id: w.add_connection(c.topic, c.msgtype, typestore=TS, offered_qos_profiles=[reliable_qos()])
                 for c in r.connections}
        for c, t, raw in r.messages():
            w.write(conns[c.id], t, raw)
        diag = w.add_connection("/diagnostics", codec.DIAGNOSTIC_ARRAY, typestore=TS,
                                offered_qos_profiles=[reliable_qos(depth=50)])
        for k in range(series.commands.shape[0]):
            sts = [codec.status(NEW, f"/{f}/follower", f, 0, "ok", {
                "step": k, "mode": "nmpcf-m", "est_leader_a_T_mps2": float(series.estimate[k, i, 0, 0]),
                "est_leader_a_N_mps2": float(series.estimate[k, i, 0, 1])}) for i, f in enumerate(names[1:])]
            w.write(diag, k * 100_000_000 + 1, TS.serialize_cdr(codec.diagnostic(NEW, k, series.dt, sts),
                                                                  codec.DIAGNOSTIC_ARRAY))
    return dst


@pytest.fixture(scope="module")
def flown(tmp_path_factory: pytest.TempPathFactory) -> tuple[Any, Series, Path, Path]:
    text = short_text()
    sc = parse_scenario(yaml.safe_load(text))
    s = run_scenario(sc, "nmpcf-m")
    d = tmp_path_factory.mktemp("fig")
    plain = series_to_bag(s, sc, text, d / "plain_nmpcf-m")
    return sc, s, plain, with_diagnostics(plain, d / "diag_nmpcf-m", s, sc.names)


def test_leader_estimates_are_the_followers_diagnostics(flown: tuple[Any, Series, Path, Path]) -> None:
    sc, s, plain, diag = flown
    est = leader_estimates(load_run(diag))
    assert set(est) == {"F1", "F2"}
    k = s.commands.shape[0]
    for i, f in enumerate(("F1", "F2")):
        np.testing.assert_allclose(est[f][:k], s.estimate[:, i, 0, :], rtol=1e-5, atol=1e-9)  # 6 digits on the wire
        assert np.isnan(est[f][k]).all()  # no solve at the last truth step
    assert abs(s.estimate[:, 0, 0, 1]).max() > 1.0  # the leader does turn: the test compares something
    assert leader_estimates(load_run(plain)) == {}


def test_report_draws_the_estimate_and_the_terminal_zooms(tmp_path: Path, flown: tuple[Any, Series, Path, Path],
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    _, _, _, diag = flown
    out = tmp_path / "rep"
    assert main([str(diag), "--out", str(out), "--index", "t"]) == 0
    files = json.loads((out / "files.json").read_text())["figures"]
    assert "leader_accel_estimate.png" in files and "output_errors.png" in files
    assert (out / "leader_accel_estimate.png").read_bytes()[:4] == b"\x89PNG"
    assert "warning" not in capsys.readouterr().err  # a complete bag: no truncation warning
    assert "last 10 s of each mission" in (out / "index.md").read_text()
    assert ZOOM_S == 10.0


def test_a_truncated_bag_is_warned_beside_every_terminal_figure(tmp_path: Path,
                                                                capsys: pytest.CaptureFixture[str]) -> None:
    text = short_text()
    sc = parse_scenario(yaml.safe_load(text))
    s = run_scenario(sc, "nmpcf")
    cut = Series(names=s.names, dt=s.dt, t=s.t[:41], states=s.states[:41], commands=s.commands[:40],
                 iterations=s.iterations[:40], solve_time=s.solve_time[:40], cost=s.cost[:40],
                 estimate=s.estimate[:40], intent_used=s.intent_used[:40])
    bag = series_to_bag(cut, sc, text, tmp_path / "cut_nmpcf")
    run = load_run(bag)
    assert truncation(run) == ("bag cut_nmpcf is truncated (ends at t = 4 s of 6 s): terminal values are not the "
                               "missions' ends")
    assert main([str(bag), "--out", str(tmp_path / "rep"), "--index", "cut"]) == 0
    index = (tmp_path / "rep" / "index.md").read_text()
    assert index.count("**Warning:** bag cut_nmpcf is truncated") == 2  # output errors and the trajectories
    err = capsys.readouterr().err
    line = next(x for x in err.splitlines() if "truncated" in x)
    assert line.startswith("formation-report: warning: bag cut_nmpcf is truncated")
    for name in ("table.txt", "output_errors.png", "trajectories_nmpcf.png"):
        assert name in line


def test_file_names_never_have_a_double_underscore(tmp_path: Path, flown: tuple[Any, Series, Path, Path]) -> None:
    _, _, plain, diag = flown
    assert _safe("NMPCF-M (paper_nmpcf-m)") == "nmpcf-m_paper_nmpcf-m"
    out = tmp_path / "two"
    assert main([str(plain), str(diag), "--out", str(out)]) == 0  # two NMPCF-M bags: labels name their folders
    names = [p.name for p in out.iterdir()]
    assert "trajectories_nmpcf-m_plain_nmpcf-m.png" in names
    assert not [n for n in names if "__" in n]
