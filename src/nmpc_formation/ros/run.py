"""``run_node()``: the one Jazzy ``main()`` of every node (ros2/demos' talker form), with the project's two additions:
a FormationError (bad parameter, unreadable scenario) is one line and exit 2, and rclpy's RuntimeError from a
subscription taken while SIGINT shuts the context down is not a traceback."""

from __future__ import annotations

import signal
import sys
from collections.abc import Callable
from typing import Any, Protocol, TypeVar

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

from ..core.errors import FormationError
from .common import fatal

__all__ = ["run_node", "spin_events", "spin_by_parameter"]

SPIN_PERIOD_S = 0.1
"""The EventsExecutor's spin_once timeout [s]: only a bound on how late a shutdown is seen."""

_spinning = False
"""Set while ``run_node`` spins: SIGINT then only shuts rclpy down (``_on_sigint``)."""


def _on_sigint(signum: int, frame: Any) -> None:
    """Python's SIGINT handler under rclpy's (which shuts every context down and then calls this one).

    Python runs it at the next bytecode of the main thread. While the node spins, that is mostly the first line
    of whichever callback the executor runs next, where the KeyboardInterrupt of Python's default handler became
    "[FATAL] Exception in 'timers' callback" in the node's log at the end of a run (a race seen under load in
    test_ros_jsbsim, 3 of 20 runs). Spinning, the shutdown rclpy has started ends the spin loop; before and after,
    Ctrl-C interrupts as usual."""
    if not _spinning:
        raise KeyboardInterrupt



class _Node(Protocol):
    def destroy_node(self) -> Any: ...


N = TypeVar("N", bound=_Node)


def _spin(node: Any) -> int:
    rclpy.spin(node)
    return 0


def spin_by_parameter(node: Any, more: tuple[Any, ...] = ()) -> int:
    """``run_node``'s spin for a node whose ``p.executor`` parameter says which executor: 'events' or 'single'
    (``more``: further nodes of the process on the same executor)."""
    if node.p.executor == "events":
        spin_events(node, more=more)
        return 0
    ex = SingleThreadedExecutor()
    for n in (node, *more):
        ex.add_node(n)
    ex.spin()
    return 0


def spin_events(node: Any, until: Any = None, more: tuple[Any, ...] = ()) -> None:
    """Spin ``node`` on rclpy's EventsExecutor (rclpy.experimental) until shutdown or until the future ``until`` is
    done: a callback costs about 50 us of CPU there against 200-300 us on the SingleThreadedExecutor.

    Two defects of the one in rclpy 7.1.6 (Jazzy) decide how (docs/ros.md, "Executors"): its ``spin()`` and a
    ``spin_once()`` without a timeout never run a timer, so it is spun with a timeout; and a subscription whose
    callback takes the MessageInfo raises SystemError on its first message, so a node whose readers need it (the
    /clock and truth readers check the writer's sequence numbers) reads those by hand (``ros.polled_reader``).
    ``more``: further nodes of the process spun by the same executor (``ros.follower_group``)."""
    from rclpy.experimental import EventsExecutor

    ex = EventsExecutor()
    nodes = (node, *more)
    for n in nodes:
        ex.add_node(n)
    try:
        while rclpy.ok() and not (until is not None and until.done()):
            ex.spin_once(timeout_sec=SPIN_PERIOD_S)
    finally:
        for n in nodes:
            ex.remove_node(n)


def run_node(prog: str, make: Callable[[], N], args: list[str] | None = None, *,
             spin: Callable[[N], int] = _spin, at_exit: Callable[[N], None] | None = None) -> None:
    """Init rclpy with ``args``, build the node with ``make``, ``spin`` it, then ``at_exit`` (e.g. the node's final
    report, also after Ctrl-C), destroy the node and shut rclpy down.

    ``spin`` returns the exit status (a non-zero one ends the process with it: the simulator's verdict). A
    FormationError from ``make`` or ``spin`` prints ``prog: <error>`` and exits 2; Ctrl-C and an external shutdown
    end quietly; a RuntimeError is re-raised unless rclpy is already shutting down.
    """
    global _spinning  # noqa: PLW0603 - one flag of the process's one node main
    signal.signal(signal.SIGINT, _on_sigint)  # before rclpy.init: rclpy's handler calls it after its own
    rclpy.init(args=args)
    node: N | None = None
    code = 0
    try:
        node = make()
        _spinning = True
        try:
            code = spin(node)
        finally:
            _spinning = False
    except FormationError as exc:
        fatal(prog, exc)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError:  # rclpy's take on a subscription while SIGINT shuts the context down
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            if at_exit is not None:
                at_exit(node)
            node.destroy_node()
        rclpy.try_shutdown()
    if code:
        sys.exit(code)
