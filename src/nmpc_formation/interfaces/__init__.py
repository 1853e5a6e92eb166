"""The system's interfaces between the core and the ROS / bag adapters: topic names, QoS, message codecs.

Layering: ``core`` <- ``interfaces`` <- ``ros`` (nodes) and ``bag`` (rosbags tools and the bag nodes).
This package imports only ``core`` from the project, and no ROS library at import time: it works with
the rosbags wheel alone, and the rclpy message packages are imported only when an rclpy message is built.

How one codec serves two libraries. rclpy message objects and rosbags typestore objects have the same
field names and nesting, so a codec reads either by plain attribute access (duck typing; decoders take
any object with the fields). To build a message a codec asks a ``MessageFactory`` (``codec.py``) for a
default-valued instance of a type name such as ``"nav_msgs/msg/Odometry"`` and sets the fields it
means; float sequences are always numpy float64 arrays (rosbags needs them, rclpy accepts them). The
factories are the only per-library code: ``rclpy_adapter.RCLPY`` (the rclpy classes, found by name) and
``rosbags_adapter.TypestoreFactory`` (a typestore's dataclasses, default-filled from their field
definitions). The same applies to QoS: ``qos`` holds profiles as plain data (``QosSpec``), and each
adapter converts them to its library's profile type. The result is one format, spelled once: an
encoder fed either factory gives byte-identical CDR (test/unit/test_interfaces_codec.py).
"""

from __future__ import annotations
