<?xml version="1.0"?>
<package format="2">
  <name>rattle</name>
  <version>0.1.0</version>
  <description>
    RATTLE: information-aware motion planning for free-flying robots. Kinodynamic RRT global
    planner, information-aware NMPC local planner, robust tube MPC, augmented-state EKF and a
    Simbody 6-DOF plant, as ROS 1 nodes over ROS-free core libraries.
  </description>
  <maintainer email="rattle-dev@example.org">RATTLE developers</maintainer>
  <license>Apache-2.0</license>

  <buildtool_depend>catkin</buildtool_depend>

  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>

  <depend>roscpp</depend>
  <depend>std_msgs</depend>
  <depend>std_srvs</depend>
  <depend>geometry_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>rosgraph_msgs</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_geometry_msgs</depend>
  <depend>rosbag</depend>
  <depend>diagnostic_msgs</depend>
  <depend>diagnostic_updater</depend>
  <depend>dynamic_reconfigure</depend>
  <exec_depend>diagnostic_aggregator</exec_depend>

  <depend>eigen</depend>
  <depend>yaml-cpp</depend>
  <depend>ompl</depend>
  <depend>coinor-libipopt-dev</depend>
  <depend>bullet</depend>
  <depend>simbody</depend>

  <test_depend>rostest</test_depend>
  <test_depend>rospy</test_depend>
  <test_depend>gtest</test_depend>
  <test_depend>benchmark</test_depend>

  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>rviz</exec_depend>
</package>
