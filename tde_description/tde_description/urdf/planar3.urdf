<?xml version="1.0"?>
<!--
  planar3: a redundant three-link planar arm, designed for this project (no published robot):
  the paper's planar convention (Liang, Wan & Zhang, Math. Probl. Eng. 2017, doi:10.1155/2017/4275201,
  section 4.1) with one more link, so that a task-space controller has a null space.

  Convention, as planar2: the arm moves in the x-y plane, every joint turns about +z, theta1 from
  the x axis, each further angle relative to the previous link; gravity acts along -y, which the
  caller sets (tde_description.DESCRIPTIONS["planar3"].gravity).

  Links: 1.0, 0.8 and 0.6 m long. Reach: from 0 (1.0 - 0.8 - 0.6 < 0) to 2.4 m from the base, so
  the paper's circle (eq 45: centre (1, 1), radius 0.6 m, 0.81 to 2.01 m from the base) lies inside.
  Each link is a uniform solid box, L x 0.05 x 0.05 m, of density 400 kg/m^3 (1 kg per metre,
  the paper's link 1: m1 = 1 kg for l1 = 1 m): mass m = 400 L 0.05 0.05, centre of mass at L/2,
  and about it, along the link's axes, ixx = m (0.05^2 + 0.05^2) / 12, iyy = izz = m (L^2 + 0.05^2) / 12.
    link 1: L = 1.0, m = 1.0 kg, ixx = 4.1666...e-4, iyy = izz = 0.0835416...
    link 2: L = 0.8, m = 0.8 kg, ixx = 3.3333...e-4, iyy = izz = 0.0428333...
    link 3: L = 0.6, m = 0.6 kg, ixx = 2.5e-4,       iyy = izz = 0.018125
  Friction as planar2 (the paper's eq 44 values): viscous 10 N m s/rad, Coulomb 10 N m per joint.
  Limits as planar2: position +-2 pi, effort 1000 N m, velocity 10 rad/s.
  Visuals: the boxes above and cylinders at the joints; no collision geometry.
-->
<robot name="planar3">
  <material name="link">
    <color rgba="0.55 0.7 0.6 1"/>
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
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="4.1666666666666669e-04" ixy="0" ixz="0" iyy="0.08354166666666667" iyz="0"
               izz="0.08354166666666667"/>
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
      <origin xyz="0.4 0 0" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="3.3333333333333335e-04" ixy="0" ixz="0" iyy="0.042833333333333334" iyz="0"
               izz="0.042833333333333334"/>
    </inertial>
    <visual>
      <origin xyz="0.4 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.8 0.05 0.05"/>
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

  <joint name="joint3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.8 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="1000" velocity="10"/>
    <dynamics damping="10" friction="10"/>
  </joint>

  <link name="link3">
    <inertial>
      <origin xyz="0.3 0 0" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="2.5e-04" ixy="0" ixz="0" iyy="0.018125" iyz="0" izz="0.018125"/>
    </inertial>
    <visual>
      <origin xyz="0.3 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.6 0.05 0.05"/>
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

  <!-- the end-effector: 0.6 m along link 3's x axis -->
  <joint name="ee_joint" type="fixed">
    <parent link="link3"/>
    <child link="ee"/>
    <origin xyz="0.6 0 0" rpy="0 0 0"/>
  </joint>
  <link name="ee"/>
</robot>
