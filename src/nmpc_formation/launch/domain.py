"""ROS_DOMAIN_ID of a run: reserved on this machine by binding a localhost port, read from the environment, and
the environment every node of the run gets."""

from __future__ import annotations

import os
import socket

__all__ = ["MAX_DOMAIN_ID", "reserve_domain", "env_domain", "ros_env"]

MAX_DOMAIN_ID = 232
"""The largest ROS_DOMAIN_ID (DDS port arithmetic; ids 0..101 and 215..232 are safe on Linux)."""
_DOMAIN_PORT_BASE = 27000
"""Domain reservation: a TCP port 27000 + id bound on localhost while a run uses that ROS_DOMAIN_ID
(the same ports the bag tests bind, so the two never share a domain)."""


def reserve_domain(preferred: int | None = None) -> tuple[int, socket.socket]:
    """A ROS_DOMAIN_ID in 1..100 no other run on this machine holds, and the socket that holds it.

    Like ros-jazzy-domain-coordinator: the id is taken by binding a localhost port; keep the socket
    open as long as the id is in use. Starts from ``preferred`` (default: from the pid).
    """
    start = (os.getpid() % 100) if preferred is None else (preferred - 1) % 100
    for i in range(100):
        dom = (start + i) % 100 + 1
        s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        try:
            s.bind(("127.0.0.1", _DOMAIN_PORT_BASE + dom))
        except OSError:
            s.close()
            continue
        return dom, s
    msg = "no free ROS_DOMAIN_ID in 1..100 (all reserved by other runs)"
    raise RuntimeError(msg)


def env_domain() -> int | None:
    """ROS_DOMAIN_ID from the environment (None: unset or empty); ValueError with one line if invalid."""
    raw = os.environ.get("ROS_DOMAIN_ID", "")
    if not raw.strip():
        return None
    try:
        dom = int(raw)
    except ValueError:
        dom = -1
    if not 0 <= dom <= MAX_DOMAIN_ID:
        msg = (f"environment ROS_DOMAIN_ID = {raw!r}: must be an integer in 0..{MAX_DOMAIN_ID} "
               "(or unset: the launcher reserves a free one)")
        raise ValueError(msg)
    return dom


def ros_env(domain: int) -> dict[str, str]:
    """Environment of every node: the domain, localhost-only discovery, unbuffered output."""
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(domain)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    env["PYTHONUNBUFFERED"] = "1"
    env.setdefault("RCUTILS_LOGGING_BUFFERED_STREAM", "0")
    return env
