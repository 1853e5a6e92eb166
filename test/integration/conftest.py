"""Fixtures of the tests that start real ROS 2 processes: a ROS_DOMAIN_ID reserved for the test (or the module),
so that parallel runs on one machine never share a domain (``launch.reserve_domain``: a bound localhost port)."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from nmpc_formation.launch import reserve_domain
from support.faults.system import Domain


@pytest.fixture()
def domain() -> Iterator[Domain]:
    """A reserved domain for one test, put into os.environ (for rclpy in the test process) until the test ends."""
    d = Domain()
    d.apply()
    yield d
    d.close()


@pytest.fixture(scope="module")
def module_domain() -> Iterator[Domain]:
    """As ``domain``, shared by the tests of one module."""
    d = Domain()
    d.apply()
    yield d
    d.close()


@pytest.fixture()
def domain_id() -> Iterator[int]:
    """A reserved ROS_DOMAIN_ID only (os.environ untouched: the test passes it to the processes it starts)."""
    dom, lock = reserve_domain()
    yield dom
    lock.close()
