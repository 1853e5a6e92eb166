"""The followers' /diagnostics statuses in a bag, by follower and step (what the export and the figures read)."""

from __future__ import annotations

from ..core.scenario import Scenario
from ..interfaces import topics
from .reader import BagReader

__all__ = ["follower_statuses"]


def follower_statuses(reader: BagReader, scenario: Scenario) -> dict[str, dict[int, dict[str, str]]]:
    """Follower -> step k -> the key/values of its /diagnostics status at that step (status '/<F>/follower', key
    'step'); statuses without a readable step are skipped. Empty per follower when the bag has no /diagnostics."""
    names = {f"/{f.name}/follower": f.name for f in scenario.followers}
    out: dict[str, dict[int, dict[str, str]]] = {n: {} for n in names.values()}
    if topics.DIAGNOSTICS not in reader.info.topics:
        return out
    for conn, _, raw in reader.messages([topics.DIAGNOSTICS]):
        for st in reader.decode(raw, conn.msgtype).status:
            f = names.get(st.name)
            if f is None:
                continue
            vals = {kv.key: kv.value for kv in st.values}
            try:
                k = int(vals.get("step", ""))
            except ValueError:
                continue
            if k >= 0:
                out[f][k] = vals
    return out
