"""A campaign file (YAML): a base scenario and the axes to vary, expanded into one run per flight.

Every run is a plain JSON-able mapping (the scenario document with the axes applied, mode, seed and the
axis values), keyed by a hash of all of it: a rerun of the same campaign finds its finished runs by key.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..core.errors import FormationError
from ..core.follower import MODES
from ..core.scenario import parse_scenario, read_yaml, truncate_document

__all__ = ["CampaignError", "Campaign", "Run", "load_campaign", "parse_campaign", "run_key", "MAX_RUNS"]

MAX_RUNS = 1_000_000
"""More flights than any campaign needs (10^6 x 1 s is 12 core-days); a typo in a range stops here."""

_TOP = {"name", "description", "scenario", "duration_s", "modes", "seeds", "noise", "comm_failure_at_s",
        "collision_radius_m", "followers", "initial_perturbation", "variants", "sampling"}
_NOISE = {"name", "range_noise_m", "los_noise_deg", "dropout_probability", "rates"}
_PERTURB = {"position_sigma_m", "heading_sigma_deg"}
_VARIANT = {"name", "set", "modes"}
MAX_VARIANT_KEYS = 100
"""Scenario keys one variant may set (a variant is a handful of keys; a pasted scenario stops here)."""


class CampaignError(FormationError, ValueError):
    """A campaign file is invalid; the message names the file, the key, the value and what is allowed."""


@dataclass(frozen=True)
class Run:
    """One flight of a campaign."""

    key: str
    """Hash of ``config`` (16 hex digits): the run's identity across reruns."""
    config: dict[str, Any]
    """scenario (the document flown), mode, seed and one value per axis (the cell)."""


@dataclass(frozen=True)
class Campaign:
    name: str
    source: str
    runs: tuple[Run, ...]
    axes: tuple[str, ...]
    """The axis columns of a run (its cell without the seed), in the order the summary groups by."""


def run_key(config: dict[str, Any]) -> str:
    """16 hex digits of SHA-256 over the canonical JSON of a run's configuration."""
    text = json.dumps(config, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


class _Where:
    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, key: str, value: Any, allowed: str) -> CampaignError:
        shown = repr(value)
        shown = shown if len(shown) <= 60 else shown[:57] + "..."
        return CampaignError(f"campaign {self.source}: '{key}' = {shown}: must be {allowed}")

    def number(self, key: str, value: Any, lo: float, hi: float, unit: str = "") -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not lo <= float(value) <= hi:
            raise self.fail(key, value, f"a number in [{lo:g}, {hi:g}]{' ' + unit if unit else ''}")
        return float(value)

    def items(self, key: str, value: Any, what: str) -> list[Any]:
        if not isinstance(value, list) or not value or len(value) > 1000:
            raise self.fail(key, value, f"a list of 1 to 1000 {what}")
        return value

    def mapping(self, key: str, value: Any, allowed: set[str]) -> dict[str, Any]:
        if not isinstance(value, dict):
            raise self.fail(key, value, f"a mapping with keys {', '.join(sorted(allowed))}")
        extra = sorted(str(k) for k in value if k not in allowed)
        if extra:
            raise self.fail(f"{key}.{extra[0]}" if key else extra[0], value[extra[0]],
                            f"one of the known keys ({', '.join(sorted(allowed))})")
        return value


def load_campaign(path: str | Path) -> Campaign:
    """Read, validate and expand a campaign file; raises CampaignError (or ScenarioError) with one line."""
    p = Path(path)
    try:
        data = read_yaml(p)
    except FormationError as exc:
        raise CampaignError(str(exc).replace("scenario ", "campaign ", 1)) from None
    return parse_campaign(data, str(p), base_dir=p.parent)


