"""ros.node_log: the same log line as rclpy's logger (severity, time, logger name, message), filtered by the logger's
level, throttled per call site as rclpy's ``throttle_duration_sec``."""

from __future__ import annotations

import pytest

from support.faults.system import Domain

pytestmark = pytest.mark.ros


def test_lines_as_rclpy_writes_them_filtered_and_throttled_per_call_site(domain: Domain,
                                                                       capfd: pytest.CaptureFixture[str]) -> None:
    import rclpy

    from nmpc_formation.ros.node_log import NodeLog

    ctx = rclpy.Context()
    rclpy.init(args=[], context=ctx)
    node = rclpy.create_node("log_probe", namespace="/F7", context=ctx)
    try:
        log = NodeLog(node)
        capfd.readouterr()
        node.get_logger().info("through rclpy")
        assert log.info("t = 0.0 s: intent on")
        assert log.warning("a warning")
        assert not log.debug("not at the default level")  # the logger's level is INFO
        sent = [log.error("throttled", throttle_duration_sec=60.0) for _ in range(3)]  # one call site
        also = log.error("another site", throttle_duration_sec=60.0)
        err = capfd.readouterr().err.splitlines()
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    rclpy_line = next(line for line in err if line.endswith("through rclpy"))
    assert rclpy_line.startswith("[INFO] [") and "] [F7.log_probe]: " in rclpy_line
    lines = [line for line in err if line is not rclpy_line]
    assert [line.split("]: ", 1)[1] for line in lines] == ["t = 0.0 s: intent on", "a warning", "throttled",
                                                             "another site"]
    assert [line.split("]", 1)[0] for line in lines] == ["[INFO", "[WARN", "[ERROR", "[ERROR"]
    assert all("] [F7.log_probe]: " in line for line in lines)
    assert sent == [True, False, False] and also
