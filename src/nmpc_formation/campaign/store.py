"""The results of a campaign: a directory of Parquet part files, one row per run, keyed by run_key.

Parts are written whole to a temporary name and renamed (atomic on POSIX), so an interrupted campaign
leaves only complete parts; reading keeps one row per key, so a run retried after a lost worker, or
flown again by a rerun, is never counted twice.
"""

from __future__ import annotations

import os
import uuid
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

__all__ = ["SCHEMA", "ResultStore"]

_F, _I, _S = pa.float64(), pa.int64(), pa.string()
SCHEMA = pa.schema([
    ("run_key", _S), ("campaign", _S), ("scenario", _S), ("variant", _S), ("mode", _S), ("seed", _I), ("noise", _S),
    ("range_noise_m", _F), ("los_noise_deg", _F), ("dropout_probability", _F), ("rates", _S),
    ("comm_failure_at_s", _F), ("collision_radius_m_axis", _F), ("followers_axis", _I),
    ("position_sigma_m", _F), ("heading_sigma_deg", _F), ("duration_s", _F),
    ("status", _S), ("error", _S), ("collision_radius_m", _F), ("u_max_mps2", _F),
    ("terminal_keys", pa.list_(_S)), ("terminal_range_m", pa.list_(_F)), ("terminal_slot_m", pa.list_(_F)),
    ("min_separation_m", _F), ("max_abs_u_mps2", _F), ("iterations_mean", _F), ("iterations_max", _I),
    ("at_cap", _I), ("solves", _I), ("solve_ms_p50", _F), ("solve_ms_p99", _F), ("mode_switches", _I),
    ("wall_s", _F),
    ("safety_interventions", _I), ("safety_infeasible", _I), ("follower_min_separation_m", _F),
    ("safety_raised", _I),
    ("leader_safety_interventions", _I), ("leader_safety_infeasible", _I), ("leader_min_separation_m", _F),
])
"""One column per field of a row (campaign.flight.fly); metrics are null in a failed row (and a column added after a
part was written is null in its rows: ``safety_raised``, the ``leader_*`` columns)."""


class ResultStore:
    """Rows of one campaign in ``folder`` (created on first write)."""

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder)

    def parts(self) -> list[Path]:
        return sorted(self.folder.glob("part-*.parquet")) if self.folder.is_dir() else []

    def rows(self) -> list[dict[str, Any]]:
        """Every stored run once: its first 'ok' row, else its first row (a part that cannot be read is an
        error naming it)."""
        best: dict[str, dict[str, Any]] = {}
        for part in self.parts():
            try:
                table = pq.read_table(part, schema=SCHEMA)
            except (OSError, pa.ArrowException) as exc:
                msg = f"campaign results {part}: not a readable Parquet part ({exc}); move it away and rerun"
                raise OSError(msg) from None
            for row in table.to_pylist():
                have = best.get(row["run_key"])
                if have is None or (have["status"] != "ok" and row["status"] == "ok"):
                    best[row["run_key"]] = row
        return list(best.values())

    def keys(self, status: str | None = "ok") -> set[str]:
        """run_keys stored (with that status; None: any)."""
        return {r["run_key"] for r in self.rows() if status is None or r["status"] == status}

    def write(self, rows: list[dict[str, Any]]) -> Path | None:
        """Append ``rows`` as one new part, atomically; returns its path (None for no rows)."""
        if not rows:
            return None
        self.folder.mkdir(parents=True, exist_ok=True)
        table = pa.Table.from_pylist([{f: r.get(f) for f in SCHEMA.names} for r in rows], schema=SCHEMA)
        name = f"part-{len(self.parts()):06d}-{uuid.uuid4().hex[:8]}.parquet"
        tmp = self.folder / f".{name}.tmp"
        pq.write_table(table, tmp)
        os.replace(tmp, self.folder / name)
        return self.folder / name

    def table(self) -> pa.Table:
        """All rows as one table (one per run_key)."""
        return pa.Table.from_pylist(self.rows(), schema=SCHEMA)