def parse_campaign(data: Any, source: str = "<memory>", base_dir: Path | None = None) -> Campaign:
    """Validate a campaign mapping and expand it into runs (``scenario`` is relative to ``base_dir``)."""
    w = _Where(source)
    top = w.mapping("", data, _TOP)
    name = top.get("name")
    if not isinstance(name, str) or not name.strip():
        raise w.fail("name", name, "a non-empty string")
    scen = top.get("scenario")
    paths = scen if isinstance(scen, list) else [scen]
    if not paths:
        raise w.fail("scenario", scen, "the path of a scenario file relative to the campaign file (or a list of 1-100)")
    documents = []
    for i, one in enumerate(paths):
        key = f"scenario[{i}]" if isinstance(scen, list) else "scenario"
        if not isinstance(one, str) or not one or len(paths) > 100:
            raise w.fail(key, one, "the path of a scenario file relative to the campaign file (or a list of 1-100)")
        try:
            doc = read_yaml((base_dir or Path.cwd()) / one)
        except FormationError as exc:
            raise CampaignError(f"campaign {source}: '{key}': {exc}") from None
        if not isinstance(doc, dict) or not isinstance(doc.get("followers"), dict):
            raise w.fail(key, one, "a scenario file (with a followers mapping)")
        documents.append(doc)
    duration = top.get("duration_s")
    if duration is not None:
        longest = min(float(d.get("duration_s", 0.0)) for d in documents)
        duration = w.number("duration_s", duration, 0.1, longest, "s (at most the shortest scenario's)")
    for i, doc in enumerate(documents):  # each base as flown (cut to duration_s) loads, or no run is made
        _base_loads(w, f"scenario[{i}]" if isinstance(scen, list) else "scenario", doc, duration, str(paths[i]))
    modes = [str(m) for m in w.items("modes", top.get("modes", ["nmpcf-m"]), "modes")]
    for i, m in enumerate(modes):
        mode, _, at = m.partition("@")
        if mode not in MODES:
            raise w.fail(f"modes[{i}]", m, f"one of {', '.join(MODES)}, optionally @T (radio lost at T s)")
        if at:
            try:
                w.number(f"modes[{i}]", float(at), 0.0, 1e6, "s after the @")
            except ValueError:
                raise w.fail(f"modes[{i}]", m, "MODE@T with T a number of seconds (e.g. auto@20)") from None
    seeds = _seeds(w, top.get("seeds", [0]))
    noise = [_noise(w, i, n) for i, n in enumerate(w.items("noise", top.get("noise", [{"name": "ideal"}]),
                                                             "noise levels"))]
    names = [n["name"] for n in noise]
    if len(set(names)) != len(names):
        raise w.fail("noise", names, "levels with distinct names")
    fails = [None if v is None else w.number(f"comm_failure_at_s[{i}]", v, 0.0, 1e6, "s")
             for i, v in enumerate(w.items("comm_failure_at_s", top.get("comm_failure_at_s", [None]), "times"))]
    radii = [None if v is None else w.number(f"collision_radius_m[{i}]", v, 0.0, 1e4, "m")
             for i, v in enumerate(w.items("collision_radius_m", top.get("collision_radius_m", [None]), "radii"))]
    n_fol = min(len(d["followers"]) for d in documents)
    followers = [None if v is None else int(w.number(f"followers[{i}]", v, 1, n_fol, f"(the scenario has {n_fol})"))
                 for i, v in enumerate(w.items("followers", top.get("followers", [None]), "counts"))]
    perturb = [_perturb(w, i, v) for i, v in enumerate(w.items(
        "initial_perturbation", top.get("initial_perturbation", [{}]), "perturbations"))]
    axes_values: dict[str, list[Any]] = {
        "scenario": documents, "noise": noise, "comm_failure_at_s": fails, "collision_radius_m": radii,
        "followers": followers, "initial_perturbation": perturb, "mode": modes}
    if "variants" in top:  # only then in a run's config: the keys of campaigns without the axis stay as they were
        variants = [_variant(w, i, v) for i, v in enumerate(w.items("variants", top["variants"], "variants"))]
        labels = [v["name"] for v in variants]
        if len(set(labels)) != len(labels):
            raise w.fail("variants", labels, "variants with distinct names")
        for i, v in enumerate(top["variants"]):  # a variant's own modes: a subset of the campaign's
            if "modes" in v:
                variants[i]["modes"] = _variant_modes(w, i, v["modes"], modes)
        for i, doc in enumerate(documents):
            for v in variants:
                _base_loads(w, f"variants[{labels.index(v['name'])}] on scenario[{i}]", _with_variant(doc, v),
                            duration, str(paths[i]))
        axes_values = {"variant": variants, **axes_values}
    cells: list[tuple[Any, ...]] = [c for c in itertools.product(*axes_values.values())
                                    if _flies(dict(zip(axes_values, c)))]
    combos = _sample(w, top.get("sampling", "grid"), cells, seeds)
    runs = []
    for cell, seed in combos:
        values = dict(zip(axes_values, cell))
        if "variant" in values:  # its modes only select cells: the run's configuration is its name and keys
            values["variant"] = {k: values["variant"][k] for k in ("name", "set")}
        mode, _, at = values["mode"].partition("@")
        if at:  # this mode's own radio loss replaces the comm_failure_at_s axis
            values.update(mode=mode, comm_failure_at_s=float(at))
        config = {"campaign": name, "duration_s": duration, "seed": seed, **values}
        runs.append(Run(run_key(config), config))
    return Campaign(name=name, source=source, runs=tuple(runs), axes=tuple(axes_values))


