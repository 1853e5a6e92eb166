"""Record, replay and analyse rosbag2 bags of formation runs (rosbags; rclpy only in the recorder and player
nodes and replay_follower). Messages are read and written by ``interfaces.codec``; nothing here imports ``ros``."""

from __future__ import annotations

from .errors import BagContentError, BagError
from .reader import BagInfo, BagReader, open_bag
from .series import BagRun, load_run, series_to_bag

__all__ = ["BagError", "BagContentError", "BagInfo", "BagReader", "open_bag", "BagRun", "load_run",
           "series_to_bag"]
