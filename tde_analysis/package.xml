<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tde_analysis</name>
  <version>0.1.0</version>
  <description>Offline analysis of recorded runs: bag reading, scoring, reports, replay and counterfactual replay, bag repair.</description>
  <maintainer email="maintainers@example.com">TDE maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>tde_core</exec_depend>
  <exec_depend>tde_description</exec_depend>
  <exec_depend>tde_msgs_bridge</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-mcap-pip</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-pil</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
