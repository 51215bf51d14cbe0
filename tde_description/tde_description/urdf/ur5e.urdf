<?xml version="1.0"?>
<!--
  ur5e: the Universal Robots UR5e, mesh-free.

  Sources (the numbers are those sources'; the layout of the frames is this file's):
  - Kinematics and dynamics (masses, centres of mass): Universal Robots, "DH Parameters for
    calculations of kinematics and dynamics" (universal-robots.com support article), UR5e:
      a     = (0, -0.425, -0.3922, 0, 0, 0) m
      d     = (0.1625, 0, 0, 0.1333, 0.0997, 0.0996) m
      alpha = (pi/2, 0, 0, pi/2, -pi/2, 0) rad
      mass  = (3.761, 8.058, 2.846, 1.37, 1.3, 0.365) kg
      centre of mass of link i in DH frame i: (0, -0.02561, 0.00193), (0.2125, 0, 0.11336),
        (0.15, 0, 0.0265), (0, -0.0018, 0.01634), (0, 0.0018, 0.01634), (0, 0, -0.001159) m
    The same values are in Universal_Robots_ROS2_Description (2.4.5), config/ur5e/
    default_kinematics.yaml and physical_parameters.yaml.
  - Inertia tensors (about each centre of mass): Universal_Robots_ROS2_Description,
    config/ur5e/physical_parameters.yaml, "generated using cylinder approximation" (Universal
    Robots publishes no measured tensors), rotated here into this file's link frames.
  - Limits: the same package's config/ur5e/joint_limits.yaml (from the UR5e user manual, version
    5.8, and UR's "Max. joint torques" article): effort 150 N m (joints 1-3) and 28 N m (4-6);
    velocity 180 deg/s; position +-360 deg, the elbow +-180 deg (the description's own limit: the
    upper arm stops the elbow near +-180 deg).
  - Joint friction: Universal Robots publishes none; damping and friction are 0.

  Frames: standard DH. The root link "base" is UR's base frame, the DH frame 0 (the controller's
  "base"; ur_description's base_link is this frame turned by pi about z). Link i's frame is DH
  frame i-1 turned by joint i about its z axis, so joint i+1 sits at Tz(d_i) Tx(a_i) Rx(alpha_i):
  xyz = (a_i, 0, d_i), rpy = (alpha_i, 0, 0). tool0 is DH frame 6 (z along the tool axis), as in
  ur_description. Centres of mass c_i (DH frame i) become Tz(d_i) Tx(a_i) Rx(alpha_i) c_i here.
  Visuals: schematic cylinders; no collision geometry. Gravity -z (the caller sets it:
  tde_description.DESCRIPTIONS["ur5e"].gravity).
