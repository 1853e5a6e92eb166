"""NMPC formation flight of UAVs from passive sensing (Shin, Tahk, Kim): core library and ROS 2 nodes."""

__version__ = "0.1.0"
