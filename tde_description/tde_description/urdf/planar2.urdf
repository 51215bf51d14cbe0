<?xml version="1.0"?>
<!--
  planar2: the two-link planar arm of Liang, Wan & Zhang, "Task Space Trajectory Tracking Control
  of Robot Manipulators with Uncertain Kinematics and Dynamics", Math. Probl. Eng. 2017, article
  4275201, doi:10.1155/2017/4275201, section 4.1, eqs 42-44 and Table 1 (tde_core.model.ArmModel).

  Table 1: l1 = 1.0 m, l2 = 1.2 m, lc1 = 0.5 m, lce = 1.0 m, delta_e = 0 (link 2's centre of mass
  on its axis), I1 = 0.083 kg m^2, Ie = 0.4 kg m^2 (about each link's centre of mass, normal to
  the plane), m1 = 1 kg, me = 3 kg (link 2 with its payload); friction (eq 44) Fv = 10 N m s/rad,
  Fc = 10 N m on each joint (dynamics damping, friction).

  Convention: the arm moves in the x-y plane, both joints turn about +z, theta1 from the x axis,
  theta2 relative to link 1; gravity acts along -y (the paper's vertical plane, y up), which the
  caller sets (tde_description.DESCRIPTIONS["planar2"].gravity): a URDF carries no gravity.

  Not in the paper, chosen here:
  - ixx and iyy: only izz acts in the plane (every angular velocity is along z), so the two others
    do not enter the planar dynamics; ixx = 0.001, iyy = izz (a slender link along x) keep each
    tensor physical (positive, triangle inequality), as MuJoCo requires.
  - limits: the paper gives none. Position +-2 pi leaves a full turn either way; effort 1000 N m is
    the simulator's default actuator limit (tde_sim_node actuator_effort_limit); velocity 10 rad/s.
  - visuals: boxes along the links, cylinders at the joints; no collision geometry.

  Eq 43's gravity vector as printed (e1 below eq 44) differs from this rigid body's: its first entry
  is g (m1 (lc1^2 + l1 lc1 - l1^2) / l1 + me l1) cos(theta1) where the rigid body gives
  g (m1 lc1 + me l1) cos(theta1) (the two agree only when lc1 = l1). M and C agree exactly
  (tests/test_robot_kinematics.py checks all three).
-->
<robot name="planar2">
  <material name="link">
    <color rgba="0.55 0.6 0.7 1"/>
  </material>
  <material name="joint">
    <color rgba="0.2 0.2 0.25 1"/>
  </material>

  <link name="base_link"/>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="1000" velocity="10"/>
    <dynamics damping="10" friction="10"/>
  </joint>

  <link name="link1">
    <inertial>
      <!-- lc1 = 0.5 m along the link, m1 = 1 kg, I1 = 0.083 kg m^2 -->
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.083" iyz="0" izz="0.083"/>
    </inertial>
    <visual>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="1.0 0.05 0.05"/>
      </geometry>
      <material name="link"/>
    </visual>
    <visual>
      <geometry>
        <cylinder radius="0.04" length="0.08"/>
      </geometry>
      <material name="joint"/>
    </visual>
  </link>

  <!-- l1 = 1.0 m -->
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="1.0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="1000" velocity="10"/>
    <dynamics damping="10" friction="10"/>
  </joint>

  <link name="link2">
    <inertial>
      <!-- lce = 1.0 m along the link (delta_e = 0), me = 3 kg, Ie = 0.4 kg m^2 -->
      <origin xyz="1.0 0 0" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.4" iyz="0" izz="0.4"/>
    </inertial>
    <visual>
      <origin xyz="0.6 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="1.2 0.05 0.05"/>
      </geometry>
      <material name="link"/>
    </visual>
    <visual>
      <geometry>
        <cylinder radius="0.04" length="0.08"/>
      </geometry>
      <material name="joint"/>
    </visual>
  </link>

  <!-- the end-effector: l2 = 1.2 m along link 2's x axis -->
  <joint name="ee_joint" type="fixed">
    <parent link="link2"/>
    <child link="ee"/>
    <origin xyz="1.2 0 0" rpy="0 0 0"/>
  </joint>
  <link name="ee"/>
</robot>
