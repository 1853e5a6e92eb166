"""ROS 2 Jazzy (rclpy) nodes: thin adapters between messages and the pure core."""
