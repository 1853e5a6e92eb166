"""Record, replay and analyse rosbag2 bags of formation runs (rosbags; rclpy only in rosqos and replay_follower)."""

from __future__ import annotations

from .errors import BagContentError, BagError
from .reader import BagInfo, BagReader, open_bag
from .series import BagRun, load_run, series_to_bag

__all__ = ["BagError", "BagContentError", "BagInfo", "BagReader", "open_bag", "BagRun", "load_run",
           "series_to_bag"]
