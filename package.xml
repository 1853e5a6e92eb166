<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<!-- ROS 2 Jazzy manifest of nmpc_formation (colcon, ament_python). Name, version, description and
     license repeat pyproject.toml, the source of the Python metadata; test/unit/test_packaging.py
     keeps them equal and checks that every module imported under src/ has a dependency here. -->
<package format="3">
  <name>nmpc_formation</name>
  <version>0.1.0</version>
  <description>NMPC formation flight of UAVs from passive sensing (LOS angle and range), with ROS 2 Jazzy nodes</description>
  <maintainer email="maintainers@users.noreply.nmpcformation.example">nmpc_formation maintainers</maintainer>
  <license>Apache-2.0</license>

  <!-- setup.py runs with the system setuptools under colcon (68.1 on Ubuntu 24.04). -->
  <buildtool_depend>python3-setuptools</buildtool_depend>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>

  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- pip: numba, rosbags, mcap. No rosdep key resolves them on Jazzy's Ubuntu 24.04 (noble):
       python3-numba has rules for Debian and Ubuntu bionic/focal only; there is no key for
       rosbags nor for the mcap Python library (the ros-jazzy-mcap-vendor package is the C++ one).
       Install them with pip at the versions of requirements.txt, see docs/packaging.md.
       pip as well: dask, distributed, pyarrow - formation-campaign only (Monte Carlo on Dask, Parquet
       rows); no node imports them, and the pinned versions are newer than any distribution's.
       pip as well: foxglove-sdk - the viz node's Foxglove WebSocket server (run_formation.sh with foxglove on),
       Foxglove's own SDK, not packaged for Ubuntu.
       pip as well: jsbsim - the 6-DOF truth of scenarios with truth.model jsbsim (core/truth/jsbsim_fdm.py); the
       PyPI wheel ships the aircraft models at the pinned version (no rosdep key used; none was looked up). -->

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
