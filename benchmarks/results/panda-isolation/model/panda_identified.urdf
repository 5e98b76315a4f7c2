<robot name="panda">
    <link name="panda_link0">
        <visual>
            <geometry>
                <mesh filename="/work/main/.venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots/panda_description/meshes/visual/link0.dae" />
            </geometry>
        </visual>
        <collision>
            <geometry>
                <mesh filename="/work/main/.venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots/panda_description/meshes/collision/link0.stl" />
            </geometry>
        </collision>
        <inertial>
            <origin rpy="0 0 0" xyz="-0.041018 -0.00014 0.049974" />
            <mass value="0.629769" />
            <inertia ixx="0.00315" ixy="8.2904e-07" ixz="0.00015" iyy="0.00388" iyz="8.2299e-06" izz="0.004285" />
        </inertial>
    </link>
    <link name="panda_link1">
        <inertial><origin xyz="0.003875 0.002081 -0.04762" rpy="0 0 0" /><mass value="4.970684" /><inertia ixx="0.70337" ixy="-0.00013900000000000002" ixz="0.006772" iyy="0.70661" iyz="0.019169" izz="0.07416189839748918" /></inertial><visual>
            <geometry>
                <mesh filename="/work/main/.venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots/panda_description/meshes/visual/link1.dae" />
            </geometry>
        </visual>
        <collision>
            <geometry>
                <mesh filename="/work/main/.venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots/panda_description/meshes/collision/link1.stl" />
            </geometry>
        </collision>
        </link>
    <joint name="panda_joint1" type="revolute">
        <origin rpy="0 0 0" xyz="0 0 0.333" />
        <parent link="panda_link0" />
        <child link="panda_link1" />
        <axis xyz="0 0 1" />
        <limit effort="87.0" lower="-2.8973" upper="2.8973" velocity="2.175" />
        <safety_controller k_position="100.0" k_velocity="40.0" soft_lower_limit="-2.8973" soft_upper_limit="2.8973" />
        <dynamics D="1" K="7000" damping="0.003" friction="0.0" mu_coulomb="0" mu_viscous="16" />
    </joint>
    <link name="panda_link2">
        <inertial><origin xyz="0.014458234199292284 -0.10285771078091833 0.0034949999999999994" rpy="0 0 0" /><mass value="0.646926" /><inertia ixx="0.323530463978293" ixy="0.01440183728607234" ixz="0.01016392262282146" iyy="0.2567343980632626" iyz="0.0713261093918672" izz="0.07900219204122577" /></inertial><visual>
            <geometry>
                <mesh filename="/work/main/.venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots/panda_description/meshes/visual/link2.dae" />
            </geometry>
        </visual>
        <collision>
            <geometry>
                <mesh filename="/work/main/.venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots/panda_description/meshes/collision/link2.stl" />
            </geometry>
        </collision>
        </link>
    <joint name="panda_joint2" type="revolute">
        <origin rpy="-1.5707963267948966 0 0" xyz="0 0 0" />
        <parent link="panda_link1" />
        <child link="panda_link2" />
        <axis xyz="0 0 1" />
        <limit effort="87.0" lower="-1.7628" upper="1.7628" velocity="2.175" />
        <safety_controller k_position="100.0" k_velocity="40.0" soft_lower_limit="-1.7628" soft_upper_limit="1.7628" />
        <dynamics D="1" K="7000" damping="0.003" friction="0.0" mu_coulomb="0" mu_viscous="16" />
    </joint>
    <link name="panda_link3">
        <inertial><origin xyz="-0.004351372988252858 0.03681904512451288 -0.12371607470280777" rpy="0 0 0" /><mass value="3.155629772840661" /><inertia ixx="0.007256296961558752" ixy="-0.013251886579524287" ixz="-0.019283108751581422" iyy="0.0809025497499058" iyz="-0.003363860103531161" izz="0.07827019810782646" /></inertial><visual>
            <geometry>
                <mesh filename="/work/main/.venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots/panda_description/meshes/visual/link3.dae" />
            </geometry>
        </visual>
        <collision>
            <geometry>
                <mesh filename="/work/main/.venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots/panda_description/meshes/collision/link3.stl" />
            </geometry>
        </collision>
        </link>
    <joint name="panda_joint3" type="revolute">
        <origin rpy="1.5707963267948966 0 0" xyz="0 -0.316 0" />
        <parent link="panda_link2" />
        <child link="panda_link3" />
        <axis xyz="0 0 1" />
        <limit effort="87.0" lower="-2.8973" upper="2.8973" velocity="2.175" />
        <safety_controller k_position="100.0" k_velocity="40.0" soft_lower_limit="-2.8973" soft_upper_limit="2.8973" />
        <dynamics D="1" K="7000" damping="0.003" friction="0.0" mu_coulomb="0" mu_viscous="16" />
    </joint>
    <link name="panda_link4">
        <inertial><origin xyz="-0.0519046549265059 0.11306014714203637 0.014601447876663282" rpy="0 0 0" /><mass value="5.040026801482974" /><inertia ixx="0.02260478692270379" ixy="0.005615279319896537" ixz="0.029273884545450678" iyy="0.06111059464238368" iyz="-0.004182241041112391" izz="0.04011478548625297" /></inertial><visual>
            <geometry>
                <mesh filename="/work/main/.venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots/panda_description/meshes/visual/link4.dae" />
            </geometry>
        </visual>
        <collision>
            <geometry>
                <mesh filename="/work/main/.venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots/panda_description/meshes/collision/link4.stl" />
            </geometry>
        </collision>
        </link>
    <joint name="panda_joint4" type="revolute">
        <origin rpy="1.5707963267948966 0 0" xyz="0.0825 0 0" />
        <parent link="panda_link3" />
        <child link="panda_link4" />
        <axis xyz="0 0 1" />
        <limit effort="87.0" lower="-3.0718" upper="-0.0698" velocity="2.175" />
        <safety_controller k_position="100.0" k_velocity="40.0" soft_lower_limit="-3.0718" soft_upper_limit="-0.0698" />
        <dynamics D="1" K="7000" damping="0.003" friction="0.0" mu_coulomb="0" mu_viscous="16" />
    </joint>
    <link name="panda_link5">
        <inertial><origin xyz="-0.002993184734474958 0.0634211407478259 -0.06273108910459826" rpy="0 0 0" /><mass value="1.3638638983904101" /><inertia ixx="0.018892317596304425" ixy="-0.0036039709418765366" ixz="0.004124968552380773" iyy="0.012305020793190919" iyz="0.009356016914439314" izz="0.00976501927296582" /></inertial><visual>
            <geometry>
                <mesh filename="/work/main/.venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots/panda_description/meshes/visual/link5.dae" />
            </geometry>
        </visual>
        <collision>
            <geometry>
                <mesh filename="/work/main/.venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots/panda_description/meshes/collision/link5.stl" />
            </geometry>
        </collision>
        </link>
    <joint name="panda_joint5" type="revolute">
        <origin rpy="-1.5707963267948966 0 0" xyz="-0.0825 0.384 0" />
        <parent link="panda_link4" />
        <child link="panda_link5" />
        <axis xyz="0 0 1" />
        <limit effort="12.0" lower="-2.8973" upper="2.8973" velocity="2.61" />
        <safety_controller k_position="100.0" k_velocity="40.0" soft_lower_limit="-2.8973" soft_upper_limit="2.8973" />
        <dynamics D="1" K="7000" damping="0.003" friction="0.0" mu_coulomb="0" mu_viscous="16" />
    </joint>
    <link name="panda_link6">
        <inertial><origin xyz="0.07391065842118111 -0.03604810767962681 0.006927678529043403" rpy="0 0 0" /><mass value="1.9743593902410637" /><inertia ixx="0.022442392480875952" ixy="0.0017320264239075603" ixz="-0.005529437832718452" iyy="0.021572188706281324" iyz="0.006295343451366917" izz="0.003921669740745183" /></inertial><visual>
            <geometry>
                <mesh filename="/work/main/.venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots/panda_description/meshes/visual/link6.dae" />
            </geometry>
        </visual>
        <collision>
            <geometry>
                <mesh filename="/work/main/.venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots/panda_description/meshes/collision/link6.stl" />
            </geometry>
        </collision>
        </link>
    <joint name="panda_joint6" type="revolute">
        <origin rpy="1.5707963267948966 0 0" xyz="0 0 0" />
        <parent link="panda_link5" />
        <child link="panda_link6" />
        <axis xyz="0 0 1" />
        <limit effort="12.0" lower="-0.0175" upper="3.7525" velocity="2.61" />
        <safety_controller k_position="100.0" k_velocity="40.0" soft_lower_limit="-0.0175" soft_upper_limit="3.7525" />
        <dynamics D="1" K="7000" damping="0.003" friction="0.0" mu_coulomb="0" mu_viscous="16" />
    </joint>
    <link name="panda_link7">
        <inertial><origin xyz="0.0007315882396901083 0.0015715878892536438 0.11132543455697391" rpy="0 0 0" /><mass value="1.7673887441429623" /><inertia ixx="0.018011420733328794" ixy="0.003698986227675606" ixz="0.0010944195902365492" iyy="0.010025217202453446" iyz="-0.0037657091255593137" izz="0.01092272582179832" /></inertial><visual>
            <geometry>
                <mesh filename="/work/main/.venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots/panda_description/meshes/visual/link7.dae" />
            </geometry>
        </visual>
        <collision>
            <geometry>
                <mesh filename="/work/main/.venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots/panda_description/meshes/collision/link7.stl" />
            </geometry>
        </collision>
        </link>
    <joint name="panda_joint7" type="revolute">
        <origin rpy="1.5707963267948966 0 0" xyz="0.088 0 0" />
        <parent link="panda_link6" />
        <child link="panda_link7" />
        <axis xyz="0 0 1" />
        <limit effort="12.0" lower="-2.8973" upper="2.8973" velocity="2.61" />
        <safety_controller k_position="100.0" k_velocity="40.0" soft_lower_limit="-2.8973" soft_upper_limit="2.8973" />
        <dynamics D="1" K="7000" damping="0.003" friction="0.0" mu_coulomb="0" mu_viscous="16" />
    </joint>
    <link name="panda_link8">
        </link>
    <joint name="panda_joint8" type="fixed">
        <origin rpy="0 0 0" xyz="0 0 0.107" />
        <parent link="panda_link7" />
        <child link="panda_link8" />
    </joint>
    <joint name="panda_hand_joint" type="fixed">
        <parent link="panda_link8" />
        <child link="panda_hand" />
        <origin rpy="0 0 -0.7853981633974483" xyz="0 0 0" />
    </joint>
    <link name="panda_hand">
        <visual>
            <geometry>
                <mesh filename="/work/main/.venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots/panda_description/meshes/visual/hand.dae" />
            </geometry>
        </visual>
        <collision>
            <geometry>
                <mesh filename="/work/main/.venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots/panda_description/meshes/collision/hand.stl" />
            </geometry>
        </collision>
        </link>
    
    <link name="panda_hand_tcp">
	</link>
    <joint name="panda_hand_tcp_joint" type="fixed">
        <origin rpy="0 0 0" xyz="0 0 0.1034" />
        <parent link="panda_hand" />
        <child link="panda_hand_tcp" />
    </joint>
    <link name="panda_leftfinger">
        <visual>
            <geometry>
                <mesh filename="/work/main/.venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots/panda_description/meshes/visual/finger.dae" />
            </geometry>
        </visual>
        
        <collision>
            <origin rpy="0 0 0" xyz="0 18.5e-3 11e-3" />
            <geometry>
                <box size="22e-3 15e-3 20e-3" />
            </geometry>
        </collision>
        
        <collision>
            <origin rpy="0 0 0" xyz="0 6.8e-3 2.2e-3" />
            <geometry>
                <box size="22e-3 8.8e-3 3.8e-3" />
            </geometry>
        </collision>
        
        <collision>
            <origin rpy="0.5235987755982988 0 0" xyz="0 15.9e-3 28.35e-3" />
            <geometry>
                <box size="17.5e-3 7e-3 23.5e-3" />
            </geometry>
        </collision>
        
        <collision>
            <origin rpy="0 0 0" xyz="0 7.58e-3 45.25e-3" />
            <geometry>
                <box size="17.5e-3 15.2e-3 18.5e-3" />
            </geometry>
        </collision>
        </link>
    <link name="panda_rightfinger">
        <visual>
            <origin rpy="0 0 3.141592653589793" xyz="0 0 0" />
            <geometry>
                <mesh filename="/work/main/.venv/lib/python3.11/site-packages/cmeel.prefix/share/example-robot-data/robots/panda_description/meshes/visual/finger.dae" />
            </geometry>
        </visual>
        
        <collision>
            <origin rpy="0 0 0" xyz="0 -18.5e-3 11e-3" />
            <geometry>
                <box size="22e-3 15e-3 20e-3" />
            </geometry>
        </collision>
        
        <collision>
            <origin rpy="0 0 0" xyz="0 -6.8e-3 2.2e-3" />
            <geometry>
                <box size="22e-3 8.8e-3 3.8e-3" />
            </geometry>
        </collision>
        
        <collision>
            <origin rpy="-0.5235987755982988 0 0" xyz="0 -15.9e-3 28.35e-3" />
            <geometry>
                <box size="17.5e-3 7e-3 23.5e-3" />
            </geometry>
        </collision>
        
        <collision>
            <origin rpy="0 0 0" xyz="0 -7.58e-3 45.25e-3" />
            <geometry>
                <box size="17.5e-3 15.2e-3 18.5e-3" />
            </geometry>
        </collision>
        </link>
    <joint name="panda_finger_joint1" type="prismatic">
        <parent link="panda_hand" />
        <child link="panda_leftfinger" />
        <origin rpy="0 0 0" xyz="0 0 0.0584" />
        <axis xyz="0 1 0" />
        <limit effort="100" lower="0.0" upper="0.04" velocity="0.2" />
        <dynamics damping="0.3" />
    </joint>
    <joint name="panda_finger_joint2" type="prismatic">
        <parent link="panda_hand" />
        <child link="panda_rightfinger" />
        <origin rpy="0 0 0" xyz="0 0 0.0584" />
        <axis xyz="0 -1 0" />
        <limit effort="100" lower="0.0" upper="0.04" velocity="0.2" />
        <mimic joint="panda_finger_joint1" />
        <dynamics damping="0.3" />
    </joint>
</robot>