-->
<robot name="ur5e">
  <material name="ur_blue">
    <color rgba="0.45 0.65 0.85 1"/>
  </material>
  <material name="ur_grey">
    <color rgba="0.7 0.7 0.7 1"/>
  </material>

  <link name="base">
    <visual>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.075" length="0.08"/>
      </geometry>
      <material name="ur_grey"/>
    </visual>
  </link>

  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.141592653589793"/>
    <dynamics damping="0" friction="0"/>
  </joint>

  <link name="shoulder_link">
    <inertial>
      <!-- DH frame 1: (0, -0.02561, 0.00193) -->
      <origin xyz="0 -0.00193 0.13689" rpy="0 0 0"/>
      <mass value="3.761"/>
      <inertia ixx="0.0102675" ixy="0" ixz="0" iyy="0.0102675" iyz="0" izz="0.00666"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.08125" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.06" length="0.1625"/>
      </geometry>
      <material name="ur_blue"/>
    </visual>
  </link>

  <!-- d1 = 0.1625, alpha1 = pi/2 -->
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0 0.1625" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150" velocity="3.141592653589793"/>
    <dynamics damping="0" friction="0"/>
  </joint>

  <link name="upper_arm_link">
    <inertial>
      <!-- DH frame 2: (0.2125, 0, 0.11336) -->
      <origin xyz="-0.2125 0 0.11336" rpy="0 0 0"/>
      <mass value="8.058"/>
      <inertia ixx="0.0151074" ixy="0" ixz="0" iyy="0.13388583541666665" iyz="0" izz="0.13388583541666665"/>
    </inertial>
    <visual>
      <origin xyz="-0.2125 0 0.12" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.054" length="0.425"/>
      </geometry>
      <material name="ur_grey"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.06" length="0.14"/>
      </geometry>
      <material name="ur_blue"/>
    </visual>
  </link>

  <!-- a2 = -0.425 -->
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="-0.425 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="150" velocity="3.141592653589793"/>
    <dynamics damping="0" friction="0"/>
  </joint>

  <link name="forearm_link">
    <inertial>
      <!-- DH frame 3: (0.15, 0, 0.0265) -->
      <origin xyz="-0.2422 0 0.0265" rpy="0 0 0"/>
      <mass value="2.846"/>
      <inertia ixx="0.004095" ixy="0" ixz="0" iyy="0.03120936758333333" iyz="0" izz="0.03120936758333333"/>
    </inertial>
    <visual>
      <origin xyz="-0.1961 0 0.0265" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.04" length="0.3922"/>
      </geometry>
      <material name="ur_grey"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.06" length="0.12"/>
      </geometry>
      <material name="ur_blue"/>
    </visual>
  </link>

  <!-- a3 = -0.3922 -->
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="-0.3922 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.141592653589793"/>
    <dynamics damping="0" friction="0"/>
  </joint>

  <link name="wrist_1_link">
    <inertial>
      <!-- DH frame 4: (0, -0.0018, 0.01634) -->
      <origin xyz="0 -0.01634 0.1315" rpy="0 0 0"/>
      <mass value="1.37"/>
      <inertia ixx="0.0025599" ixy="0" ixz="0" iyy="0.0025599" iyz="0" izz="0.0021942"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.06665" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.045" length="0.1333"/>
      </geometry>
      <material name="ur_blue"/>
    </visual>
  </link>

  <!-- d4 = 0.1333, alpha4 = pi/2 -->
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 0 0.1333" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.141592653589793"/>
    <dynamics damping="0" friction="0"/>
  </joint>

  <link name="wrist_2_link">
    <inertial>
      <!-- DH frame 5: (0, 0.0018, 0.01634) -->
      <origin xyz="0 0.01634 0.0979" rpy="0 0 0"/>
      <mass value="1.3"/>
      <inertia ixx="0.0025599" ixy="0" ixz="0" iyy="0.0025599" iyz="0" izz="0.0021942"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.04985" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.045" length="0.0997"/>
      </geometry>
      <material name="ur_blue"/>
    </visual>
  </link>

  <!-- d5 = 0.0997, alpha5 = -pi/2 -->
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 0 0.0997" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28" velocity="3.141592653589793"/>
    <dynamics damping="0" friction="0"/>
  </joint>

  <link name="wrist_3_link">
    <inertial>
      <!-- DH frame 6: (0, 0, -0.001159) -->
      <origin xyz="0 0 0.098441" rpy="0 0 0"/>
      <mass value="0.365"/>
      <inertia ixx="9.890414008333333e-05" ixy="0" ixz="0" iyy="9.890414008333333e-05" iyz="0"
               izz="0.0001321171875"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0498" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.045" length="0.0996"/>
      </geometry>
      <material name="ur_grey"/>
    </visual>
  </link>

  <!-- d6 = 0.0996: tool0, DH frame 6, at the flange -->
  <joint name="wrist_3_link-tool0_fixed_joint" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="tool0"/>
    <origin xyz="0 0 0.0996" rpy="0 0 0"/>
  </joint>
  <link name="tool0"/>
</robot>
