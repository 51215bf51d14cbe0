<?xml version="1.0"?>
<!--
  panda: the Franka Emika Panda arm (no hand), mesh-free.

  Sources:
  - Kinematics: Franka Emika's published modified-DH table (Franka Control Interface
    documentation, "Robot and interface specifications"), x_i = Rx(alpha_{i-1}) Tx(a_{i-1})
    Rz(theta_i) Tz(d_i):
      joint:   1      2      3      4       5       6      7      flange
      a:       0      0      0      0.0825  -0.0825 0      0.088  0       m
      d:       0.333  0      0.316  0       0.384   0      0      0.107   m
      alpha:   0      -pi/2  pi/2   pi/2    -pi/2   pi/2   pi/2   0       rad
    Link i's frame is DH frame i (as franka_description's panda_link<i>), so joint i sits at
    xyz = (a_{i-1}, -sin(alpha_{i-1}) d_i, cos(alpha_{i-1}) d_i), rpy = (alpha_{i-1}, 0, 0).
  - Dynamics: C. Gaz, M. Cognetti, A. Oliva, P. Robuffo Giordano, A. De Luca, "Dynamic
    Identification of the Franka Emika Panda Robot With Retrieval of Feasible Parameters Using
    Penalty-Based Optimization", IEEE RA-L 4(4):4147-4154, 2019, doi:10.1109/LRA.2019.2931248,
    supplementary material (revised 15 October 2019; repository marcocognetti/
    FrankaEmikaPandaDynModel, pdf/): the feasible parameters p-hat, Table VIII (masses m_i,
    centres of mass c_i in link frame i) and Table IX (inertia tensors I_i). The I_i are
    barycentric (about c_i, along link frame i's axes): the repository's
    ConvertDynPars2VREP/DynPars2VREP.m adds m (r'r 1 - r r') to them to move them to the link
    frame; read instead as about the frame origin, I_i - m_i (c_i'c_i 1 - c_i c_i') is not
    positive definite for several links. Table VIII gives c1z as "don't care" (along joint 1's
    axis, it does not enter the joint dynamics); 0 here, as in DynPars2VREP.m. Gaz et al. identify
    link 7 as it was on their robot; this file adds no hand or payload.
  - Limits: Franka Emika's datasheet (same documentation page): position
    [-2.8973, 2.8973], [-1.7628, 1.7628], [-2.8973, 2.8973], [-3.0718, -0.0698], [-2.8973, 2.8973],
    [-0.0175, 3.7525], [-2.8973, 2.8973] rad; velocity 2.1750 rad/s (joints 1-4), 2.6100 rad/s
    (5-7); torque 87 N m (1-4), 12 N m (5-7).
  - Friction: Gaz et al. identify, per joint, the sigmoid (supplementary Table I)
      tau_f(dq) = phi1 / (1 + exp(-phi2 (dq + phi3))) - phi1 / (1 + exp(-phi2 phi3))
      phi1 = (0.54615, 0.87224, 0.64068, 1.2794, 0.83904, 0.30301, 0.56489) N m
      phi2 = (5.1181, 9.0657, 10.136, 5.5903, 8.3469, 17.133, 10.336) s/rad
      phi3 = (0.039533, 0.025882, -0.04607, 0.036194, 0.026226, -0.021047, 0.0035526) rad/s
    URDF has viscous damping and Coulomb friction only. damping (fv) and friction (fc) below
    are the least-squares fit of fv dq + fc sgn(dq) to the sigmoid's odd part,
    (tau_f(dq) - tau_f(-dq)) / 2, over 0 < dq <= the joint's velocity limit (20000 evenly
    spaced velocities). The even part (a constant offset from phi3, at most 0.07 N m in mean)
    is dropped. The fit is worst just off dq = 0, where the sigmoid is continuous and sgn jumps
    (error up to fc there; rms 0.02-0.10 N m over the range). For comparison, Gaz et al.'s own
    linear fit (supplementary Table III, classical identification): fv = (0.0665, 0.1987,
    0.0399, 0.2257, 0.1023, -0.0132, 0.0638), fc = (0.2450, 0.1523, 0.1827, 0.3591, 0.2669,
    0.1658, 0.2109).

  The end-effector frame panda_ee is the flange (franka_description's panda_link8): d = 0.107
  along link 7's z axis, the same orientation as link 7. Gravity -z (the caller sets it:
  tde_description.DESCRIPTIONS["panda"].gravity). Visuals: schematic cylinders; no collision
  geometry.
