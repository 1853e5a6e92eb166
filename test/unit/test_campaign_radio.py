"""Issue 28's radio campaigns: the shipped files expand as ROBUSTNESS.md says, a variant's ``modes``, the radio's
figure and table from a campaign's rows."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import pytest

from nmpc_formation.campaign import CampaignError, fly, load_campaign, parse_campaign, plot, summarise
from nmpc_formation.campaign.radio_figure import radio_figure, radio_markdown, radio_settings

_LOSSY = {"communication.loss_probability": 0.8}
_LATE = {"communication.latency_s": 2.0}
_BURST = {"communication.burst": {"p_good_to_bad": 0.02, "p_bad_to_good": 0.1, "loss_bad": 1.0}}


def _campaign(root: Path, **over: object):
    base = {"name": "t", "scenario": "config/scenarios/paper_noisy.yaml", "duration_s": 6.0,
            "modes": ["nmpcf", "nmpcf-m"], "seeds": [0]}
    return parse_campaign({**base, **over}, "t.yaml", base_dir=root)


@pytest.mark.parametrize(("name", "scenarios", "variants", "seeds"), [
    ("radio", ["paper_noisy"], 7, 100), ("radio_scenarios", ["crossing", "four_followers"], 5, 100),
    ("radio_jsbsim", ["paper_jsbsim"], 4, 100)])
def test_the_radio_campaigns_expand_as_documented(root: Path, name: str, scenarios: list[str], variants: int,
                                                  seeds: int) -> None:
    """nmpcf and auto in every radio setting, nmpcf-m (no intents) in the perfect one only, every seed a cell."""
    camp = load_campaign(root / "config" / "campaigns" / f"{name}.yaml")
    cells = Counter((r.config["scenario"]["name"], r.config["variant"]["name"], r.config["mode"]) for r in camp.runs)
    assert len(camp.runs) == len(scenarios) * (2 * variants + 1) * seeds == len({r.key for r in camp.runs})
    assert set(cells.values()) == {seeds} and {s for s, _, _ in cells} == set(scenarios)
    assert {v for _, v, m in cells if m == "nmpcf-m"} == {"perfect"}
    assert all(r.config["variant"].keys() == {"name", "set"} for r in camp.runs)
    settings = radio_settings(camp)
    assert len(settings) == len(scenarios) * variants
    assert settings[(scenarios[0], "burst 17 % 1 s")] == pytest.approx(
        {"latency_s": 0.0, "loss": 0.02 / 0.12, "burst": True, "max_age_s": 1.0})  # pi_b = p_gb / (p_gb + p_bg)


def test_a_variant_listing_every_mode_keeps_the_keys_of_one_without_modes(root: Path) -> None:
    plain = _campaign(root, variants=[{"name": "late", "set": _LATE}])
    listed = _campaign(root, variants=[{"name": "late", "set": _LATE, "modes": ["nmpcf-m", "nmpcf"]}])
    assert [r.key for r in listed.runs] == [r.key for r in plain.runs] and len(plain.runs) == 2
    only = _campaign(root, variants=[{"name": "late", "set": _LATE, "modes": ["nmpcf"]},
                                     {"name": "lossy", "set": _LOSSY}])
    assert [(r.config["variant"]["name"], r.config["mode"]) for r in only.runs] == [
        ("late", "nmpcf"), ("lossy", "nmpcf"), ("lossy", "nmpcf-m")]
    assert only.runs[0].key == plain.runs[0].key


@pytest.mark.parametrize(("modes", "needle"), [
    ([], "'variants[0].modes' = []: must be a list of 1 to 1000 modes"),
    (["auto"], "'variants[0].modes' = 'auto': must be one of the campaign's modes (nmpcf, nmpcf-m)"),
    ("nmpcf", "'variants[0].modes' = 'nmpcf': must be a list"),
])
def test_a_bad_variant_mode_is_one_line(root: Path, modes: object, needle: str) -> None:
    with pytest.raises(CampaignError) as err:
        _campaign(root, variants=[{"name": "late", "set": _LATE, "modes": modes}])
    assert str(err.value).startswith("campaign t.yaml: ") and needle in str(err.value) and "\n" not in str(err.value)


def test_nmpcf_m_flies_the_same_on_any_radio_and_nmpcf_does_not(root: Path) -> None:
    """Why radio*.yaml fly nmpcf-m once: it uses no intent, so a late, lossy or bursty radio changes no bit of it."""
    camp = _campaign(root, variants=[{"name": "perfect", "set": {"communication.latency_s": 0.0}},
                                     {"name": "late", "set": _LATE}, {"name": "lossy", "set": _LOSSY},
                                     {"name": "burst", "set": _BURST}])
    rows = {(r.config["variant"]["name"], r.config["mode"]): fly(r) for r in camp.runs}
    assert all(r["status"] == "ok" for r in rows.values())
    estimate = [rows[(v, "nmpcf-m")]["terminal_range_m"] for v in ("perfect", "late", "lossy", "burst")]
    assert all(e == estimate[0] for e in estimate)
    # 2 s late with the 1 s bound: no intent young enough, nmpcf assumes no acceleration
    late, perfect = rows[("late", "nmpcf")]["terminal_range_m"], rows[("perfect", "nmpcf")]["terminal_range_m"]
    assert max(abs(a - b) for a, b in zip(late, perfect)) > 1.0  # 7.7 m here


def _entry(variant: str, mode: str, p50: float, p90: float, below: int) -> dict[str, object]:
    return {"scenario": "s", "variant": variant, "mode": mode, "runs": 10, "failed": 0, "p50": p50, "p90": p90,
            "below_rc": below, "min_sep": 40.0 + p90}


def test_the_radio_table_has_a_column_group_per_mode(tmp_path: Path) -> None:
    settings = {("s", "perfect"): {"latency_s": 0.0, "loss": 0.0, "burst": False, "max_age_s": 1.0},
                ("s", "late"): {"latency_s": 2.0, "loss": 0.0, "burst": False, "max_age_s": 1.0},
                ("s", "lossy"): {"latency_s": 0.0, "loss": 0.5, "burst": False, "max_age_s": 1.0},
                ("s", "burst"): {"latency_s": 0.0, "loss": 0.17, "burst": True, "max_age_s": 1.0}}
    summary = [_entry("perfect", "nmpcf", 1.0, 1.8, 0), _entry("perfect", "nmpcf-m", 0.3, 0.9, 0),
               _entry("late", "nmpcf", 6.0, 7.9, 2), _entry("lossy", "nmpcf", 1.1, 1.7, 0),
               _entry("burst", "nmpcf", 0.9, 1.6, 1)]
    lines = radio_markdown(summary, settings).splitlines()
    assert lines[0] == ("| scenario | radio | runs a cell | nmpcf: p50 / p90 (m) | nmpcf-m: p50 / p90 (m) | "
                        "nmpcf: below R_c | nmpcf-m: below R_c | closest (m) |")
    assert lines[2] == "| s | perfect | 10 | 1.00 / 1.80 | 0.30 / 0.90 | 0 | 0 | 40.9 |"
    assert lines[3] == "| s | late | 10 | 6.00 / 7.90 | - | 2 | - | 47.9 |"
    png = radio_figure(summary, settings, "s", tmp_path / "radio_s.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20_000


def test_a_radio_campaign_plots_one_radio_figure_per_scenario(root: Path, tmp_path: Path) -> None:
    camp = _campaign(root, scenario=["config/scenarios/paper_noisy.yaml", "config/scenarios/crossing.yaml"],
                     duration_s=2.0, noise=[{"name": "1x", "range_noise_m": 1.0}],
                     variants=[{"name": "perfect", "set": {"communication.latency_s": 0.0}},
                               {"name": "lossy", "set": _LOSSY, "modes": ["nmpcf"]}])
    rows = [fly(r) for r in camp.runs]
    settings = radio_settings(camp)
    assert settings[("crossing", "lossy")]["loss"] == 0.8 and settings[("paper_noisy", "perfect")]["loss"] == 0.0
    paths = plot(rows, tmp_path, variants=["perfect", "lossy"], radio=settings)
    assert {p.name for p in paths} >= {"radio_paper_noisy.png", "radio_crossing.png", "terminal_error_by_variant.png"}
    assert len(summarise(rows)) == 6
    table = radio_markdown(summarise(rows), settings).splitlines()[2:]  # grouped by scenario, variants in order
    assert [ln.split(" | ")[:2] for ln in table] == [["| paper_noisy", "perfect"], ["| paper_noisy", "lossy"],
                                                    ["| crossing", "perfect"], ["| crossing", "lossy"]]
    no_sweep = _campaign(root, variants=[{"name": "a", "set": {"controller.horizon_steps": 50}},
                                         {"name": "b", "set": {"controller.horizon_steps": 40}}])
    assert radio_settings(no_sweep) == {} and radio_settings(_campaign(root)) == {}
