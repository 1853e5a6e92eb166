"""Fly a campaign's unfinished runs on Dask distributed: a LocalCluster by default, any cluster by address.

Each task flies one run in-process on a worker whose numba kernels were compiled (and cached) once, when
the worker joined. Rows come back to the client, which appends them to the result store in batches, so
a worker killed mid-task only means the scheduler re-runs that task elsewhere, and Ctrl-C leaves every
finished row on disk for the next run to skip.
"""

from __future__ import annotations

import logging
import os
import signal
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from distributed import Client, LocalCluster, WorkerPlugin, as_completed

from .flight import fly, row_axes
from .spec import Campaign, Run
from .store import ResultStore

__all__ = ["Outcome", "run_campaign", "WarmKernels", "pending"]


class WarmKernels(WorkerPlugin):
    """Compile every numba kernel when a worker starts (from the on-disk cache when there is one)."""

    name = "nmpc-formation-warm-kernels"

    def setup(self, worker: Any) -> None:
        from ..core.warmup import warm_up

        warm_up()


@dataclass
class Outcome:
    total: int
    """Runs of the campaign (distinct keys)."""
    skipped: int
    """Already in the store before this call."""
    flown: int = 0
    failed: int = 0
    interrupted: bool = False


def pending(campaign: Campaign, store: ResultStore, retry_failed: bool = False) -> tuple[list[Run], int, int]:
    """(runs still to fly, distinct runs, runs already stored): a random sample may draw a run twice."""
    unique = list({r.key: r for r in campaign.runs}.values())
    done = store.keys(status="ok" if retry_failed else None)
    return [r for r in unique if r.key not in done], len(unique), len(done & {r.key for r in unique})


def run_campaign(campaign: Campaign, store: ResultStore, scheduler: str | None = None, workers: int | None = None,
                 retry_failed: bool = False, progress: Callable[[Outcome, float], None] | None = None,
                 batch: int = 25, flush_s: float = 5.0) -> Outcome:
    """Fly every run not yet in ``store``; returns the counts. KeyboardInterrupt stops it cleanly (rows
    finished so far are written, ``interrupted`` set)."""
    todo, total, skipped = pending(campaign, store, retry_failed)
    out = Outcome(total=total, skipped=skipped)
    if not todo:
        return out
    cluster: LocalCluster | None = None
    client: Client | None = None
    buffer: list[dict[str, Any]] = []
    t0 = last = time.monotonic()
    try:  # a Ctrl-C while the cluster starts closes what had started
        if scheduler is None:
            n = workers or len(os.sched_getaffinity(0))
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                                   silence_logs=logging.ERROR)
        client = Client(cluster if cluster is not None else scheduler, timeout="20s")
        client.register_plugin(WarmKernels())
        by_key = {f"fly-{r.key}": r for r in todo}
        futures = client.map(fly, todo, key=list(by_key), retries=3, pure=False)
        for fut in as_completed(futures):
            try:
                row = fut.result()
            except Exception as exc:  # noqa: BLE001 - a task that lost its worker too often (KilledWorker)
                row = {**row_axes(by_key[fut.key]), "status": "failed", "error": f"{type(exc).__name__}: {exc}"[:500]}
            out.flown += 1
            out.failed += row["status"] != "ok"
            buffer.append(row)
            now = time.monotonic()
            if len(buffer) >= batch or now - last >= flush_s:
                stop = _save(store, buffer)
                buffer, last = [], now
                if stop:
                    raise KeyboardInterrupt
            if progress is not None:
                progress(out, now - t0)
    except KeyboardInterrupt:
        out.interrupted = True
    finally:
        out.interrupted |= _save(store, buffer)
        out.interrupted |= _close(client, cluster)
    return out


class _CtrlCDeferred:
    """Within it, SIGINT (in the main thread) sets ``seen`` instead of raising KeyboardInterrupt, so what runs
    inside finishes; elsewhere a no-op."""

    def __init__(self) -> None:
        self.seen = False
        self._main = threading.current_thread() is threading.main_thread()
        self._old: Any = None

    def _note(self, _sig: int, _frame: object) -> None:
        self.seen = True

    def __enter__(self) -> _CtrlCDeferred:
        if self._main:
            self._old = signal.signal(signal.SIGINT, self._note)
        return self

    def __exit__(self, *_exc: object) -> None:
        if self._main:
            signal.signal(signal.SIGINT, self._old)


def _save(store: ResultStore, rows: list[dict[str, Any]]) -> bool:
    """Append ``rows`` to ``store`` whatever Ctrl-C comes meanwhile; True when one came. Seen in CI: a SIGINT after
    the last flight, inside the final write's pq.write_table, lost that batch and ended the CLI with a traceback."""
    with _CtrlCDeferred() as ctrl_c:
        store.write(rows)
    return ctrl_c.seen


def _close(client: Client | None, cluster: LocalCluster | None) -> bool:
    """Close the client, then the cluster (its worker processes); True when a Ctrl-C came meanwhile. A Ctrl-C
    during the close is noted, not raised (in the main thread): interrupting distributed's close left its worker
    processes behind, or printed a traceback from inside distributed (``sync``'s cancel callback, a NameError: seen
    in CI and here); the rows are saved already."""
    interrupted = False
    with _CtrlCDeferred() as ctrl_c:
        for part in (client, cluster):
            for _ in range(2):  # a KeyboardInterrupt all the same (not the main thread): the close tried once more
                if part is None:
                    break
                try:
                    part.close(timeout=10)
                    break
                except KeyboardInterrupt:
                    interrupted = True
                except Exception as exc:  # noqa: BLE001 - closing must not hide the rows already saved
                    print(f"campaign: closing the cluster: {exc}", file=sys.stderr)
                    break
    return interrupted or ctrl_c.seen
