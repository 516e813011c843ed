<?xml version="1.0"?>
<package format="2">
  <name>std_msgs</name>
  <version>0.0.0</version>
  <description>Vendored subset of std_msgs .msg files (copied from Debian bookworm /usr/share/std_msgs/msg)</description>
  <maintainer email="none@example.com">none</maintainer>
  <license>BSD</license>
  <buildtool_depend>catkin</buildtool_depend>
</package>
