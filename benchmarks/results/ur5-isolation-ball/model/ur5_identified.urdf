<robot name="ur5">
  <gazebo>
    <plugin filename="libgazebo_ros_control.so" name="ros_control">
      
      
    </plugin>
    
  </gazebo>
  
  
  
  
  
  
  
  
  
  
  
  
  
  
  <link name="base_link">
    <visual>
      <geometry>
        <mesh filename="/work/main/.venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots/ur_description/meshes/ur5/visual/base.dae" />
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="/work/main/.venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots/ur_description/meshes/ur5/collision/base.stl" />
      </geometry>
    </collision>
    <inertial>
      <mass value="4.0" />
      <origin rpy="0 0 0" xyz="0.0 0.0 0.0" />
      <inertia ixx="0.00443333156" ixy="0.0" ixz="0.0" iyy="0.00443333156" iyz="0.0" izz="0.0072" />
    </inertial>
  </link>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link" />
    <child link="shoulder_link" />
    <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 0.089159" />
    <axis xyz="0 0 1" />
    <limit effort="150.0" lower="-6.28318530718" upper="6.28318530718" velocity="3.15" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="shoulder_link">
    <inertial><origin xyz="0.0 0.0 0.0" rpy="0 0 0" /><mass value="3.7" /><inertia ixx="0.010267495893" ixy="0.0" ixz="0.0" iyy="0.010267495893" iyz="0.0" izz="6.25486958740384e-06" /></inertial><visual>
      <geometry>
        <mesh filename="/work/main/.venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots/ur_description/meshes/ur5/visual/shoulder.dae" />
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="/work/main/.venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots/ur_description/meshes/ur5/collision/shoulder.stl" />
      </geometry>
    </collision>
    </link>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link" />
    <child link="upper_arm_link" />
    <origin rpy="0.0 1.57079632679 0.0" xyz="0.0 0.13585 0.0" />
    <axis xyz="0 1 0" />
    <limit effort="150.0" lower="-6.28318530718" upper="6.28318530718" velocity="3.15" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="upper_arm_link">
    <inertial><origin xyz="0.004860222716797272 -0.06576995020528185 0.1715081443180887" rpy="0 0 0" /><mass value="15.0510331047212" /><inertia ixx="1.278485266384409" ixy="0.15080279087841333" ixz="-0.016289901375794894" iyy="0.5686120590734398" iyz="-0.15442841947072197" izz="0.7799490659749831" /></inertial><visual>
      <geometry>
        <mesh filename="/work/main/.venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots/ur_description/meshes/ur5/visual/upperarm.dae" />
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="/work/main/.venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots/ur_description/meshes/ur5/collision/upperarm.stl" />
      </geometry>
    </collision>
    </link>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link" />
    <child link="forearm_link" />
    <origin rpy="0.0 0.0 0.0" xyz="0.0 -0.1197 0.425" />
    <axis xyz="0 1 0" />
    <limit effort="150.0" lower="-3.14159265359" upper="3.14159265359" velocity="3.15" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="forearm_link">
    <inertial><origin xyz="0.0035481791345702515 -0.024790193119113565 0.24338801382932937" rpy="0 0 0" /><mass value="3.0167497366297837" /><inertia ixx="0.11349242196907156" ixy="0.04402751174995935" ixz="0.03673395658655159" iyy="0.08020490578082326" iyz="-0.04605943587400341" izz="0.09679464161609566" /></inertial><visual>
      <geometry>
        <mesh filename="/work/main/.venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots/ur_description/meshes/ur5/visual/forearm.dae" />
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="/work/main/.venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots/ur_description/meshes/ur5/collision/forearm.stl" />
      </geometry>
    </collision>
    </link>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link" />
    <child link="wrist_1_link" />
    <origin rpy="0.0 1.57079632679 0.0" xyz="0.0 0.0 0.39225" />
    <axis xyz="0 1 0" />
    <limit effort="28.0" lower="-6.28318530718" upper="6.28318530718" velocity="3.2" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="wrist_1_link">
    <inertial><origin xyz="0.002425287119868046 -0.020786508637031163 0.018785438166834745" rpy="0 0 0" /><mass value="1.6108295863992748" /><inertia ixx="0.04721837518702841" ixy="0.015434076259748358" ixz="0.0057206278619282725" iyy="0.10604138982268145" iyz="-0.00758991308088618" izz="0.15054568062719795" /></inertial><visual>
      <geometry>
        <mesh filename="/work/main/.venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots/ur_description/meshes/ur5/visual/wrist1.dae" />
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="/work/main/.venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots/ur_description/meshes/ur5/collision/wrist1.stl" />
      </geometry>
    </collision>
    </link>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link" />
    <child link="wrist_2_link" />
    <origin rpy="0.0 0.0 0.0" xyz="0.0 0.093 0.0" />
    <axis xyz="0 0 1" />
    <limit effort="28.0" lower="-6.28318530718" upper="6.28318530718" velocity="3.2" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="wrist_2_link">
    <inertial><origin xyz="-0.0008183636258855545 0.04620208555072772 0.026992874521887908" rpy="0 0 0" /><mass value="1.6012149179395505" /><inertia ixx="0.16120584015202916" ixy="-0.002355813354324327" ixz="0.020060494222220438" iyy="0.1292755954755441" iyz="0.010263767178662144" izz="0.2828217774643017" /></inertial><visual>
      <geometry>
        <mesh filename="/work/main/.venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots/ur_description/meshes/ur5/visual/wrist2.dae" />
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="/work/main/.venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots/ur_description/meshes/ur5/collision/wrist2.stl" />
      </geometry>
    </collision>
    </link>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link" />
    <child link="wrist_3_link" />
    <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 0.09465" />
    <axis xyz="0 1 0" />
    <limit effort="28.0" lower="-6.28318530718" upper="6.28318530718" velocity="3.2" />
    <dynamics damping="0.0" friction="0.0" />
  </joint>
  <link name="wrist_3_link">
    <inertial><origin xyz="8.703658783230636e-05 0.1338876356117755 -0.003319672886024464" rpy="0 0 0" /><mass value="0.4731886084602063" /><inertia ixx="0.017314893968036232" ixy="-0.004938428587857827" ixz="0.0035626172249305413" iyy="0.016172073373372266" iyz="-0.00391372707435826" izz="0.026900856666640053" /></inertial><visual>
      <geometry>
        <mesh filename="/work/main/.venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots/ur_description/meshes/ur5/visual/wrist3.dae" />
      </geometry>
    </visual>
    <collision>
      <geometry>
        <mesh filename="/work/main/.venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots/ur_description/meshes/ur5/collision/wrist3.stl" />
      </geometry>
    </collision>
    </link>
  <joint name="ee_fixed_joint" type="fixed">
    <parent link="wrist_3_link" />
    <child link="ee_link" />
    <origin rpy="0.0 0.0 1.57079632679" xyz="0.0 0.0823 0.0" />
  </joint>
  <link name="ee_link">
    <collision>
      <geometry>
        <box size="0.01 0.01 0.01" />
      </geometry>
      <origin rpy="0 0 0" xyz="-0.01 0 0" />
    </collision>
  </link>
  <transmission name="shoulder_pan_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="shoulder_pan_joint">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
    </joint>
    <actuator name="shoulder_pan_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="shoulder_lift_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="shoulder_lift_joint">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
    </joint>
    <actuator name="shoulder_lift_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="elbow_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="elbow_joint">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
    </joint>
    <actuator name="elbow_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="wrist_1_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="wrist_1_joint">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
    </joint>
    <actuator name="wrist_1_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="wrist_2_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="wrist_2_joint">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
    </joint>
    <actuator name="wrist_2_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <transmission name="wrist_3_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="wrist_3_joint">
      <hardwareInterface>hardware_interface/PositionJointInterface</hardwareInterface>
    </joint>
    <actuator name="wrist_3_motor">
      <mechanicalReduction>1</mechanicalReduction>
    </actuator>
  </transmission>
  <gazebo reference="shoulder_link">
    <selfCollide>true</selfCollide>
  </gazebo>
  <gazebo reference="upper_arm_link">
    <selfCollide>true</selfCollide>
  </gazebo>
  <gazebo reference="forearm_link">
    <selfCollide>true</selfCollide>
  </gazebo>
  <gazebo reference="wrist_1_link">
    <selfCollide>true</selfCollide>
  </gazebo>
  <gazebo reference="wrist_3_link">
    <selfCollide>true</selfCollide>
  </gazebo>
  <gazebo reference="wrist_2_link">
    <selfCollide>true</selfCollide>
  </gazebo>
  <gazebo reference="ee_link">
    <selfCollide>true</selfCollide>
  </gazebo>
  
  <link name="base">
    <inertial>
      <mass value="0" />
      <origin rpy="0 0 0" xyz="0 0 0" />
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0" />
    </inertial>
  </link>
  <joint name="base_link-base_fixed_joint" type="fixed">
    
    <origin rpy="0 0 -3.14159265359" xyz="0 0 0" />
    <parent link="base_link" />
    <child link="base" />
  </joint>
  
  <link name="tool0">
    </link>
  <joint name="wrist_3_link-tool0_fixed_joint" type="fixed">
    <origin rpy="-1.57079632679 0 0" xyz="0 0.0823 0" />
    <parent link="wrist_3_link" />
    <child link="tool0" />
  </joint>
  <link name="world" />
  <joint name="world_joint" type="fixed">
    <parent link="world" />
    <child link="base_link" />
    <origin rpy="0.0 0.0 0.0" xyz="0.0 0.0 0.0" />
  </joint>
</robot>