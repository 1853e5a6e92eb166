"""Record, replay and analyse rosbag2 bags of formation runs (rosbags; rclpy only in the recorder and player
nodes). Messages are read and written by ``interfaces.codec``; nothing here imports ``ros`` or ``launch``
(re-flying a follower from a bag, which starts a process, is ``launch.replay_follower``)."""

from __future__ import annotations

from .errors import BagContentError, BagError
from .reader import BagInfo, BagReader, open_bag
from .series import BagRun, load_run, series_to_bag

__all__ = ["BagError", "BagContentError", "BagInfo", "BagReader", "open_bag", "BagRun", "load_run",
           "series_to_bag"]
