<?xml version="1.0"?>
<!--
  An Oberon7-class work-class arm: six revolute joints (azimuth, shoulder pitch, elbow pitch,
  forearm roll, wrist pitch, wrist roll) and a fixed gripper. Totals as UUV Simulator's
  Oberon7 (uuv_manipulators/oberon7): about 54 kg and 0.0156 m^3; link lengths 0.55, 0.24,
  0.32, 0.19 m. The split of mass and volume between links and the shapes are our own.
  ROS convention, SI units. At q = 0 the arm points forward (+x) from below its base.
  There are NO hydrodynamic blocks: urvm derives every link's coefficients and volume from its
  collision primitive (strip theory for the cylinders, the box rule for the gripper). The
  primitives are sized so that their volumes add up to 0.0156 m^3.
-->
<robot name="oberon7_class">
  <material name="yellow"><color rgba="0.95 0.75 0.10 0.55"/></material>
  <material name="grey"><color rgba="0.55 0.55 0.58 1.0"/></material>
  <material name="dark"><color rgba="0.15 0.15 0.17 1.0"/></material>
  <material name="orange"><color rgba="0.95 0.45 0.10 1.0"/></material>
  <material name="blue"><color rgba="0.20 0.40 0.75 0.6"/></material>
  <link name="arm_base">
    <inertial>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <mass value="10"/>
      <inertia ixx="0.04924883" ixy="0" ixz="0" iyy="0.04924883" iyz="0" izz="0.03183099"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.07978846" length="0.2"/>
      </geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.1" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.07978846" length="0.2"/>
      </geometry>
    </collision>
  </link>
  <link name="shoulder">
    <inertial>
      <origin xyz="0 0 -0.075" rpy="0 0 0"/>
      <mass value="8"/>
      <inertia ixx="0.02433709" ixy="0" ixz="0" iyy="0.02433709" iyz="0" izz="0.01867418"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.075" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.06832675" length="0.15"/>
      </geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.075" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.06832675" length="0.15"/>
      </geometry>
    </collision>
  </link>
  <link name="upper_arm">
    <inertial>
      <origin xyz="0.275 0 0" rpy="0 0 0"/>
      <mass value="13"/>
      <inertia ixx="0.01429501" ixy="0" ixz="0" iyy="0.3348558" iyz="0" izz="0.3348558"/>
    </inertial>
    <visual>
      <origin xyz="0.275 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.04689597" length="0.55"/>
      </geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.275 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.04689597" length="0.55"/>
      </geometry>
    </collision>
  </link>
  <link name="elbow">
    <inertial>
      <origin xyz="0.12 0 0" rpy="0 0 0"/>
      <mass value="6"/>
      <inertia ixx="0.00596831" ixy="0" ixz="0" iyy="0.03178416" iyz="0" izz="0.03178416"/>
    </inertial>
    <visual>
      <origin xyz="0.12 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.0446031" length="0.24"/>
      </geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.12 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.0446031" length="0.24"/>
      </geometry>
    </collision>
  </link>
  <link name="forearm">
    <inertial>
      <origin xyz="0.16 0 0" rpy="0 0 0"/>
      <mass value="7.5"/>
      <inertia ixx="0.007460388" ixy="0" ixz="0" iyy="0.06773019" iyz="0" izz="0.06773019"/>
    </inertial>
    <visual>
      <origin xyz="0.16 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.0446031" length="0.32"/>
      </geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.16 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.0446031" length="0.32"/>
      </geometry>
    </collision>
  </link>
  <link name="wrist">
    <inertial>
      <origin xyz="0.095 0 0" rpy="0 0 0"/>
      <mass value="4.5"/>
      <inertia ixx="0.003769459" ixy="0" ixz="0" iyy="0.01542223" iyz="0" izz="0.01542223"/>
    </inertial>
    <visual>
      <origin xyz="0.095 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.04093061" length="0.19"/>
      </geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.095 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.04093061" length="0.19"/>
      </geometry>
    </collision>
  </link>
  <link name="hand">
    <inertial>
      <origin xyz="0.05 0 0" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.002387324" ixy="0" ixz="0" iyy="0.003276995" iyz="0" izz="0.003276995"/>
    </inertial>
    <visual>
      <origin xyz="0.05 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.04370194" length="0.1"/>
      </geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.05 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.04370194" length="0.1"/>
      </geometry>
    </collision>
  </link>
  <link name="gripper">
    <inertial>
      <origin xyz="0.075 0 0" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.001393004" ixy="0" ixz="0" iyy="0.005330504" iyz="0" izz="0.0054375"/>
    </inertial>
    <visual>
      <origin xyz="0.075 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.15 0.06 0.05555556"/>
      </geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0.075 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.15 0.06 0.05555556"/>
      </geometry>
    </collision>
  </link>
  <!-- azimuth (yaw) -->
  <joint name="azimuth" type="revolute">
    <parent link="arm_base"/>
    <child link="shoulder"/>
    <origin xyz="0 0 -0.2" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="500" velocity="1.5"/>
  </joint>
  <!-- shoulder pitch -->
  <joint name="shoulder_pitch" type="revolute">
    <parent link="shoulder"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 -0.15" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.7" upper="1.7" effort="500" velocity="1.5"/>
  </joint>
  <!-- elbow pitch -->
  <joint name="elbow_pitch" type="revolute">
    <parent link="upper_arm"/>
    <child link="elbow"/>
    <origin xyz="0.55 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="2.6" effort="500" velocity="1.5"/>
  </joint>
  <!-- forearm roll -->
  <joint name="forearm_roll" type="revolute">
    <parent link="elbow"/>
    <child link="forearm"/>
    <origin xyz="0.24 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="500" velocity="1.5"/>
  </joint>
  <!-- wrist pitch -->
  <joint name="wrist_pitch" type="revolute">
    <parent link="forearm"/>
    <child link="wrist"/>
    <origin xyz="0.32 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="500" velocity="1.5"/>
  </joint>
  <!-- wrist roll -->
  <joint name="wrist_roll" type="revolute">
    <parent link="wrist"/>
    <child link="hand"/>
    <origin xyz="0.19 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="500" velocity="1.5"/>
  </joint>
  <joint name="gripper_fixed" type="fixed">
    <parent link="hand"/>
    <child link="gripper"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
  </joint>
</robot>
