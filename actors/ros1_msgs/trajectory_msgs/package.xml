<?xml version="1.0"?>
<package format="2">
  <name>trajectory_msgs</name>
  <version>0.0.0</version>
  <description>Vendored subset of trajectory_msgs .msg files (copied from Debian bookworm /usr/share/trajectory_msgs/msg)</description>
  <maintainer email="none@example.com">none</maintainer>
  <license>BSD</license>
  <buildtool_depend>catkin</buildtool_depend>
</package>
