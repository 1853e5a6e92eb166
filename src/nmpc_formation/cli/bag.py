"""``formation-bag``: the bag tools a ROS user reaches for, without the ros2 CLI (rosbags and mcap only).

    formation-bag info BAG                 what ros2 bag info prints, plus the span of simulated time
    formation-bag reindex BAG              make a bag whose recorder was killed readable again
    formation-bag export BAG --csv DIR     one CSV per topic, and the derived series per follower

BAG is a bag folder or one bare .mcap / .db3 file. Exit 0 done; 1 the bag is damaged (info and export
read every message and check it: counts against what metadata.yaml or the summary declares, each decodes
as its type, stamps that are times; what does not hold is counted in one line ``damaged: ...`` and left
out; reindex left a file untouched because a rewrite would hold fewer readable messages); 2 a bad bag or
argument (one line naming it, no traceback).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from ..bag.check import Tally
from ..bag.errors import BagError
from ..bag.export import export_csv
from ..bag.info import check_bag, format_info
from ..bag.reader import BagReader
from ..bag.reindex import reindex

__all__ = ["main"]

EXIT_OK, EXIT_DAMAGED, EXIT_BAD = 0, 1, 2


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="formation-bag", description="Inspect, repair and export rosbag2 bags "
                                 "(MCAP or sqlite3) of formation runs.")
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")
    p = sub.add_parser("info", help="files, size, storage, duration, start/end, messages, topics with type, "
                       "count, serialization format and QoS")
    p.add_argument("bag", help="bag folder or a bare .mcap / .db3 file")
    p.add_argument("--no-sim-time", action="store_true", help="do not print the span of sim time")
    p = sub.add_parser("reindex", help="rewrite the summary and index of killed data files and metadata.yaml")
    p.add_argument("bag", help="bag folder (or a bare .mcap / .db3 file)")
    p = sub.add_parser("export", help="one CSV per topic (flattened fields) and per follower (derived series)")
    p.add_argument("bag", help="bag folder or a bare .mcap / .db3 file")
    p.add_argument("--csv", required=True, metavar="DIR", help="output folder: DIR/topics/*.csv, DIR/derived/*.csv")
    p.add_argument("--no-derived", action="store_true", help="only the topics, not the per-follower series")
    return ap


def _verdict(command: str, bag: str, tally: Tally) -> int:
    """Exit status of a tool that read ``bag`` through ``check.checked``; a damaged bag gets one line on stderr."""
    if not tally.damaged:
        return EXIT_OK
    print(f"formation-bag {command}: bag {bag}: {tally.summary()}", file=sys.stderr)
    return EXIT_DAMAGED


def _info(a: argparse.Namespace) -> int:
    with BagReader(a.bag) as r:
        tally, sim = check_bag(r)
        print(format_info(r.info, None if a.no_sim_time else sim, tally))
    return _verdict("info", a.bag, tally)


def _reindex(a: argparse.Namespace) -> int:
    reports, meta = reindex(a.bag)
    for rep in reports:
        what = f"repaired ({rep.note})" if rep.repaired else "complete, unchanged"
        print(f"reindex: {rep.name}: {rep.messages} messages, {what}")
    if meta is not None:
        print(f"reindex: wrote {meta}")
    return EXIT_OK


def _export(a: argparse.Namespace) -> int:
    per_topic, per_follower, why, tally = export_csv(a.bag, a.csv, derived=not a.no_derived)
    print(f"export: {sum(per_topic.values())} messages of {len(per_topic)} topics to {a.csv}/topics/")
    if per_follower:
        print(f"export: derived series of {', '.join(per_follower)} ({max(per_follower.values())} steps) to "
              f"{a.csv}/derived/")
    elif why:
        print(f"export: no derived series: {why}", file=sys.stderr)
    if tally.unknown and not tally.damaged:
        print(f"formation-bag export: bag {a.bag}: {sum(tally.unknown.values())} messages of a type without a "
              "definition not exported", file=sys.stderr)
        return EXIT_DAMAGED
    return _verdict("export", a.bag, tally)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point ``formation-bag``; the exit status of the module docstring."""
    a = _parser().parse_args(None if argv is None else list(argv))
    try:
        return {"info": _info, "reindex": _reindex, "export": _export}[a.command](a)
    except BagError as exc:
        print(f"formation-bag {a.command}: {exc}", file=sys.stderr)
        return EXIT_BAD
    except BrokenPipeError:  # `formation-bag info BAG | head`
        return EXIT_OK


if __name__ == "__main__":
    sys.exit(main())
