<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tde_bringup</name>
  <version>0.1.0</version>
  <description>Bring-up of the TDE graph: the launch file, tde-graph, the component container, the demo and tde-lifecycle.</description>
  <maintainer email="maintainers@example.com">TDE maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>tde_core</exec_depend>
  <exec_depend>tde_description</exec_depend>
  <exec_depend>tde_msgs_bridge</exec_depend>
  <exec_depend>tde_sim_node</exec_depend>
  <exec_depend>tde_controller_node</exec_depend>
  <exec_depend>tde_analysis</exec_depend>
  <exec_depend>tde_viz</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
