<?xml version="1.0"?>
<!--
  The 2-DoF horizontal arm of the reference paper's Section IV
  ("Protective Control for Robot Manipulator by Sliding Mode Based Disturbance
  Reconstruction Approach").

  Both joint axes are vertical (z) and gravity acts along -z, so G(q) = 0: the
  paper's "horizontal construction". With link 1 of length l1 = 0.25 m and link 2
  of mass m2 = 0.44 kg whose centre of mass lies lc2 = 0.13 m from joint 2,

    m2 l1 lc2         = 0.0143        (the cos q2 coefficient of M12; 2x that in M11)
    I2zz + m2 lc2^2   = 0.001364 + 0.007436 = 0.0088   (constant part of M12)
    I1zz + m1 lc1^2 + m2 l1^2 + 0.0088
                      = 0.005 + 0.015625 + 0.0275 + 0.0088 = 0.056925

  and the rotor inertias (armature, in paper_2dof.toml) make up the rest:
    M11 const 0.442  = 0.056925 + 0.385075,   M22 0.2226 = 0.0088 + 0.2138.
  Viscous friction c1 = c2 = 2.6e-4 N m s/rad is the joints' <dynamics damping>.
-->
<robot name="paper_2dof">
  <material name="grey"><color rgba="0.55 0.57 0.6 1"/></material>
  <material name="blue"><color rgba="0.2 0.4 0.8 1"/></material>
  <material name="orange"><color rgba="0.95 0.55 0.15 1"/></material>

  <link name="base_link">
    <visual>
      <origin xyz="0 0 -0.04" rpy="0 0 0"/>
      <geometry><cylinder radius="0.05" length="0.06"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="10" velocity="6"/>
    <dynamics damping="2.6e-4" friction="0"/>
  </joint>

  <link name="link1">
    <inertial>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.005"/>
    </inertial>
    <visual>
      <origin xyz="0.125 0 0" rpy="0 0 0"/>
      <geometry><box size="0.25 0.04 0.03"/></geometry>
      <material name="blue"/>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.04"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.25 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <!-- The paper's reference q_d2 = 5 sin(pi t / 12) swings 5 rad: joint 2 turns freely. -->
    <limit lower="-6.2832" upper="6.2832" effort="10" velocity="6"/>
    <dynamics damping="2.6e-4" friction="0"/>
  </joint>

  <link name="link2">
    <inertial>
      <origin xyz="0.13 0 0" rpy="0 0 0"/>
      <mass value="0.44"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.001364" iyz="0" izz="0.001364"/>
    </inertial>
    <visual>
      <origin xyz="0.13 0 0.035" rpy="0 0 0"/>
      <geometry><box size="0.26 0.035 0.025"/></geometry>
      <material name="orange"/>
    </visual>
    <visual>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><cylinder radius="0.025" length="0.05"/></geometry>
      <material name="grey"/>
    </visual>
  </link>

  <joint name="ee_joint" type="fixed">
    <parent link="link2"/>
    <child link="end_effector"/>
    <origin xyz="0.26 0 0.035" rpy="0 0 0"/>
  </joint>
  <link name="end_effector"/>
</robot>
