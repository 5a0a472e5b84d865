<?xml version="1.0"?>
<robot name="tactex_hand">
  <material name="skin">
    <color rgba="0.87 0.72 0.62 1" />
  </material>
  <material name="palm">
    <color rgba="0.80 0.66 0.57 1" />
  </material>
  <material name="wrist">
    <color rgba="0.35 0.35 0.38 1" />
  </material>
  <material name="tip_sensor">
    <color rgba="0.85 0.25 0.20 1" />
  </material>
  <material name="pad_sensor">
    <color rgba="0.20 0.45 0.85 1" />
  </material>
  <!-- World-fixed 6-DOF wrist chain: prismatic joint values are the world position of hand_base. -->
  <link name="world" />
  <joint name="arm_x" type="prismatic">
    <origin xyz="0 0 0" rpy="0 0 0" />
    <parent link="world" />
    <child link="arm_x_link" />
    <axis xyz="1 0 0" />
    <limit lower="-0.6" upper="0.6" velocity="0.3" effort="300" />
  </joint>
  <link name="arm_x_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="0.5" />
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0005" />
    </inertial>
  </link>
  <joint name="arm_y" type="prismatic">
    <origin xyz="0 0 0" rpy="0 0 0" />
    <parent link="arm_x_link" />
    <child link="arm_y_link" />
    <axis xyz="0 1 0" />
    <limit lower="-0.6" upper="0.6" velocity="0.3" effort="300" />
  </joint>
  <link name="arm_y_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="0.5" />
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0005" />
    </inertial>
  </link>
  <joint name="arm_z" type="prismatic">
    <origin xyz="0 0 0" rpy="0 0 0" />
    <parent link="arm_y_link" />
    <child link="arm_z_link" />
    <axis xyz="0 0 1" />
    <limit lower="-0.6" upper="0.6" velocity="0.3" effort="300" />
  </joint>
  <link name="arm_z_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="0.5" />
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0005" />
    </inertial>
  </link>
  <joint name="wrist_yaw" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0" />
    <parent link="arm_z_link" />
    <child link="wrist_yaw_link" />
    <axis xyz="0 0 1" />
    <limit lower="-3.1" upper="3.1" velocity="1.5" effort="50" />
  </joint>
  <link name="wrist_yaw_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="0.5" />
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0005" />
    </inertial>
  </link>
  <joint name="wrist_pitch" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0" />
    <parent link="wrist_yaw_link" />
    <child link="wrist_pitch_link" />
    <axis xyz="0 1 0" />
    <limit lower="-3.1" upper="3.1" velocity="1.5" effort="50" />
  </joint>
  <link name="wrist_pitch_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="0.5" />
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0005" />
    </inertial>
  </link>
  <joint name="wrist_roll" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0" />
    <parent link="wrist_pitch_link" />
    <child link="hand_base" />
    <axis xyz="1 0 0" />
    <limit lower="-3.1" upper="3.1" velocity="1.5" effort="50" />
  </joint>
  <link name="hand_base">
    <inertial>
      <origin xyz="0 0 0.01" rpy="0 0 0" />
      <mass value="0.1" />
      <inertia ixx="1.77333333e-05" ixy="0" ixz="0" iyy="1.77333333e-05" iyz="0" izz="2.88e-05" />
    </inertial>
    <visual>
      <origin xyz="0 0 0.01" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.024" length="0.02" />
      </geometry>
      <material name="wrist" />
    </visual>
  </link>
  <!-- Palm: box from the wrist (z = 0) to the knuckles, palmar face at +x. -->
  <joint name="palm_joint" type="fixed">
    <origin xyz="0 0 0" rpy="0 0 0" />
    <parent link="hand_base" />
    <child link="palm" />
  </joint>
  <link name="palm">
    <inertial>
      <origin xyz="0 0 -0.05" rpy="0 0 0" />
      <mass value="0.4" />
      <inertia ixx="0.000574166667" ixy="0" ixz="0" iyy="0.000354166667" iyz="0" izz="0.000261666667" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.05" rpy="0 0 0" />
      <geometry>
        <box size="0.025 0.085 0.1" />
      </geometry>
      <material name="palm" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.05" rpy="0 0 0" />
      <geometry>
        <box size="0.025 0.085 0.1" />
      </geometry>
    </collision>
  </link>
  <joint name="palm_sensor_joint" type="fixed">
    <origin xyz="0.013 0 -0.055" rpy="0 1.57079633 0" />
    <parent link="palm" />
    <child link="palm_sensor" />
  </joint>
  <link name="palm_sensor">
    <inertial>
      <origin xyz="0 0 -0.001" rpy="0 0 0" />
      <mass value="0.001" />
      <inertia ixx="4.08666667e-07" ixy="0" ixz="0" iyy="4.08666667e-07" iyz="0" izz="8.16666667e-07" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.001" rpy="0 0 0" />
      <geometry>
        <box size="0.07 0.07 0.002" />
      </geometry>
      <material name="pad_sensor" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.001" rpy="0 0 0" />
      <geometry>
        <box size="0.07 0.07 0.002" />
      </geometry>
    </collision>
  </link>
  <!-- Thumb, in opposition: CMC rotation about the hand axis, then three flexion joints. -->
  <joint name="thumb_cmc_abduction" type="revolute">
    <origin xyz="0.01 0.024 -0.02" rpy="0 0 -0.785398163" />
    <parent link="palm" />
    <child link="thumb_cmc" />
    <axis xyz="0 0 -1" />
    <limit lower="0" upper="1.6" velocity="2" effort="3" />
  </joint>
  <link name="thumb_cmc">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="0.01" />
      <inertia ixx="4.84e-07" ixy="0" ixz="0" iyy="4.84e-07" iyz="0" izz="4.84e-07" />
    </inertial>
  </link>
  <joint name="thumb_cmc_flexion" type="revolute">
    <origin xyz="0 0 0" rpy="0.55 0 0" />
    <parent link="thumb_cmc" />
    <child link="thumb_metacarpal" />
    <axis xyz="0 -1 0" />
    <limit lower="-0.3" upper="1" velocity="2" effort="3" />
  </joint>
  <link name="thumb_metacarpal">
    <inertial>
      <origin xyz="0 0 -0.0225" rpy="0 0 0" />
      <mass value="0.03" />
      <inertia ixx="5.97e-06" ixy="0" ixz="0" iyy="5.97e-06" iyz="0" izz="1.815e-06" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0225" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.011" length="0.045" />
      </geometry>
      <material name="skin" />
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.011" />
      </geometry>
      <material name="skin" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.0225" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.011" length="0.045" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.011" />
      </geometry>
    </collision>
  </link>
  <joint name="thumb_mcp" type="revolute">
    <origin xyz="0 0 -0.045" rpy="0 0 0" />
    <parent link="thumb_metacarpal" />
    <child link="thumb_proximal" />
    <axis xyz="0 -1 0" />
    <limit lower="0" upper="1" velocity="2" effort="1.5" />
  </joint>
  <link name="thumb_proximal">
    <inertial>
      <origin xyz="0 0 -0.016" rpy="0 0 0" />
      <mass value="0.02" />
      <inertia ixx="2.15791667e-06" ixy="0" ixz="0" iyy="2.15791667e-06" iyz="0" izz="9.025e-07" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.016" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.0095" length="0.032" />
      </geometry>
      <material name="skin" />
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.0095" />
      </geometry>
      <material name="skin" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.016" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.0095" length="0.032" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.0095" />
      </geometry>
    </collision>
  </link>
  <joint name="thumb_proximal_sensor_joint" type="fixed">
    <origin xyz="0.01 0 -0.016" rpy="0 1.57079633 0" />
    <parent link="thumb_proximal" />
    <child link="thumb_proximal_sensor" />
  </joint>
  <link name="thumb_proximal_sensor">
    <inertial>
      <origin xyz="0 0 -0.001" rpy="0 0 0" />
      <mass value="0.001" />
      <inertia ixx="1.95866667e-08" ixy="0" ixz="0" iyy="4.21466667e-08" iyz="0" izz="6.10666667e-08" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.001" rpy="0 0 0" />
      <geometry>
        <box size="0.0224 0.0152 0.002" />
      </geometry>
      <material name="pad_sensor" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.001" rpy="0 0 0" />
      <geometry>
        <box size="0.0224 0.0152 0.002" />
      </geometry>
    </collision>
  </link>
  <joint name="thumb_ip" type="revolute">
    <origin xyz="0 0 -0.032" rpy="0 0 0" />
    <parent link="thumb_proximal" />
    <child link="thumb_distal" />
    <axis xyz="0 -1 0" />
    <limit lower="0" upper="1.3" velocity="2" effort="1.5" />
  </joint>
  <link name="thumb_distal">
    <inertial>
      <origin xyz="0 0 -0.008" rpy="0 0 0" />
      <mass value="0.012" />
      <inertia ixx="5.2675e-07" ixy="0" ixz="0" iyy="5.2675e-07" iyz="0" izz="5.415e-07" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.008" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.0095" length="0.016" />
      </geometry>
      <material name="skin" />
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.0095" />
      </geometry>
      <material name="skin" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.008" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.0095" length="0.016" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.0095" />
      </geometry>
    </collision>
  </link>
  <joint name="thumb_tip_sensor_joint" type="fixed">
    <origin xyz="0 0 -0.016" rpy="0 0 0" />
    <parent link="thumb_distal" />
    <child link="thumb_tip_sensor" />
  </joint>
  <link name="thumb_tip_sensor">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="0.002" />
      <inertia ixx="8e-08" ixy="0" ixz="0" iyy="8e-08" iyz="0" izz="8e-08" />
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.01" />
      </geometry>
      <material name="tip_sensor" />
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.01" />
      </geometry>
    </collision>
  </link>
  <!-- Index finger: MCP ab/adduction (+ toward the thumb) and three flexion joints. -->
  <joint name="index_abduction" type="revolute">
    <origin xyz="0 0.0285 -0.097" rpy="0 0 0" />
    <parent link="palm" />
    <child link="index_knuckle" />
    <axis xyz="1 0 0" />
    <limit lower="-0.35" upper="0.35" velocity="2" effort="1.5" />
  </joint>
  <link name="index_knuckle">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="0.01" />
      <inertia ixx="2.89e-07" ixy="0" ixz="0" iyy="2.89e-07" iyz="0" izz="2.89e-07" />
    </inertial>
  </link>
  <joint name="index_mcp" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0" />
    <parent link="index_knuckle" />
    <child link="index_proximal" />
    <axis xyz="0 -1 0" />
    <limit lower="-0.2" upper="1.6" velocity="2" effort="1.5" />
  </joint>
  <link name="index_proximal">
    <inertial>
      <origin xyz="0 0 -0.02" rpy="0 0 0" />
      <mass value="0.025" />
      <inertia ixx="3.78489583e-06" ixy="0" ixz="0" iyy="3.78489583e-06" iyz="0" izz="9.03125e-07" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.02" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.0085" length="0.04" />
      </geometry>
      <material name="skin" />
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.0085" />
      </geometry>
      <material name="skin" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.02" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.0085" length="0.04" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.0085" />
      </geometry>
    </collision>
  </link>
  <joint name="index_proximal_sensor_joint" type="fixed">
    <origin xyz="0.009 0 -0.02" rpy="0 1.57079633 0" />
    <parent link="index_proximal" />
    <child link="index_proximal_sensor" />
  </joint>
  <link name="index_proximal_sensor">
    <inertial>
      <origin xyz="0 0 -0.001" rpy="0 0 0" />
      <mass value="0.001" />
      <inertia ixx="1.57466667e-08" ixy="0" ixz="0" iyy="6.56666667e-08" iyz="0" izz="8.07466667e-08" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.001" rpy="0 0 0" />
      <geometry>
        <box size="0.028 0.0136 0.002" />
      </geometry>
      <material name="pad_sensor" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.001" rpy="0 0 0" />
      <geometry>
        <box size="0.028 0.0136 0.002" />
      </geometry>
    </collision>
  </link>
  <joint name="index_pip" type="revolute">
    <origin xyz="0 0 -0.04" rpy="0 0 0" />
    <parent link="index_proximal" />
    <child link="index_middle" />
    <axis xyz="0 -1 0" />
    <limit lower="0" upper="1.75" velocity="2" effort="1.5" />
  </joint>
  <link name="index_middle">
    <inertial>
      <origin xyz="0 0 -0.0115" rpy="0 0 0" />
      <mass value="0.015" />
      <inertia ixx="9.321875e-07" ixy="0" ixz="0" iyy="9.321875e-07" iyz="0" izz="5.41875e-07" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0115" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.0085" length="0.023" />
      </geometry>
      <material name="skin" />
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.0085" />
      </geometry>
      <material name="skin" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.0115" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.0085" length="0.023" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.0085" />
      </geometry>
    </collision>
  </link>
  <joint name="index_middle_sensor_joint" type="fixed">
    <origin xyz="0.009 0 -0.0115" rpy="0 1.57079633 0" />
    <parent link="index_middle" />
    <child link="index_middle_sensor" />
  </joint>
  <link name="index_middle_sensor">
    <inertial>
      <origin xyz="0 0 -0.001" rpy="0 0 0" />
      <mass value="0.001" />
      <inertia ixx="1.57466667e-08" ixy="0" ixz="0" iyy="2.19341667e-08" iyz="0" izz="3.70141667e-08" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.001" rpy="0 0 0" />
      <geometry>
        <box size="0.0161 0.0136 0.002" />
      </geometry>
      <material name="pad_sensor" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.001" rpy="0 0 0" />
      <geometry>
        <box size="0.0161 0.0136 0.002" />
      </geometry>
    </collision>
  </link>
  <joint name="index_dip" type="revolute">
    <origin xyz="0 0 -0.023" rpy="0 0 0" />
    <parent link="index_middle" />
    <child link="index_distal" />
    <axis xyz="0 -1 0" />
    <limit lower="0" upper="1.4" velocity="2" effort="1.5" />
  </joint>
  <link name="index_distal">
    <inertial>
      <origin xyz="0 0 -0.0045" rpy="0 0 0" />
      <mass value="0.01" />
      <inertia ixx="2.48125e-07" ixy="0" ixz="0" iyy="2.48125e-07" iyz="0" izz="3.6125e-07" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0045" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.0085" length="0.009" />
      </geometry>
      <material name="skin" />
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.0085" />
      </geometry>
      <material name="skin" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.0045" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.0085" length="0.009" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.0085" />
      </geometry>
    </collision>
  </link>
  <joint name="index_tip_sensor_joint" type="fixed">
    <origin xyz="0 0 -0.009" rpy="0 0 0" />
    <parent link="index_distal" />
    <child link="index_tip_sensor" />
  </joint>
  <link name="index_tip_sensor">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="0.002" />
      <inertia ixx="6.48e-08" ixy="0" ixz="0" iyy="6.48e-08" iyz="0" izz="6.48e-08" />
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.009" />
      </geometry>
      <material name="tip_sensor" />
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.009" />
      </geometry>
    </collision>
  </link>
  <!-- Middle finger: MCP ab/adduction (+ toward the thumb) and three flexion joints. -->
  <joint name="middle_abduction" type="revolute">
    <origin xyz="0 0.0095 -0.1" rpy="0 0 0" />
    <parent link="palm" />
    <child link="middle_knuckle" />
    <axis xyz="1 0 0" />
    <limit lower="-0.35" upper="0.35" velocity="2" effort="1.5" />
  </joint>
  <link name="middle_knuckle">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="0.01" />
      <inertia ixx="2.89e-07" ixy="0" ixz="0" iyy="2.89e-07" iyz="0" izz="2.89e-07" />
    </inertial>
  </link>
  <joint name="middle_mcp" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0" />
    <parent link="middle_knuckle" />
    <child link="middle_proximal" />
    <axis xyz="0 -1 0" />
    <limit lower="-0.2" upper="1.6" velocity="2" effort="1.5" />
  </joint>
  <link name="middle_proximal">
    <inertial>
      <origin xyz="0 0 -0.0225" rpy="0 0 0" />
      <mass value="0.025" />
      <inertia ixx="4.6703125e-06" ixy="0" ixz="0" iyy="4.6703125e-06" iyz="0" izz="9.03125e-07" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0225" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.0085" length="0.045" />
      </geometry>
      <material name="skin" />
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.0085" />
      </geometry>
      <material name="skin" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.0225" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.0085" length="0.045" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.0085" />
      </geometry>
    </collision>
  </link>
  <joint name="middle_proximal_sensor_joint" type="fixed">
    <origin xyz="0.009 0 -0.0225" rpy="0 1.57079633 0" />
    <parent link="middle_proximal" />
    <child link="middle_proximal_sensor" />
  </joint>
  <link name="middle_proximal_sensor">
    <inertial>
      <origin xyz="0 0 -0.001" rpy="0 0 0" />
      <mass value="0.001" />
      <inertia ixx="1.57466667e-08" ixy="0" ixz="0" iyy="8.30208333e-08" iyz="0" izz="9.81008333e-08" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.001" rpy="0 0 0" />
      <geometry>
        <box size="0.0315 0.0136 0.002" />
      </geometry>
      <material name="pad_sensor" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.001" rpy="0 0 0" />
      <geometry>
        <box size="0.0315 0.0136 0.002" />
      </geometry>
    </collision>
  </link>
  <joint name="middle_pip" type="revolute">
    <origin xyz="0 0 -0.045" rpy="0 0 0" />
    <parent link="middle_proximal" />
    <child link="middle_middle" />
    <axis xyz="0 -1 0" />
    <limit lower="0" upper="1.75" velocity="2" effort="1.5" />
  </joint>
  <link name="middle_middle">
    <inertial>
      <origin xyz="0 0 -0.0135" rpy="0 0 0" />
      <mass value="0.015" />
      <inertia ixx="1.1821875e-06" ixy="0" ixz="0" iyy="1.1821875e-06" iyz="0" izz="5.41875e-07" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0135" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.0085" length="0.027" />
      </geometry>
      <material name="skin" />
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.0085" />
      </geometry>
      <material name="skin" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.0135" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.0085" length="0.027" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.0085" />
      </geometry>
    </collision>
  </link>
  <joint name="middle_middle_sensor_joint" type="fixed">
    <origin xyz="0.009 0 -0.0135" rpy="0 1.57079633 0" />
    <parent link="middle_middle" />
    <child link="middle_middle_sensor" />
  </joint>
  <link name="middle_middle_sensor">
    <inertial>
      <origin xyz="0 0 -0.001" rpy="0 0 0" />
      <mass value="0.001" />
      <inertia ixx="1.57466667e-08" ixy="0" ixz="0" iyy="3.01008333e-08" iyz="0" izz="4.51808333e-08" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.001" rpy="0 0 0" />
      <geometry>
        <box size="0.0189 0.0136 0.002" />
      </geometry>
      <material name="pad_sensor" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.001" rpy="0 0 0" />
      <geometry>
        <box size="0.0189 0.0136 0.002" />
      </geometry>
    </collision>
  </link>
  <joint name="middle_dip" type="revolute">
    <origin xyz="0 0 -0.027" rpy="0 0 0" />
    <parent link="middle_middle" />
    <child link="middle_distal" />
    <axis xyz="0 -1 0" />
    <limit lower="0" upper="1.4" velocity="2" effort="1.5" />
  </joint>
  <link name="middle_distal">
    <inertial>
      <origin xyz="0 0 -0.0055" rpy="0 0 0" />
      <mass value="0.01" />
      <inertia ixx="2.81458333e-07" ixy="0" ixz="0" iyy="2.81458333e-07" iyz="0" izz="3.6125e-07" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0055" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.0085" length="0.011" />
      </geometry>
      <material name="skin" />
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.0085" />
      </geometry>
      <material name="skin" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.0055" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.0085" length="0.011" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.0085" />
      </geometry>
    </collision>
  </link>
  <joint name="middle_tip_sensor_joint" type="fixed">
    <origin xyz="0 0 -0.011" rpy="0 0 0" />
    <parent link="middle_distal" />
    <child link="middle_tip_sensor" />
  </joint>
  <link name="middle_tip_sensor">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="0.002" />
      <inertia ixx="6.48e-08" ixy="0" ixz="0" iyy="6.48e-08" iyz="0" izz="6.48e-08" />
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.009" />
      </geometry>
      <material name="tip_sensor" />
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.009" />
      </geometry>
    </collision>
  </link>
  <!-- Ring finger: MCP ab/adduction (+ toward the thumb) and three flexion joints. -->
  <joint name="ring_abduction" type="revolute">
    <origin xyz="0 -0.0095 -0.097" rpy="0 0 0" />
    <parent link="palm" />
    <child link="ring_knuckle" />
    <axis xyz="1 0 0" />
    <limit lower="-0.35" upper="0.35" velocity="2" effort="1.5" />
  </joint>
  <link name="ring_knuckle">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="0.01" />
      <inertia ixx="2.89e-07" ixy="0" ixz="0" iyy="2.89e-07" iyz="0" izz="2.89e-07" />
    </inertial>
  </link>
  <joint name="ring_mcp" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0" />
    <parent link="ring_knuckle" />
    <child link="ring_proximal" />
    <axis xyz="0 -1 0" />
    <limit lower="-0.2" upper="1.6" velocity="2" effort="1.5" />
  </joint>
  <link name="ring_proximal">
    <inertial>
      <origin xyz="0 0 -0.021" rpy="0 0 0" />
      <mass value="0.025" />
      <inertia ixx="4.1265625e-06" ixy="0" ixz="0" iyy="4.1265625e-06" iyz="0" izz="9.03125e-07" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.021" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.0085" length="0.042" />
      </geometry>
      <material name="skin" />
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.0085" />
      </geometry>
      <material name="skin" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.021" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.0085" length="0.042" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.0085" />
      </geometry>
    </collision>
  </link>
  <joint name="ring_proximal_sensor_joint" type="fixed">
    <origin xyz="0.009 0 -0.021" rpy="0 1.57079633 0" />
    <parent link="ring_proximal" />
    <child link="ring_proximal_sensor" />
  </joint>
  <link name="ring_proximal_sensor">
    <inertial>
      <origin xyz="0 0 -0.001" rpy="0 0 0" />
      <mass value="0.001" />
      <inertia ixx="1.57466667e-08" ixy="0" ixz="0" iyy="7.23633333e-08" iyz="0" izz="8.74433333e-08" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.001" rpy="0 0 0" />
      <geometry>
        <box size="0.0294 0.0136 0.002" />
      </geometry>
      <material name="pad_sensor" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.001" rpy="0 0 0" />
      <geometry>
        <box size="0.0294 0.0136 0.002" />
      </geometry>
    </collision>
  </link>
  <joint name="ring_pip" type="revolute">
    <origin xyz="0 0 -0.042" rpy="0 0 0" />
    <parent link="ring_proximal" />
    <child link="ring_middle" />
    <axis xyz="0 -1 0" />
    <limit lower="0" upper="1.75" velocity="2" effort="1.5" />
  </joint>
  <link name="ring_middle">
    <inertial>
      <origin xyz="0 0 -0.013" rpy="0 0 0" />
      <mass value="0.015" />
      <inertia ixx="1.1159375e-06" ixy="0" ixz="0" iyy="1.1159375e-06" iyz="0" izz="5.41875e-07" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.013" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.0085" length="0.026" />
      </geometry>
      <material name="skin" />
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.0085" />
      </geometry>
      <material name="skin" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.013" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.0085" length="0.026" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.0085" />
      </geometry>
    </collision>
  </link>
  <joint name="ring_middle_sensor_joint" type="fixed">
    <origin xyz="0.009 0 -0.013" rpy="0 1.57079633 0" />
    <parent link="ring_middle" />
    <child link="ring_middle_sensor" />
  </joint>
  <link name="ring_middle_sensor">
    <inertial>
      <origin xyz="0 0 -0.001" rpy="0 0 0" />
      <mass value="0.001" />
      <inertia ixx="1.57466667e-08" ixy="0" ixz="0" iyy="2.79366667e-08" iyz="0" izz="4.30166667e-08" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.001" rpy="0 0 0" />
      <geometry>
        <box size="0.0182 0.0136 0.002" />
      </geometry>
      <material name="pad_sensor" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.001" rpy="0 0 0" />
      <geometry>
        <box size="0.0182 0.0136 0.002" />
      </geometry>
    </collision>
  </link>
  <joint name="ring_dip" type="revolute">
    <origin xyz="0 0 -0.026" rpy="0 0 0" />
    <parent link="ring_middle" />
    <child link="ring_distal" />
    <axis xyz="0 -1 0" />
    <limit lower="0" upper="1.4" velocity="2" effort="1.5" />
  </joint>
  <link name="ring_distal">
    <inertial>
      <origin xyz="0 0 -0.005" rpy="0 0 0" />
      <mass value="0.01" />
      <inertia ixx="2.63958333e-07" ixy="0" ixz="0" iyy="2.63958333e-07" iyz="0" izz="3.6125e-07" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.005" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.0085" length="0.01" />
      </geometry>
      <material name="skin" />
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.0085" />
      </geometry>
      <material name="skin" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.005" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.0085" length="0.01" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.0085" />
      </geometry>
    </collision>
  </link>
  <joint name="ring_tip_sensor_joint" type="fixed">
    <origin xyz="0 0 -0.01" rpy="0 0 0" />
    <parent link="ring_distal" />
    <child link="ring_tip_sensor" />
  </joint>
  <link name="ring_tip_sensor">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="0.002" />
      <inertia ixx="6.48e-08" ixy="0" ixz="0" iyy="6.48e-08" iyz="0" izz="6.48e-08" />
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.009" />
      </geometry>
      <material name="tip_sensor" />
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.009" />
      </geometry>
    </collision>
  </link>
  <!-- Little finger: MCP ab/adduction (+ toward the thumb) and three flexion joints. -->
  <joint name="little_abduction" type="revolute">
    <origin xyz="0 -0.0285 -0.089" rpy="0 0 0" />
    <parent link="palm" />
    <child link="little_knuckle" />
    <axis xyz="1 0 0" />
    <limit lower="-0.35" upper="0.35" velocity="2" effort="1.5" />
  </joint>
  <link name="little_knuckle">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="0.01" />
      <inertia ixx="2.56e-07" ixy="0" ixz="0" iyy="2.56e-07" iyz="0" izz="2.56e-07" />
    </inertial>
  </link>
  <joint name="little_mcp" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0" />
    <parent link="little_knuckle" />
    <child link="little_proximal" />
    <axis xyz="0 -1 0" />
    <limit lower="-0.2" upper="1.6" velocity="2" effort="1.5" />
  </joint>
  <link name="little_proximal">
    <inertial>
      <origin xyz="0 0 -0.0165" rpy="0 0 0" />
      <mass value="0.025" />
      <inertia ixx="2.66875e-06" ixy="0" ixz="0" iyy="2.66875e-06" iyz="0" izz="8e-07" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0165" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.008" length="0.033" />
      </geometry>
      <material name="skin" />
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.008" />
      </geometry>
      <material name="skin" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.0165" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.008" length="0.033" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.008" />
      </geometry>
    </collision>
  </link>
  <joint name="little_proximal_sensor_joint" type="fixed">
    <origin xyz="0.0085 0 -0.0165" rpy="0 1.57079633 0" />
    <parent link="little_proximal" />
    <child link="little_proximal_sensor" />
  </joint>
  <link name="little_proximal_sensor">
    <inertial>
      <origin xyz="0 0 -0.001" rpy="0 0 0" />
      <mass value="0.001" />
      <inertia ixx="1.39866667e-08" ixy="0" ixz="0" iyy="4.48008333e-08" iyz="0" izz="5.81208333e-08" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.001" rpy="0 0 0" />
      <geometry>
        <box size="0.0231 0.0128 0.002" />
      </geometry>
      <material name="pad_sensor" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.001" rpy="0 0 0" />
      <geometry>
        <box size="0.0231 0.0128 0.002" />
      </geometry>
    </collision>
  </link>
  <joint name="little_pip" type="revolute">
    <origin xyz="0 0 -0.033" rpy="0 0 0" />
    <parent link="little_proximal" />
    <child link="little_middle" />
    <axis xyz="0 -1 0" />
    <limit lower="0" upper="1.75" velocity="2" effort="1.5" />
  </joint>
  <link name="little_middle">
    <inertial>
      <origin xyz="0 0 -0.0095" rpy="0 0 0" />
      <mass value="0.015" />
      <inertia ixx="6.9125e-07" ixy="0" ixz="0" iyy="6.9125e-07" iyz="0" izz="4.8e-07" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0095" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.008" length="0.019" />
      </geometry>
      <material name="skin" />
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.008" />
      </geometry>
      <material name="skin" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.0095" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.008" length="0.019" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.008" />
      </geometry>
    </collision>
  </link>
  <joint name="little_middle_sensor_joint" type="fixed">
    <origin xyz="0.0085 0 -0.0095" rpy="0 1.57079633 0" />
    <parent link="little_middle" />
    <child link="little_middle_sensor" />
  </joint>
  <link name="little_middle_sensor">
    <inertial>
      <origin xyz="0 0 -0.001" rpy="0 0 0" />
      <mass value="0.001" />
      <inertia ixx="1.39866667e-08" ixy="0" ixz="0" iyy="1.50741667e-08" iyz="0" izz="2.83941667e-08" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.001" rpy="0 0 0" />
      <geometry>
        <box size="0.0133 0.0128 0.002" />
      </geometry>
      <material name="pad_sensor" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.001" rpy="0 0 0" />
      <geometry>
        <box size="0.0133 0.0128 0.002" />
      </geometry>
    </collision>
  </link>
  <joint name="little_dip" type="revolute">
    <origin xyz="0 0 -0.019" rpy="0 0 0" />
    <parent link="little_middle" />
    <child link="little_distal" />
    <axis xyz="0 -1 0" />
    <limit lower="0" upper="1.4" velocity="2" effort="1.5" />
  </joint>
  <link name="little_distal">
    <inertial>
      <origin xyz="0 0 -0.00425" rpy="0 0 0" />
      <mass value="0.01" />
      <inertia ixx="2.20208333e-07" ixy="0" ixz="0" iyy="2.20208333e-07" iyz="0" izz="3.2e-07" />
    </inertial>
    <visual>
      <origin xyz="0 0 -0.00425" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.008" length="0.0085" />
      </geometry>
      <material name="skin" />
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.008" />
      </geometry>
      <material name="skin" />
    </visual>
    <collision>
      <origin xyz="0 0 -0.00425" rpy="0 0 0" />
      <geometry>
        <cylinder radius="0.008" length="0.0085" />
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.008" />
      </geometry>
    </collision>
  </link>
  <joint name="little_tip_sensor_joint" type="fixed">
    <origin xyz="0 0 -0.0085" rpy="0 0 0" />
    <parent link="little_distal" />
    <child link="little_tip_sensor" />
  </joint>
  <link name="little_tip_sensor">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="0.002" />
      <inertia ixx="5.78e-08" ixy="0" ixz="0" iyy="5.78e-08" iyz="0" izz="5.78e-08" />
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.0085" />
      </geometry>
      <material name="tip_sensor" />
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <geometry>
        <sphere radius="0.0085" />
      </geometry>
    </collision>
  </link>
  <!-- Tactile skins: the surfaces of these links are sensed too (tactex sensor model). -->
  <tactile_skin link="palm" />
  <tactile_skin link="thumb_metacarpal" />
  <tactile_skin link="thumb_proximal" />
  <tactile_skin link="thumb_distal" />
  <tactile_skin link="index_proximal" />
  <tactile_skin link="index_middle" />
  <tactile_skin link="index_distal" />
  <tactile_skin link="middle_proximal" />
  <tactile_skin link="middle_middle" />
  <tactile_skin link="middle_distal" />
  <tactile_skin link="ring_proximal" />
  <tactile_skin link="ring_middle" />
  <tactile_skin link="ring_distal" />
  <tactile_skin link="little_proximal" />
  <tactile_skin link="little_middle" />
  <tactile_skin link="little_distal" />
</robot>