-->
<robot name="panda">
  <material name="panda_white">
    <color rgba="0.95 0.95 0.95 1"/>
  </material>
  <material name="panda_dark">
    <color rgba="0.25 0.25 0.25 1"/>
  </material>

  <link name="panda_link0">
    <visual>
      <origin xyz="0 0 0.07" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.07" length="0.14"/>
      </geometry>
      <material name="panda_dark"/>
    </visual>
  </link>

  <!-- d1 = 0.333 -->
  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.1750"/>
    <dynamics damping="0.0742" friction="0.1581"/>
  </joint>

  <link name="panda_link1">
    <inertial>
      <!-- Gaz et al. Table VIII, IX: m1, c1 (c1z: "don't care", 0), I1 -->
      <origin xyz="3.875e-03 2.081e-03 0" rpy="0 0 0"/>
      <mass value="4.970684"/>
      <inertia ixx="7.0337e-01" ixy="-1.3900e-04" ixz="6.7720e-03" iyy="7.0661e-01" iyz="1.9169e-02"
               izz="9.1170e-03"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0965" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.06" length="0.193"/>
      </geometry>
      <material name="panda_white"/>
    </visual>
  </link>

  <!-- alpha1 = -pi/2 -->
  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" effort="87" velocity="2.1750"/>
    <dynamics damping="0.0750" friction="0.3235"/>
  </joint>

  <link name="panda_link2">
    <inertial>
      <!-- Gaz et al. Table VIII, IX: m2, c2, I2 -->
      <origin xyz="-3.141e-03 -2.872e-02 3.495e-03" rpy="0 0 0"/>
      <mass value="0.646926"/>
      <inertia ixx="7.9620e-03" ixy="-3.9250e-03" ixz="1.0254e-02" iyy="2.8110e-02" iyz="7.0400e-04"
               izz="2.5995e-02"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.158 0" rpy="1.5707963267948966 0 0"/>
      <geometry>
        <cylinder radius="0.06" length="0.316"/>
      </geometry>
      <material name="panda_white"/>
    </visual>
  </link>

  <!-- alpha2 = pi/2, d3 = 0.316 -->
  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.1750"/>
    <dynamics damping="0.0513" friction="0.2436"/>
  </joint>

  <link name="panda_link3">
    <inertial>
      <!-- Gaz et al. Table VIII, IX: m3, c3, I3 -->
      <origin xyz="2.7518e-02 3.9252e-02 -6.6502e-02" rpy="0 0 0"/>
      <mass value="3.228604"/>
      <inertia ixx="3.7242e-02" ixy="-4.7610e-03" ixz="-1.1396e-02" iyy="3.6155e-02" iyz="-1.2805e-02"
               izz="1.0830e-02"/>
    </inertial>
    <visual>
      <origin xyz="0.04125 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.055" length="0.0825"/>
      </geometry>
      <material name="panda_white"/>
    </visual>
  </link>

  <!-- alpha3 = pi/2, a3 = 0.0825 -->
  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" effort="87" velocity="2.1750"/>
    <dynamics damping="0.1629" friction="0.3891"/>
  </joint>

  <link name="panda_link4">
    <inertial>
      <!-- Gaz et al. Table VIII, IX: m4, c4, I4 -->
      <origin xyz="-5.317e-02 1.04419e-01 2.7454e-02" rpy="0 0 0"/>
      <mass value="3.587895"/>
      <inertia ixx="2.5853e-02" ixy="7.7960e-03" ixz="-1.3320e-03" iyy="1.9552e-02" iyz="8.6410e-03"
               izz="2.8323e-02"/>
    </inertial>
    <visual>
      <origin xyz="-0.04125 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.055" length="0.0825"/>
      </geometry>
      <material name="panda_white"/>
    </visual>
    <visual>
      <origin xyz="-0.0825 0.192 0" rpy="1.5707963267948966 0 0"/>
      <geometry>
        <cylinder radius="0.05" length="0.384"/>
      </geometry>
      <material name="panda_white"/>
    </visual>
  </link>

  <!-- alpha4 = -pi/2, a4 = -0.0825, d5 = 0.384 -->
  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.6100"/>
    <dynamics damping="0.0551" friction="0.3207"/>
  </joint>

  <link name="panda_link5">
    <inertial>
      <!-- Gaz et al. Table VIII, IX: m5, c5, I5 -->
      <origin xyz="-1.1953e-02 4.1065e-02 -3.8437e-02" rpy="0 0 0"/>
      <mass value="1.225946"/>
      <inertia ixx="3.5549e-02" ixy="-2.1170e-03" ixz="-4.0370e-03" iyy="2.9474e-02" iyz="2.2900e-04"
               izz="8.6270e-03"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.06" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.05" length="0.12"/>
      </geometry>
      <material name="panda_white"/>
    </visual>
  </link>

  <!-- alpha5 = pi/2 -->
  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" effort="12" velocity="2.6100"/>
    <dynamics damping="0.0104" friction="0.1331"/>
  </joint>

  <link name="panda_link6">
    <inertial>
      <!-- Gaz et al. Table VIII, IX: m6, c6, I6 -->
      <origin xyz="6.0149e-02 -1.4117e-02 -1.0517e-02" rpy="0 0 0"/>
      <mass value="1.666555"/>
      <inertia ixx="1.9640e-03" ixy="1.0900e-04" ixz="-1.1580e-03" iyy="4.3540e-03" iyz="3.4100e-04"
               izz="5.4330e-03"/>
    </inertial>
    <visual>
      <origin xyz="0.044 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.045" length="0.088"/>
      </geometry>
      <material name="panda_white"/>
    </visual>
  </link>

  <!-- alpha6 = pi/2, a6 = 0.088 -->
  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.6100"/>
    <dynamics damping="0.0304" friction="0.2282"/>
  </joint>

  <link name="panda_link7">
    <inertial>
      <!-- Gaz et al. Table VIII, IX: m7, c7, I7 -->
      <origin xyz="1.0517e-02 -4.252e-03 6.1597e-02" rpy="0 0 0"/>
      <mass value="7.35522e-01"/>
      <inertia ixx="1.2516e-02" ixy="-4.2800e-04" ixz="-1.1960e-03" iyy="1.0027e-02" iyz="-7.4100e-04"
               izz="4.8150e-03"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.0535" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.045" length="0.107"/>
      </geometry>
      <material name="panda_dark"/>
    </visual>
  </link>

  <!-- the flange: d = 0.107 along link 7's z axis -->
  <joint name="panda_joint8" type="fixed">
    <parent link="panda_link7"/>
    <child link="panda_ee"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>
  <link name="panda_ee"/>
</robot>
