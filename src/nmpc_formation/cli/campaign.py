"""formation-campaign CAMPAIGN.yaml --out DIR: fly a Monte Carlo campaign on Dask, resumable.

Rows go to DIR/runs/ (Parquet, one row per flight), the per-cell summary to DIR/summary.md (and stdout),
plots to DIR/*.png. A rerun skips the flights already in DIR/runs; Ctrl-C keeps every finished row.
Without --scheduler a LocalCluster with one worker per core is started; --scheduler tcp://HOST:8786 uses
a running cluster (every worker needs this package installed).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..campaign import (
    Campaign,
    CampaignError,
    Outcome,
    ResultStore,
    load_campaign,
    markdown,
    plot,
    run_campaign,
    summarise,
)
from ..campaign.execute import pending
from ..campaign.radio_figure import radio_markdown, radio_settings
from ..core.errors import FormationError


class _Progress:
    """'campaign NAME: done/total flights, F failed, ETA' on stderr (a bar on a terminal, lines otherwise)."""

    def __init__(self, name: str, todo: int) -> None:
        self.name, self.todo, self.tty, self.next_line = name, todo, sys.stderr.isatty(), 0.0

    def __call__(self, out: Outcome, elapsed: float) -> None:
        frac = out.flown / max(self.todo, 1)
        eta = elapsed / frac - elapsed if frac > 0 else 0.0
        text = (f"campaign {self.name}: {out.skipped + out.flown}/{out.total} flights, {out.failed} failed, "
                f"ETA {eta / 60:.1f} min")
        if self.tty:
            bar = "#" * int(30 * frac)
            print(f"\r[{bar:<30}] {text}", end="", file=sys.stderr, flush=True)
        elif frac >= self.next_line or out.flown == self.todo:
            print(text, file=sys.stderr, flush=True)
            self.next_line = frac + 0.1


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="formation-campaign", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("campaign", type=Path, help="campaign file (config/campaigns/README.md)")
    ap.add_argument("--out", type=Path, required=True, help="result folder (created; reruns resume from it)")
    ap.add_argument("--scheduler", default=None, help="address of a running Dask scheduler (default: LocalCluster)")
    ap.add_argument("--workers", type=int, default=None, help="LocalCluster workers (default: one per core)")
    ap.add_argument("--retry-failed", action="store_true", help="fly again the runs stored as failed")
    ap.add_argument("--no-plots", action="store_true", help="skip the PNG plots (and re-flying the worst run)")
    args = ap.parse_args(argv)
    if args.workers is not None and not 1 <= args.workers <= 256:
        print(f"formation-campaign: --workers {args.workers}: must be in [1, 256]", file=sys.stderr)
        return 2
    try:
        campaign = load_campaign(args.campaign)
        args.out.mkdir(parents=True, exist_ok=True)
        store = ResultStore(args.out / "runs")
        todo = len(pending(campaign, store, args.retry_failed)[0])  # a broken part is reported before any flight
    except (CampaignError, FormationError, OSError) as exc:
        print(f"formation-campaign: {exc}", file=sys.stderr)
        return 2
    print(f"campaign {campaign.name}: {len(campaign.runs)} runs, {todo} to fly, results in {store.folder}",
          file=sys.stderr)
    try:
        out = run_campaign(campaign, store, scheduler=args.scheduler, workers=args.workers,
                           retry_failed=args.retry_failed, progress=_Progress(campaign.name, todo))
    except (OSError, TimeoutError) as exc:  # (a local cluster too: its workers stopped or killed under it)
        where = f"the Dask scheduler {args.scheduler!r}" if args.scheduler else "the local Dask cluster"
        print(f"\nformation-campaign: {where} could not be reached or was lost: {exc}; every flight finished before "
              f"is in {store.folder}: run the same command again to fly the rest", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # a Ctrl-C between the guarded parts (a write, the close): the rows written are kept
        print(f"campaign {campaign.name}: interrupted; every flight saved is in {store.folder}: run the same command "
              "again to resume", file=sys.stderr)
        return 130
    try:
        return _report(args, campaign, store, out)
    except KeyboardInterrupt:  # during the summary or the plots: every flight is saved already
        print(f"campaign {campaign.name}: interrupted after the flights were saved in {store.folder}; run the same "
              "command again for the summary", file=sys.stderr)
        return 130


def _report(args: argparse.Namespace, campaign: Campaign, store: ResultStore, out: Outcome) -> int:
    """The summary table and plots of a finished (or interrupted) campaign; the exit status."""
    if sys.stderr.isatty():
        print(file=sys.stderr)
    keys = {r.key for r in campaign.runs}
    rows = [r for r in store.rows() if r["run_key"] in keys]
    if out.interrupted:
        print(f"campaign {campaign.name}: interrupted, {len(rows)} of {out.total} flights saved in {store.folder}; "
              "run the same command again to resume", file=sys.stderr)
        return 130
    summary = summarise(rows)
    table = markdown(summary)
    radio = radio_settings(campaign)
    if radio:  # a sweep of the radio: its table by mode too
        table += "\n\n" + radio_markdown(summary, radio)
    (args.out / "summary.md").write_text(f"# Campaign {campaign.name}\n\n{table}\n", encoding="utf-8")
    print(table)
    failed = [r for r in rows if r["status"] != "ok"]
    for r in failed[:5]:
        print(f"campaign {campaign.name}: run {r['run_key']} (seed {r['seed']}, {r['mode']}) failed: {r['error']}",
              file=sys.stderr)
    if not args.no_plots:
        ok = [r for r in rows if r["status"] == "ok"]
        worst = min(ok, key=lambda r: r["min_separation_m"])["run_key"] if ok else None
        run = next((r for r in campaign.runs if r.key == worst), None)
        variants = list(dict.fromkeys(r.config["variant"]["name"] for r in campaign.runs if "variant" in r.config))
        for p in plot(rows, args.out, run, variants, radio):
            print(f"campaign {campaign.name}: wrote {p}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
