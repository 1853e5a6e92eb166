"""Campaign files, their expansion into keyed runs, one flight's row, and the Parquet store (no Dask here)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
import yaml

from nmpc_formation.campaign import CampaignError, ResultStore, fly, load_campaign, parse_campaign
from nmpc_formation.campaign.spec import apply_axes
from nmpc_formation.cli import robustness


def _campaign(root: Path, **over: object):
    base = {"name": "t", "scenario": "config/scenarios/paper.yaml", "duration_s": 5.0, "modes": ["nmpcf-m"],
            "seeds": [0]}
    return parse_campaign({**base, **over}, "t.yaml", base_dir=root)


def test_the_shipped_campaigns_expand_into_distinct_runs(root: Path) -> None:
    smoke = load_campaign(root / "config" / "campaigns" / "smoke.yaml")
    big = load_campaign(root / "config" / "campaigns" / "robustness.yaml")
    assert len(smoke.runs) == 16 and len(big.runs) == 1800  # 2 noise x 2 modes x 4 seeds; 3 x 2 x 3 x 100
    assert len({r.key for r in big.runs}) == 1800
    assert {(r.config["mode"], r.config["comm_failure_at_s"]) for r in big.runs} == {
        ("nmpcf", None), ("nmpcf-m", None), ("auto", 20.0)}
    again = load_campaign(root / "config" / "campaigns" / "smoke.yaml")
    assert [r.key for r in again.runs] == [r.key for r in smoke.runs]  # a key is a function of the run


def test_a_key_changes_with_any_value_of_the_run(root: Path) -> None:
    a = _campaign(root).runs[0]
    for over in ({"seeds": [1]}, {"duration_s": 6.0}, {"collision_radius_m": [31.0]}, {"modes": ["auto@3"]},
                 {"noise": [{"name": "n", "range_noise_m": 0.5}]}):
        assert _campaign(root, **over).runs[0].key != a.key, over


@pytest.mark.parametrize(("over", "needle"), [
    ({"modes": ["nmpc"]}, "'modes[0]' = 'nmpc': must be one of nmpcf"),
    ({"modes": ["auto@soon"]}, "'modes[0]' = 'auto@soon'"),
    ({"seeds": {"start": 5, "stop": 5}}, "'seeds.stop' = 5"),
    ({"noise": [{"name": "x", "los_noise_deg": 45}]}, "'noise[0].los_noise_deg' = 45: must be a number in [0, 30] deg"),
    ({"noise": [{"name": "x", "range_noise_m": 1.0, "rates": "scenario"}]}, "'noise[0].rates'"),
    ({"followers": [3]}, "'followers[0]' = 3: must be a number in [1, 2] (the scenario has 2)"),
    ({"sampling": "lhs"}, "'sampling' = 'lhs'"),
    ({"speed": 3}, "'speed' = 3: must be one of the known keys"),
    ({"scenario": "config/scenarios/nowhere.yaml"}, "'scenario': scenario"),
    ({"duration_s": 1e9}, "'duration_s' = 1000000000.0"),
])
def test_a_bad_campaign_gets_one_line_naming_the_key(root: Path, over: dict, needle: str) -> None:
    with pytest.raises(CampaignError) as err:
        _campaign(root, **over)
    assert needle in str(err.value) and "\n" not in str(err.value)
    assert str(err.value).startswith("campaign t.yaml: ")


def test_random_sampling_draws_n_runs_reproducibly(root: Path) -> None:
    over = {"sampling": {"random": {"samples": 7, "seed": 3}}, "seeds": {"start": 0, "stop": 1000},
            "modes": ["nmpcf", "nmpcf-m"]}
    a, b = _campaign(root, **over), _campaign(root, **over)
    assert len(a.runs) == 7 and [r.key for r in a.runs] == [r.key for r in b.runs]
    c = _campaign(root, **{**over, "sampling": {"random": {"samples": 7, "seed": 4}}})
    assert [r.key for r in c.runs] != [r.key for r in a.runs]


def test_axes_are_applied_to_the_scenario_document(root: Path) -> None:
    run = _campaign(root, modes=["auto@3"], followers=[1], collision_radius_m=[33.0],
                    noise=[{"name": "n", "range_noise_m": 2.0, "los_noise_deg": 1.0, "dropout_probability": 0.1}],
                    initial_perturbation=[{"position_sigma_m": 10.0, "heading_sigma_deg": 5.0}]).runs[0]
    doc = apply_axes(run.config)
    assert doc["duration_s"] == 5.0 and doc["missions"][-1]["end_s"] == 5.0
    assert doc["communication"]["failure_at_s"] == 3.0 and run.config["mode"] == "auto"
    assert list(doc["followers"]) == ["F1"] and all(set(m["slots"]) == {"F1"} for m in doc["missions"])
    assert doc["controller"]["collision_radius_m"] == 33.0
    assert doc["sensors"]["range_noise_m"] == 2.0 and doc["sensors"]["rates"] == "estimated"
    base = yaml.safe_load((root / "config" / "scenarios" / "paper.yaml").read_text())
    moved = [a - b for a, b in zip(doc["followers"]["F1"]["initial"], base["followers"]["F1"]["initial"])]
    assert any(abs(m) > 1e-6 for m in moved[2:])  # perturbed position
    assert apply_axes(run.config) == doc  # the same seed perturbs the same way
    ideal = apply_axes(_campaign(root).runs[0].config)
    assert ideal.get("sensors") == base.get("sensors")  # a level without noise keeps the scenario's sensors


def test_a_campaign_flight_is_the_robustness_tools_flight(root: Path) -> None:
    """The same flight two ways: the robustness campaign file through campaign.fly, and cli.robustness."""
    big = load_campaign(root / "config" / "campaigns" / "robustness.yaml")
    run = next(r for r in big.runs if r.config["scenario"]["name"] == "paper" and r.config["noise"]["name"] == "2x"
               and r.config["mode"] == "auto" and r.config["seed"] == 3)
    row = fly(run)
    ref = robustness.fly((str(root / "config" / "scenarios"), "paper", "2x", "auto@20", 3))
    assert row["status"] == "ok", row["error"]
    assert row["min_separation_m"] == ref["min_sep_m"] and row["terminal_range_m"] == ref["terminal_m"]
    assert row["at_cap"] == ref["at_cap"] and row["max_abs_u_mps2"] == ref["max_abs_u"]


def test_a_flight_that_cannot_start_is_a_failed_row_not_an_exception(root: Path) -> None:
    run = _campaign(root, collision_radius_m=[300.0]).runs[0]  # the paper's vehicles start ~210 m apart
    row = fly(run)
    assert row["status"] == "failed" and "inside R_c = 300 m" in row["error"] and row["run_key"] == run.key
    broken = dataclasses.replace(run, config={**run.config, "scenario": {"name": "x"}})
    row = fly(broken)
    assert row["status"] == "failed" and row["error"].startswith("ScenarioError: ")


def test_the_store_keeps_one_row_per_run_and_prefers_a_success(tmp_path: Path) -> None:
    store = ResultStore(tmp_path / "runs")
    assert store.rows() == [] and store.write([]) is None
    base = {"run_key": "a", "campaign": "t", "mode": "nmpcf", "seed": 0, "status": "failed", "error": "boom",
            "terminal_range_m": None}
    store.write([base, {**base, "run_key": "b", "status": "ok", "error": "", "terminal_range_m": [1.0, 2.0]}])
    store.write([{**base, "status": "ok", "error": "", "terminal_range_m": [0.5]}, {**base, "run_key": "b"}])
    rows = {r["run_key"]: r for r in store.rows()}
    assert len(store.rows()) == 2 and rows["a"]["terminal_range_m"] == [0.5] and rows["b"]["status"] == "ok"
    assert store.keys() == {"a", "b"} and not list((tmp_path / "runs").glob(".*.tmp"))
    (tmp_path / "runs" / "part-999999-broken.parquet").write_bytes(b"PAR1 not really")
    with pytest.raises(OSError, match="part-999999-broken.parquet: not a readable Parquet part"):
        store.rows()


def test_a_ctrl_c_while_the_cluster_closes_still_closes_it_and_is_reported() -> None:
    """Seen in CI: SIGINT after the last flight, during LocalCluster.close, ended the CLI with a traceback (and
    would have left the cluster's worker processes); now the close is tried again and the run counts as
    interrupted."""
    from nmpc_formation.campaign.execute import _close

    class Part:
        def __init__(self, interrupts: int) -> None:
            self.interrupts, self.closed = interrupts, 0

        def close(self, timeout: float) -> None:
            if self.interrupts:
                self.interrupts -= 1
                raise KeyboardInterrupt
            self.closed += 1

    client, cluster = Part(0), Part(1)
    assert _close(client, cluster) is True  # type: ignore[arg-type]
    assert client.closed == 1 and cluster.closed == 1
    assert _close(Part(0), None) is False  # type: ignore[arg-type]


@pytest.mark.parametrize(("over", "needle"), [
    ({"scenario": []}, "'scenario' = []: must be the path of a scenario file"),
    ({"modes": []}, "'modes' = []: must be a list of 1 to 1000 modes"),
    ({"seeds": []}, "'seeds' = []: must be a list of 1 to 1000 integer seeds"),
    ({"noise": []}, "'noise' = []: must be a list of 1 to 1000 noise levels"),
    ({"comm_failure_at_s": []}, "'comm_failure_at_s' = []: must be a list of 1 to 1000 times"),
    ({"collision_radius_m": []}, "'collision_radius_m' = []: must be a list of 1 to 1000 radii"),
    ({"followers": []}, "'followers' = []: must be a list of 1 to 1000 counts"),
    ({"initial_perturbation": []}, "'initial_perturbation' = []: must be a list of 1 to 1000 perturbations"),
    ({"sampling": {"random": {"samples": 0}}}, "'sampling.random.samples' = 0"),
])
def test_an_empty_axis_is_one_line_not_a_traceback(root: Path, over: dict, needle: str) -> None:
    """Issue 25: scenario: [] raised ValueError: min() arg is an empty sequence."""
    with pytest.raises(CampaignError) as err:
        _campaign(root, **over)
    assert str(err.value).startswith("campaign t.yaml: ") and needle in str(err.value) and "\n" not in str(err.value)


def _base(tmp_path: Path, root: Path, change) -> Path:  # type: ignore[no-untyped-def]
    doc = yaml.safe_load((root / "config" / "scenarios" / "paper.yaml").read_text())
    change(doc)
    (tmp_path / "bad.yaml").write_text(yaml.safe_dump(doc), encoding="utf-8")
    camp = tmp_path / "c.yaml"
    camp.write_text(yaml.safe_dump({"name": "t", "scenario": ["bad.yaml"], "duration_s": 5.0}), encoding="utf-8")
    return camp


def _on_leader(doc: dict) -> None:
    doc["followers"]["F1"]["initial"] = list(doc["leader"]["initial"])


def _beyond_u_max(doc: dict) -> None:
    doc["leader"]["acceleration"]["normal"]["amplitude"] = 100.0


@pytest.mark.parametrize(("change", "needle"), [
    (_on_leader, "vehicles leader and F1 start 0 m apart, inside R_c = 30 m"),
    (_beyond_u_max, "profile 'leader.acceleration.normal' peaks at 86.86 m/s^2 (t = 1.5 s), beyond u_max = 19.62"),
])
def test_a_base_scenario_the_loader_refuses_stops_the_campaign_before_any_flight(
        tmp_path: Path, root: Path, capsys: pytest.CaptureFixture[str], change, needle: str) -> None:  # type: ignore[no-untyped-def]
    from nmpc_formation.cli import campaign as cli

    camp = _base(tmp_path, root, change)
    assert cli.main([str(camp), "--out", str(tmp_path / "out"), "--no-plots"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith(f"formation-campaign: campaign {camp}: 'scenario[0]': scenario "), err
    assert needle in err[0], err
    assert not (tmp_path / "out").exists()  # nothing flown, no result folder


def test_a_ctrl_c_while_the_cluster_closes_is_noted_not_raised_into_the_close() -> None:
    """Interrupting distributed's close printed a traceback from inside distributed (its sync cancel callback, seen
    in CI and in a loaded run here) and could leave worker processes behind: the close now runs to its end and the
    Ctrl-C is reported (the campaign exits 130, "run the same command again")."""
    import os
    import signal
    import time

    from nmpc_formation.campaign.execute import _close

    class Part:
        def __init__(self) -> None:
            self.calls, self.finished = 0, 0

        def close(self, timeout: float) -> None:
            self.calls += 1
            os.kill(os.getpid(), signal.SIGINT)  # Ctrl-C while it closes
            time.sleep(0.05)  # (the signal is handled meanwhile)
            self.finished += 1

    client, cluster = Part(), Part()
    before = signal.getsignal(signal.SIGINT)
    assert _close(client, cluster) is True  # type: ignore[arg-type]
    assert (client.calls, client.finished, cluster.calls, cluster.finished) == (1, 1, 1, 1)
    assert signal.getsignal(signal.SIGINT) is before  # the handler is put back


def test_a_ctrl_c_while_rows_are_written_keeps_them_and_is_reported(tmp_path: Path) -> None:
    """Seen in CI: SIGINT after the last flight, inside the final pq.write_table, lost those rows and ended the CLI
    with a traceback (exit -2). The write now runs to its end and the Ctrl-C is reported."""
    import os
    import signal
    import time

    from nmpc_formation.campaign.execute import _save

    class Interrupted(ResultStore):
        def write(self, rows: list[dict]) -> Path | None:
            os.kill(os.getpid(), signal.SIGINT)  # Ctrl-C while it writes
            time.sleep(0.05)  # (the signal is handled meanwhile)
            return super().write(rows)

    store = Interrupted(tmp_path / "runs")
    row = {"run_key": "a", "status": "ok", "seed": 1, "mode": "nmpcf-m", "terminal_range_m": [0.5]}
    before = signal.getsignal(signal.SIGINT)
    assert _save(store, [row]) is True
    assert store.keys() == {"a"} and not list((tmp_path / "runs").glob(".*.tmp"))
    assert signal.getsignal(signal.SIGINT) is before  # the handler is put back
    assert _save(ResultStore(tmp_path / "quiet"), [row]) is False


def test_a_cluster_lost_mid_campaign_is_one_line_naming_the_store_and_exit_2(
        tmp_path: Path, root: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    """A LocalCluster whose workers were stopped (SIGSTOP for minutes) and resumed lost its comms: the campaign said
    'cannot reach the Dask scheduler None'. It now says which cluster, that the flights done are kept, and how to go
    on."""
    from distributed.comm.core import CommClosedError

    from nmpc_formation.cli import campaign as cli

    def lost(*_a: object, **_k: object) -> None:
        raise CommClosedError("in <TCP (closed) ConnectionPool.register_worker_plugin>: Stream is closed")

    monkeypatch.setattr(cli, "run_campaign", lost)
    camp = _base(tmp_path, root, lambda doc: None)
    assert cli.main([str(camp), "--out", str(tmp_path / "out"), "--no-plots"]) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if line.startswith("formation-campaign:")]
    assert len(err) == 1, err
    assert err[0].startswith("formation-campaign: the local Dask cluster could not be reached or was lost: in <TCP")
    assert f"every flight finished before is in {tmp_path / 'out' / 'runs'}: run the same command again" in err[0]


def test_a_ctrl_c_that_escapes_the_campaign_is_one_line_and_exit_130(
        tmp_path: Path, root: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    """The writes and the close defer a Ctrl-C; one that comes between them still ends the CLI with its line, not a
    traceback."""
    from nmpc_formation.cli import campaign as cli

    def interrupted(*_a: object, **_k: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "run_campaign", interrupted)
    camp = _base(tmp_path, root, lambda doc: None)
    assert cli.main([str(camp), "--out", str(tmp_path / "out"), "--no-plots"]) == 130
    err = [line for line in capsys.readouterr().err.splitlines() if not line.startswith("campaign t: ") or
           "interrupted" in line]
    assert err == [f"campaign t: interrupted; every flight saved is in {tmp_path / 'out' / 'runs'}: run the same "
                   "command again to resume"], err
