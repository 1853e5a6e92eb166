"""Topic, service and frame names of the system: the one place they are spelled (see docs/ros.md).

The functions give the resolved names of a team flown in the root namespace (the interface table). The nodes
create their topics by relative names (``relative``: a team's namespace, root by default, prefixes them), and a
follower its own topics by names relative to its namespace ``<team>/<name>`` (``CMD_ACCEL``, ``INTENT``, ``NAV``,
``POLAR``), so ``-r __ns:=/team2`` moves a whole team and ``-r __ns:=/team2/F1`` one follower into it, as in any
ROS 2 package. Only ``/diagnostics`` stays absolute (the aggregator convention; statuses carry the node's full
name). The pure rule that names a follower from its namespace is ``follower_identity``.
"""

from __future__ import annotations

WORLD_FRAME = "world"
"""Inertial I-frame of the paper (x east, y north, angles counter-clockwise from x)."""

CLOCK = "/clock"  # rosgraph_msgs/Clock, simulator -> all (simulated time)
SCENARIO = "/scenario"  # std_msgs/String (YAML text of the scenario), simulator, transient local
DIAGNOSTICS = "/diagnostics"  # diagnostic_msgs/DiagnosticArray, every node

CMD_ACCEL, INTENT, NAV, POLAR, TRUTH = "cmd_accel", "intent", "sensors/nav", "sensors/polar", "truth/odom"
PLAN = "plan"
"""A vehicle's topics relative to its own namespace (a follower node creates its own by these)."""


def body_frame(vehicle: str) -> str:
    """Body frame of a vehicle: x along its velocity, y to its left (tangential / normal axes)."""
    return f"{vehicle}/base_link"


def truth(vehicle: str) -> str:
    """nav_msgs/Odometry, simulator -> sensor emulator, recorder: the true state (never a follower)."""
    return f"/{vehicle}/{TRUTH}"


def cmd_accel(vehicle: str) -> str:
    """geometry_msgs/AccelStamped, vehicle guidance -> simulator: linear.x = a_T, linear.y = a_N [m/s^2]."""
    return f"/{vehicle}/{CMD_ACCEL}"


def intent(vehicle: str) -> str:
    """trajectory_msgs/MultiDOFJointTrajectory: planned [a_T, a_N] over the horizon (radio link)."""
    return f"/{vehicle}/{INTENT}"


def plan(follower: str) -> str:
    """trajectory_msgs/MultiDOFJointTrajectory, follower -> viz (only with ``publish_plan``): the intent's
    content every step, also without radio (never read by another follower; the live view draws it)."""
    return f"/{follower}/{PLAN}"


def nav(follower: str) -> str:
    """nav_msgs/Odometry, sensor emulator -> follower: own speed (twist.linear.x) and heading (yaw) only."""
    return f"/{follower}/{NAV}"


def polar(follower: str) -> str:
    """sensor_msgs/JointState, sensor emulator -> follower: per other vehicle '<name>/range' [m] and
    '<name>/los' [rad] as position, their rates as velocity (NaN when not measured)."""
    return f"/{follower}/{POLAR}"


FORMATION_SLOTS = "/formation/slots"
"""sensor_msgs/JointState, a ground station -> leader: slot requests (codec.slots_to_msg); created relative to the
team's namespace like every team topic."""


def slots(leader: str) -> str:
    """sensor_msgs/JointState, leader -> followers that listen to it: the slot requests it relayed (radio)."""
    return f"/{leader}/slots"


LEADER_INTENT_SWITCH = "/leader/set_intent_enabled"  # std_srvs/SetBool, on the leader


def relative(name: str) -> str:
    """A team topic as a node creates it, relative to the team's namespace: '/F1/cmd_accel' -> 'F1/cmd_accel'
    (resolves to the same name in the root namespace)."""
    return name.lstrip("/")


def in_team(team: str, name: str) -> str:
    """The resolved name of a team topic in namespace ``team`` ('' or '/': root): ('/team2', '/leader/intent') ->
    '/team2/leader/intent'."""
    return team.rstrip("/") + name


def own_topic(namespace: str, name: str, suffix: str) -> str:
    """A follower's own topic (``suffix``, e.g. ``CMD_ACCEL``): relative to its namespace /<team>/<name>, and
    /<name>/<suffix> when it runs in the root namespace (with parameter ``name``)."""
    return suffix if namespace.rstrip("/") else f"/{name}/{suffix}"


def follower_identity(namespace: str, name: str) -> tuple[str, str]:
    """(vehicle name, team namespace) of a follower node in ``namespace`` with parameter ``name`` ('' = unset).

    In ``/<team>/F1`` the name is F1 (``name`` may repeat it) and the team ``/<team>`` ('' for ``/F1``); in the
    root namespace the name must be given and the team is root. ValueError (one sentence) when they disagree or
    there is no name at all."""
    ns = namespace.rstrip("/")
    last = ns.rsplit("/", 1)[-1] if ns else ""
    if not ns:
        if not name:
            msg = "no vehicle name: start the follower in its namespace (-r __ns:=/F1) or give -p name:=F1"
            raise ValueError(msg)
        return name, ""
    if name and name != last:
        msg = (f"parameter 'name' = {name!r} but the node's namespace is {ns}: its own topics would be {ns}/...; "
               f"start it with -r __ns:=/{name} (or leave 'name' unset)")
        raise ValueError(msg)
    return last, ns.rsplit("/", 1)[0]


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


def default_wait_set(follower_names: tuple[str, ...], team: str = "") -> tuple[str, ...]:
    """Fully qualified names of the nodes a run waits for: leader, sensor emulator, followers (of namespace
    ``team``, '' = root)."""
    t = team.rstrip("/")
    return (f"{t}/leader", f"{t}/sensor_emulator") + tuple(f"{t}/{f}/follower" for f in follower_names)


def observed_names(follower_names: tuple[str, ...], team: str = "") -> tuple[str, ...]:
    """The status names an observer of the run hears before it says ready (``ros.ready_beacon``): the wait set's
    nodes and the simulator."""
    return (*default_wait_set(follower_names, team), f"{team.rstrip('/')}/simulator")