def _base_loads(w: _Where, key: str, doc: dict[str, Any], duration: float | None, path: str) -> None:
    """The scenario loader's one line (its keys, its physics: issue 25) for a base scenario as the campaign flies
    it without axes (cut to ``duration`` s); a bad axis combination is a failed run (config/campaigns/README.md)."""
    flown: dict[str, Any] = json.loads(json.dumps(doc))
    if duration is not None:
        truncate_document(flown, duration)
    try:
        parse_scenario(flown, path)
    except FormationError as exc:
        raise CampaignError(f"campaign {w.source}: '{key}': {exc}") from None


def _variant(w: _Where, i: int, value: Any) -> dict[str, Any]:
    """``{name, set: {dotted.key: value}}``: the keys as paths into the scenario document."""
    key = f"variants[{i}]"
    v = w.mapping(key, value, _VARIANT)
    name = v.get("name")
    if not isinstance(name, str) or not name.strip():
        raise w.fail(f"{key}.name", name, "a non-empty string (the variant's label)")
    settings = v.get("set")
    if not isinstance(settings, dict) or not settings or len(settings) > MAX_VARIANT_KEYS:
        raise w.fail(f"{key}.set", settings,
                     f"a mapping of 1 to {MAX_VARIANT_KEYS} dotted scenario keys to values (e.g. truth.model: jsbsim)")
    for path in settings:
        parts = str(path).split(".")
        if not isinstance(path, str) or not all(p.strip() == p and p for p in parts):
            raise w.fail(f"{key}.set", path, "dotted scenario keys such as controller.safety_filter")
    try:  # the document travels as JSON: a value that is not JSON-able (a date, .nan) is refused here
        json.dumps(settings, allow_nan=False)
    except (TypeError, ValueError):
        raise w.fail(f"{key}.set", settings,
                     "plain values (numbers, strings, booleans, null, lists, mappings)") from None
    return {"name": name, "set": json.loads(json.dumps(settings))}


def _variant_modes(w: _Where, i: int, value: Any, modes: list[str]) -> list[str]:
    """A variant's ``modes``: the campaign's modes it is flown in (e.g. ``[nmpcf-m]`` alone where the radio's
    keys do not change it); the others skip that variant."""
    key = f"variants[{i}].modes"
    chosen = [str(m) for m in w.items(key, value, "modes")]
    for m in chosen:
        if m not in modes:
            raise w.fail(key, m, f"one of the campaign's modes ({', '.join(modes)})")
    return chosen


def _flies(values: dict[str, Any]) -> bool:
    """False for a cell whose variant is not flown in its mode (the variant's ``modes``)."""
    v = values.get("variant")
    return v is None or "modes" not in v or values["mode"] in v["modes"]


def _with_variant(doc: dict[str, Any], variant: dict[str, Any]) -> dict[str, Any]:
    """A copy of the scenario document with the variant's keys set (intermediate mappings made as needed; a
    key whose parent is not a mapping replaces it, which the loader then refuses with its own line)."""
    out: dict[str, Any] = json.loads(json.dumps(doc))
    for path, value in variant["set"].items():
        *parents, leaf = path.split(".")
        node = out
        for p in parents:
            if not isinstance(node.get(p), dict):
                node[p] = {}
            node = node[p]
        node[leaf] = json.loads(json.dumps(value))
    return out


def _seeds(w: _Where, value: Any) -> list[int]:
    if isinstance(value, dict):
        w.mapping("seeds", value, {"start", "stop"})
        start = int(w.number("seeds.start", value.get("start", 0), 0, 2**31 - 1))
        stop = int(w.number("seeds.stop", value.get("stop"), start + 1, 2**31))
        return list(range(start, stop))
    seeds = w.items("seeds", value, "integer seeds (or {start, stop})")
    for i, s in enumerate(seeds):
        if isinstance(s, bool) or not isinstance(s, int) or not 0 <= s < 2**31:
            raise w.fail(f"seeds[{i}]", s, "an integer in [0, 2^31)")
    return [int(s) for s in seeds]


def _noise(w: _Where, i: int, value: Any) -> dict[str, Any]:
    key = f"noise[{i}]"
    n = w.mapping(key, value, _NOISE)
    name = n.get("name")
    if not isinstance(name, str) or not name:
        raise w.fail(f"{key}.name", name, "a non-empty string (the level's label)")
    out = {"name": name, "range_noise_m": w.number(f"{key}.range_noise_m", n.get("range_noise_m", 0.0), 0, 1000, "m"),
           "los_noise_deg": w.number(f"{key}.los_noise_deg", n.get("los_noise_deg", 0.0), 0, 30, "deg"),
           "dropout_probability": w.number(f"{key}.dropout_probability", n.get("dropout_probability", 0.0), 0, 0.99)}
    noisy = any(out[k] for k in ("range_noise_m", "los_noise_deg", "dropout_probability"))
    rates = n.get("rates", "estimated" if noisy else "scenario")
    if rates not in ("measured", "estimated", "scenario"):
        raise w.fail(f"{key}.rates", rates, "'measured', 'estimated' or 'scenario' (keep the scenario's sensors)")
    if rates == "scenario" and noisy:
        raise w.fail(f"{key}.rates", rates, "'measured' or 'estimated' for a level with noise or dropout")
    return {**out, "rates": rates}


