"""The campaign's ``variants`` axis: named sets of scenario keys by dotted path (a truth model, a filter, wind)."""

from __future__ import annotations

from pathlib import Path

import pytest

from nmpc_formation.campaign import CampaignError, fly, parse_campaign
from nmpc_formation.campaign.spec import apply_axes
from nmpc_formation.campaign.summary import markdown, summarise

_CUB = {"name": "cubs", "set": {"truth.model": "jsbsim", "truth.aircraft": "J3Cub", "truth.altitude_m": 300.0}}


def _campaign(root: Path, **over: object):
    base = {"name": "t", "scenario": "config/scenarios/paper.yaml", "duration_s": 5.0, "modes": ["nmpcf-m"],
            "seeds": [0]}
    return parse_campaign({**base, **over}, "t.yaml", base_dir=root)


def test_a_campaign_without_variants_keeps_its_run_keys(root: Path) -> None:
    """The axis enters a run's configuration only when the file has it: stored campaigns resume as they were."""
    run = _campaign(root).runs[0]
    assert "variant" not in run.config and run.key == "90beafc894286114"  # its key before the axis existed
    with_axis = _campaign(root, variants=[{"name": "same", "set": {"controller.horizon_steps": 50}}]).runs[0]
    assert with_axis.key != run.key and apply_axes(with_axis.config) == apply_axes(run.config)


def test_each_variant_sets_its_keys_last_and_is_a_cell(root: Path) -> None:
    camp = _campaign(root, seeds=[0, 1], noise=[{"name": "1x", "range_noise_m": 1.0}],
                     variants=[{"name": "pm", "set": {"controller.safety_filter": False}},
                               {"name": "filter", "set": {"controller.safety_filter": True,
                                                          "sensors.range_noise_m": 2.5}}])
    assert len(camp.runs) == 4 and camp.axes[0] == "variant" and len({r.key for r in camp.runs}) == 4
    docs = {r.config["variant"]["name"]: apply_axes(r.config) for r in camp.runs if r.config["seed"] == 0}
    assert docs["pm"]["controller"]["safety_filter"] is False and docs["pm"]["sensors"]["range_noise_m"] == 1.0
    assert docs["filter"]["controller"]["safety_filter"] is True
    assert docs["filter"]["sensors"]["range_noise_m"] == 2.5  # the variant's key wins over the noise axis
    assert docs["filter"]["sensors"]["rates"] == "estimated"  # the rest of the noise level stays


def test_a_variant_flies_what_it_sets_and_the_summary_splits_by_it(root: Path) -> None:
    camp = _campaign(root, variants=[{"name": "n50", "set": {"controller.horizon_steps": 50}},
                                     {"name": "n20", "set": {"controller.horizon_steps": 20}}])
    rows = [fly(r) for r in camp.runs]
    assert [r["status"] for r in rows] == ["ok", "ok"] and [r["variant"] for r in rows] == ["n50", "n20"]
    assert rows[0]["terminal_range_m"] != rows[1]["terminal_range_m"]  # a different horizon flies differently
    base = fly(_campaign(root).runs[0])
    assert base["variant"] is None and base["terminal_range_m"] == rows[0]["terminal_range_m"]  # N = 50: paper's
    table = markdown(summarise(rows))
    assert table.splitlines()[0].startswith("| variant | noise | mode |")
    assert {ln.split("|")[1].strip() for ln in table.splitlines()[2:]} == {"n50", "n20"}


def test_a_variant_can_change_the_truth_model(root: Path) -> None:
    camp = _campaign(root, scenario="config/scenarios/paper_jsbsim.yaml", duration_s=2.0, variants=[_CUB])
    doc = apply_axes(camp.runs[0].config)
    assert doc["truth"] == {"model": "jsbsim", "aircraft": "J3Cub", "altitude_m": 300.0}


@pytest.mark.parametrize(("variants", "needle"), [
    ([], "'variants' = []: must be a list of 1 to 1000 variants"),
    ([{"name": "a"}], "'variants[0].set' = None: must be a mapping of 1 to 100 dotted scenario keys"),
    ([{"name": "", "set": {"seed": 1}}], "'variants[0].name' = '': must be a non-empty string"),
    ([{"name": "a", "set": {"seed": 1}}, {"name": "a", "set": {"seed": 2}}],
     "'variants' = ['a', 'a']: must be variants with distinct names"),
    ([{"name": "a", "set": {"controller..dt_s": 0.1}}], "'variants[0].set' = 'controller..dt_s': must be dotted"),
    ([{"name": "a", "set": {"x": 1}, "what": 2}], "'variants[0].what' = 2: must be one of the known keys"),
    ([{"name": "a", "set": {"controller.horizon_steps": float("nan")}}], "must be plain values"),
    ([{"name": "ok", "set": {"seed": 1}}, {"name": "bad", "set": {"truth.model": "balloon"}}],
     "'variants[1] on scenario[0]': scenario config/scenarios/paper.yaml: key 'truth.model' = 'balloon'"),
    ([{"name": "bad", "set": {"controller.flaps": 1}}], "controller.flaps"),
])
def test_a_bad_variant_is_one_line_before_any_flight(root: Path, variants: list, needle: str) -> None:
    with pytest.raises(CampaignError) as err:
        _campaign(root, variants=variants)
    text = str(err.value)
    assert text.startswith("campaign t.yaml: ") and needle in text and "\n" not in text, text


def test_a_sweep_over_variants_gets_its_figure(tmp_path: Path) -> None:
    from nmpc_formation.campaign.summary import plot

    rows = [{"status": "ok", "mode": m, "variant": v, "seed": s, "range_noise_m": 1.0, "collision_radius_m": 30.0,
             "terminal_range_m": [0.5 * (i + 1) + 0.1 * s], "min_separation_m": 40.0 - i}
            for i, v in enumerate(("calm", "light", "moderate")) for m in ("nmpcf", "nmpcf-m") for s in range(3)]
    paths = plot(rows, tmp_path, None, ["calm", "light", "moderate", "severe"])  # severe: no rows, left out
    assert tmp_path / "terminal_error_by_variant.png" in paths
    assert (tmp_path / "terminal_error_by_variant.png").stat().st_size > 10_000
    no_axis = [{**r, "variant": None} for r in rows]
    assert tmp_path / "x" / "terminal_error_by_variant.png" not in plot(no_axis, tmp_path / "x")
