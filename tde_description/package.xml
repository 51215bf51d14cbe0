<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tde_description</name>
  <version>0.1.0</version>
  <description>Robot descriptions: mesh-free URDF files of the paper's planar arm, a redundant planar arm, the UR5e and the Franka Emika Panda, and a table of their end-effector frames, task axes, gravity and home postures.</description>
  <maintainer email="maintainers@example.com">TDE maintainers</maintainer>
  <license>Apache-2.0</license>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