def _perturb(w: _Where, i: int, value: Any) -> dict[str, float]:
    key = f"initial_perturbation[{i}]"
    p = w.mapping(key, value, _PERTURB)
    return {"position_sigma_m": w.number(f"{key}.position_sigma_m", p.get("position_sigma_m", 0.0), 0, 1e4, "m"),
            "heading_sigma_deg": w.number(f"{key}.heading_sigma_deg", p.get("heading_sigma_deg", 0.0), 0, 180, "deg")}


def _sample(w: _Where, value: Any, cells: list[tuple[Any, ...]], seeds: list[int]) -> list[tuple[tuple[Any, ...], int]]:
    """Grid: every cell with every seed (seed outermost, so a campaign cut short has every cell at nearly the
    same count). Random: ``samples`` draws of a cell and a seed with the sampler's own seed."""
    if value == "grid":
        total = len(cells) * len(seeds)
        if total > MAX_RUNS:
            raise w.fail("sampling", value, f"a grid of at most {MAX_RUNS} runs (this one has {total})")
        return [(c, s) for s in seeds for c in cells]
    spec = w.mapping("sampling", value, {"random"}) if isinstance(value, dict) else None
    if spec is None:
        raise w.fail("sampling", value, "'grid' or {random: {samples: N, seed: S}}")
    r = w.mapping("sampling.random", spec.get("random"), {"samples", "seed"})
    n = int(w.number("sampling.random.samples", r.get("samples"), 1, MAX_RUNS))
    rng = np.random.default_rng(int(w.number("sampling.random.seed", r.get("seed", 0), 0, 2**31 - 1)))
    picks = rng.integers(0, len(cells), size=n)
    draws = rng.integers(0, len(seeds), size=n)
    return [(cells[int(c)], seeds[int(s)]) for c, s in zip(picks, draws)]


def apply_axes(config: dict[str, Any]) -> dict[str, Any]:
    """The scenario document of a run: the base scenario with its axes applied (still to be validated)."""
    doc: dict[str, Any] = json.loads(json.dumps(config["scenario"]))
    if config.get("duration_s") is not None:
        truncate_document(doc, float(config["duration_s"]))
    nz = config["noise"]
    if nz["rates"] != "scenario":  # 'scenario': a level without noise that keeps the scenario's own sensors
        sensors = doc.setdefault("sensors", {})
        sensors.update({k: nz[k] for k in ("range_noise_m", "los_noise_deg", "dropout_probability", "rates")})
    doc.setdefault("communication", {})["failure_at_s"] = config["comm_failure_at_s"]
    if config["collision_radius_m"] is not None:
        doc.setdefault("controller", {})["collision_radius_m"] = config["collision_radius_m"]
    if config["followers"] is not None:
        keep = list(doc["followers"])[: int(config["followers"])]
        doc["followers"] = {k: doc["followers"][k] for k in keep}
        for m in doc.get("missions", []):
            m["slots"] = {k: v for k, v in (m.get("slots") or {}).items() if k in keep}
        doc.pop("reference", None)  # the published values are for the whole team
    _perturb_initial(doc, config["initial_perturbation"], int(config["seed"]))
    if "variant" in config:  # last: a variant's keys are what the run flies, whatever another axis set
        doc = _with_variant(doc, config["variant"])
    return doc


def _perturb_initial(doc: dict[str, Any], p: dict[str, float], seed: int) -> None:
    """Each follower's start moved by N(0, position_sigma) in X and Y and its velocity turned by
    N(0, heading_sigma), drawn from the run's seed (the same seed always starts the same way)."""
    if not p["position_sigma_m"] and not p["heading_sigma_deg"]:
        return
    rng = np.random.default_rng([seed, 0x1517])
    for f in doc["followers"].values():
        vx, vy, x, y = (float(v) for v in f["initial"])
        turn = math.radians(p["heading_sigma_deg"]) * rng.standard_normal()
        c, s = math.cos(turn), math.sin(turn)
        dx, dy = p["position_sigma_m"] * rng.standard_normal(2)
        f["initial"] = [vx * c - vy * s, vx * s + vy * c, x + float(dx), y + float(dy)]
