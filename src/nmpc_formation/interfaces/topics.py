"""Topic, service and frame names of the system: the one place they are spelled (see README, Interfaces)."""

from __future__ import annotations

WORLD_FRAME = "world"
"""Inertial I-frame of the paper (x east, y north, angles counter-clockwise from x)."""

CLOCK = "/clock"  # rosgraph_msgs/Clock, simulator -> all (simulated time)
SCENARIO = "/scenario"  # std_msgs/String (YAML text of the scenario), simulator, transient local
DIAGNOSTICS = "/diagnostics"  # diagnostic_msgs/DiagnosticArray, every node


def body_frame(vehicle: str) -> str:
    """Body frame of a vehicle: x along its velocity, y to its left (tangential / normal axes)."""
    return f"{vehicle}/base_link"


def truth(vehicle: str) -> str:
    """nav_msgs/Odometry, simulator -> sensor emulator, recorder: the true state (never a follower)."""
    return f"/{vehicle}/truth/odom"


def cmd_accel(vehicle: str) -> str:
    """geometry_msgs/AccelStamped, vehicle guidance -> simulator: linear.x = a_T, linear.y = a_N [m/s^2]."""
    return f"/{vehicle}/cmd_accel"


def intent(vehicle: str) -> str:
    """trajectory_msgs/MultiDOFJointTrajectory: planned [a_T, a_N] over the horizon (radio link)."""
    return f"/{vehicle}/intent"


def nav(follower: str) -> str:
    """nav_msgs/Odometry, sensor emulator -> follower: own speed (twist.linear.x) and heading (yaw) only."""
    return f"/{follower}/sensors/nav"


def polar(follower: str) -> str:
    """sensor_msgs/JointState, sensor emulator -> follower: per other vehicle '<name>/range' [m] and
    '<name>/los' [rad] as position, their rates as velocity (NaN when not measured)."""
    return f"/{follower}/sensors/polar"


LEADER_INTENT_SWITCH = "/leader/set_intent_enabled"  # std_srvs/SetBool, on the leader

# --- the live view (ros/viz_node.py; docs/live_view.md) ------------------------------------------------
VIZ_MARKERS = "/viz/markers"  # visualization_msgs/MarkerArray: vehicles, slots, R_c circles, plans, radio links
TF = "/tf"  # tf2_msgs/TFMessage: world -> <v>/base_link (published when tf2_msgs is installed)


def viz_path(vehicle: str) -> str:
    """nav_msgs/Path, viz -> RViz / Foxglove: the vehicle's true trail in the world frame."""
    return f"/viz/{vehicle}/path"


def viz_output_error(follower: str) -> str:
    """geometry_msgs/Vector3Stamped, viz: x = rho_d - rho [m], y = theta_d - theta [deg], z = slot error [m]."""
    return f"/viz/{follower}/output_error"


def viz_leader_estimate(follower: str) -> str:
    """geometry_msgs/AccelStamped, viz: the follower's estimate of the leader's a_T, a_N [m/s^2] (from /diagnostics)."""
    return f"/viz/{follower}/leader_accel_estimate"
