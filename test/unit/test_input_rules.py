"""The rule for a new input surface (docs/security.md, "Adding an input"), checked on the source: every subscription
of a node that flies takes its messages raw, so that the node sizes, decodes, refuses and counts them itself
(rclpy drops a message it cannot decode without a count, and writes a multi-line rcutils error per message: 34 KB of
log in 10 s, issue 25). A subscription that is not raw is listed here with the reason it may be."""

from __future__ import annotations

import ast
from pathlib import Path

from support.paths import ROOT

PACKAGE = ROOT / "src" / "nmpc_formation"
NOT_RAW = {
    "ros/ground_station_node.py": "formation-slots, an operator's command-line tool that reads one relay and exits",
}
"""Files under ros/ whose subscriptions rclpy may decode, and why (launch/ is the operator's own launcher)."""


def _subscriptions(path: Path) -> list[tuple[int, bool]]:
    """(line, takes raw) of every ``create_subscription`` call in ``path``; ``raw=<a name>`` counts as raw: the
    helper that passes it on (polled_reader, viz) is itself checked where it is called."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Call) and getattr(node.func, "attr", None) == "create_subscription":
            raw = [k.value for k in node.keywords if k.arg == "raw"]
            out.append((node.lineno, bool(raw) and not (isinstance(raw[0], ast.Constant) and raw[0].value is False)))
    return out


def test_every_flying_nodes_subscription_takes_its_messages_raw() -> None:
    found = {str(p.relative_to(PACKAGE)): _subscriptions(p) for p in sorted((PACKAGE / "ros").glob("*.py"))}
    decoded = [f"{name}:{line}" for name, subs in found.items() if name not in NOT_RAW
               for line, raw in subs if not raw]
    assert decoded == [], f"subscriptions decoded by rclpy (take them raw, or list them in NOT_RAW with why): {decoded}"
    assert sum(len(s) for s in found.values()) >= 15  # the scan sees the nodes' subscriptions at all
    assert all(found.get(name) for name in NOT_RAW), "a NOT_RAW entry has no subscription left: remove it"


def test_the_rule_catches_a_decoded_subscription(tmp_path: Path) -> None:
    src = tmp_path / "node.py"
    src.write_text("class N:\n    def f(self):\n        self.create_subscription(T, 'a', cb, 10)\n"
                   "        self.create_subscription(T, 'b', cb, 10, raw=True)\n"
                   "        self.create_subscription(T, 'c', cb, 10, raw=False)\n", encoding="utf-8")
    assert _subscriptions(src) == [(3, False), (4, True), (5, False)]
