"""SIGINT at the end of a run stops a node quietly even when it lands inside a callback (ros/run.py ``_on_sigint``):
Python raises a signal at the next bytecode of the main thread, which in a busy node is a timer's callback, and
the EventsExecutor logged the KeyboardInterrupt there as "[FATAL] Exception in 'timers' callback"."""

from __future__ import annotations

import signal
import subprocess
import sys
import time

import pytest

from support.faults.system import Domain

pytestmark = pytest.mark.ros

NODE = """
import time
from rclpy.node import Node
from nmpc_formation.ros.run import run_node, spin_events

class Busy(Node):
    def __init__(self):
        super().__init__("busy")
        self.create_timer(0.002, self.work)
        self.ticks = 0

    def work(self):  # Python bytecode most of the time: where a pending SIGINT is raised
        t = time.perf_counter()
        while time.perf_counter() - t < 0.0015:
            self.ticks += 1

print("spinning", flush=True)
run_node("busy", Busy, [], spin=lambda n: (spin_events(n), 0)[1])
print("stopped", flush=True)
"""


def test_sigint_inside_a_busy_timer_callback_stops_the_node_quietly(domain: Domain) -> None:
    for _ in range(3):
        p = subprocess.Popen([sys.executable, "-c", NODE], env=domain.env, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
        assert p.stdout is not None
        assert p.stdout.readline().strip() == "spinning"
        time.sleep(1.0)
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=20)
        assert p.returncode == 0, err
        assert "stopped" in out
        assert "FATAL" not in err and "Traceback" not in err and "KeyboardInterrupt" not in err, err
