"""``formation-bag export BAG --csv DIR``: every topic as a CSV of flattened fields, and per follower the
derived series of the paper's figures.

``DIR/topics/<topic with / as .>.csv`` (``/F1/sensors/nav`` -> ``F1.sensors.nav.csv``; topic names hold
no '.'): one row per message in bag order, columns ``bag_time_ns`` then every field, nested messages
joined by '.', array elements by ``[i]`` (``pose.pose.position.x``, ``position[0]``,
``status[0].values[2].value``); a row without some column (a shorter array) leaves it empty.

``DIR/derived/<follower>.csv`` (needs ``/scenario`` and the truth topics): one row per step k, from
``series.load_run`` (truth and commands by header stamp) and ``report.outputs``:

    k, t_s, rho_m, lambda_rad, rho_d_m, theta_rad, theta_d_rad, rho_err_m (rho_d - rho),
    theta_err_rad (theta_d - theta, wrapped), slot_err_m (core.metrics.slot_errors; empty between
    missions), mode (the follower's active_mode on /diagnostics at step k, held), est_leader_a_T_mps2,
    est_leader_a_N_mps2 (its estimate of the leader's acceleration at k; empty when not reported),
    leader_a_T_mps2, leader_a_N_mps2 (the leader's commanded acceleration at k: the truth to compare)

lambda is the LOS angle from the follower to the leader; angles in rad, counter-clockwise from world x.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from ..core.metrics import slot_errors
from .check import Tally, checked
from .diagnostics import follower_statuses
from .errors import BagError
from .reader import BagReader
from .report import outputs
from .series import BagRun, load_run

__all__ = ["flatten", "topic_file_name", "export_csv", "DERIVED_COLUMNS"]

DERIVED_COLUMNS = ("k", "t_s", "rho_m", "lambda_rad", "rho_d_m", "theta_rad", "theta_d_rad", "rho_err_m",
                   "theta_err_rad", "slot_err_m", "mode", "est_leader_a_T_mps2", "est_leader_a_N_mps2",
                   "leader_a_T_mps2", "leader_a_N_mps2")


def flatten(msg: Any, prefix: str = "") -> Iterator[tuple[str, Any]]:
    """(column, value) of every leaf field of a rosbags message, depth first in field order."""
    if hasattr(msg, "__dataclass_fields__"):
        for name in msg.__dataclass_fields__:
            if name == "__msgtype__":
                continue
            yield from flatten(getattr(msg, name), f"{prefix}.{name}" if prefix else name)
    elif isinstance(msg, (list, tuple, np.ndarray)):
        if isinstance(msg, np.ndarray) and msg.dtype == np.uint8 and msg.ndim == 1 and len(msg) > 64:
            yield prefix, msg.tobytes().hex()  # a blob (image data, ...): one hex column, not thousands
            return
        for i, v in enumerate(msg):
            yield from flatten(v, f"{prefix}[{i}]")
    elif isinstance(msg, (np.generic,)):
        yield prefix, msg.item()
    else:
        yield prefix, msg


def _cell(v: Any) -> Any:
    if isinstance(v, float):
        return "" if math.isnan(v) else repr(v)
    if isinstance(v, bool):
        return int(v)
    return v


def topic_file_name(topic: str) -> str:
    """``/F1/sensors/nav`` -> ``F1.sensors.nav.csv``."""
    return topic.strip("/").replace("/", ".") + ".csv"


def _write_topics(reader: BagReader, folder: Path, tally: Tally) -> dict[str, int]:
    """One CSV per topic of the messages that hold (``check.checked``; the others counted in ``tally``);
    returns topic -> rows written."""
    rows: dict[str, list[dict[str, Any]]] = {}
    columns: dict[str, dict[str, None]] = {}
    for conn, ts, _, m in checked(reader, tally):
        row: dict[str, Any] = {"bag_time_ns": ts}
        row.update((k, _cell(v)) for k, v in flatten(m))
        cols = columns.setdefault(conn.topic, {"bag_time_ns": None})
        for k in row:
            cols.setdefault(k, None)
        rows.setdefault(conn.topic, []).append(row)
    folder.mkdir(parents=True, exist_ok=True)
    for topic in reader.info.topics:
        with (folder / topic_file_name(topic)).open("w", newline="", encoding="utf-8") as f:
            w = csv.DictWriter(f, fieldnames=list(columns.get(topic, {"bag_time_ns": None})), restval="")
            w.writeheader()
            w.writerows(rows.get(topic, []))
    return {t: len(rows.get(t, [])) for t in reader.info.topics}


def _num(vals: dict[str, str] | None, key: str) -> Any:
    if vals is None or key not in vals:
        return ""
    try:
        return repr(float(vals[key]))
    except ValueError:
        return ""


def _write_derived(reader: BagReader, run: BagRun, folder: Path) -> dict[str, int]:
    out = outputs(run)
    slot = slot_errors(run.scenario, run.states)
    gamma_l = run.states[:, 0, 3]
    reports = follower_statuses(reader, run.scenario)
    folder.mkdir(parents=True, exist_ok=True)
    written = {}
    k_cmd = run.commands.shape[0]
    for i, f in enumerate(run.scenario.followers):
        lam = (gamma_l - out["theta"][:, i] + np.pi) % (2 * np.pi) - np.pi
        mode = ""
        with (folder / f"{f.name}.csv").open("w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh)
            w.writerow(DERIVED_COLUMNS)
            for k, t in enumerate(run.t):
                vals = reports[f.name].get(k)
                mode = vals.get("active_mode", mode) if vals else mode
                lead = run.commands[k, 0] if k < k_cmd else (math.nan, math.nan)
                w.writerow([k, repr(float(t)), *(_cell(float(x)) for x in (
                    out["rho"][k, i], lam[k], out["rho_d"][k, i], out["theta"][k, i], out["theta_d"][k, i],
                    out["rho_err"][k, i], out["theta_err"][k, i], slot[k, i])),
                    mode, _num(vals, "est_leader_a_T_mps2"), _num(vals, "est_leader_a_N_mps2"),
                    _cell(float(lead[0])), _cell(float(lead[1]))])
        written[f.name] = len(run.t)
    return written


def export_csv(bag: str | Path, out: str | Path,
               derived: bool = True) -> tuple[dict[str, int], dict[str, int], str, Tally]:
    """Write the topic CSVs and (``derived`` and the bag has a scenario and truth) the per-follower ones.

    Returns (topic -> rows, follower -> rows, why there are no derived series or '', the tally of what was
    read: ``tally.damaged`` when messages were missing or did not decode, which are then not in the CSVs);
    BagError (one line) for a bad bag or an unwritable folder."""
    folder = Path(out)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise BagError(f"--csv {folder}: cannot be created ({exc.strerror or exc})") from None
    with BagReader(bag) as reader:
        tally = Tally.of(reader.info)
        try:
            per_topic = _write_topics(reader, folder / "topics", tally)
        except OSError as exc:
            raise BagError(f"--csv {folder}: cannot be written ({exc.strerror or exc})") from None
        per_follower: dict[str, int] = {}
        if derived:
            try:
                run = load_run(bag)
                per_follower = _write_derived(reader, run, folder / "derived")
            except BagError as exc:  # no scenario or truth; or a damaged bag the series cannot be read from
                return per_topic, {}, str(exc), tally
    return per_topic, per_follower, "", tally

