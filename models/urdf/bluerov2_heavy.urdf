<?xml version="1.0"?>
<!--
  BlueROV2 Heavy, with the figures of von Benzon et al. (2022), "An open-source benchmark
  simulator: control of a BlueROV2 underwater robot", J. Mar. Sci. Eng. 10(12), 1898.
  ROS convention (x forward, y left, z up), SI units; base_link origin at the centre of mass.
  Hydrodynamic block in UUV Simulator's format (SNAME axes; these are diagonal, so the same
  in both), damping written negative.
  Thrusters: eight T200, +-30 N. Positions give the lever arms of von Benzon et al.'s thruster
  configuration matrix (horizontal (+-0.156, +-0.111) m at +-45 deg, vertical (+-0.12, +-0.218) m);
  their heights (0, at the CoM) and the 0.05 s time constant are our assumptions.
-->
<robot name="bluerov2_heavy">
  <material name="yellow"><color rgba="0.95 0.75 0.10 0.55"/></material>
  <material name="grey"><color rgba="0.55 0.55 0.58 1.0"/></material>
  <material name="dark"><color rgba="0.15 0.15 0.17 1.0"/></material>
  <material name="orange"><color rgba="0.95 0.45 0.10 1.0"/></material>
  <material name="blue"><color rgba="0.20 0.40 0.75 0.6"/></material>
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="13.5"/>
      <inertia ixx="0.26" ixy="0" ixz="0" iyy="0.23" iyz="0" izz="0.37"/>
    </inertial>
    <!-- envelope of the Heavy frame, 457 x 571 x 254 mm (Blue Robotics) -->
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.457 0.571 0.254"/>
      </geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.457 0.571 0.254"/>
      </geometry>
    </collision>
  </link>

  <!-- arms hang from here: front, bottom of the frame (our choice) -->
  <link name="arm_mount"/>
  <joint name="arm_mount_joint" type="fixed">
    <parent link="base_link"/>
    <child link="arm_mount"/>
    <origin xyz="0.22 0 -0.1" rpy="0 0 0"/>
  </joint>

  <link name="thruster_0">
    <!-- massless; +x is the thrust direction; visual only (no collision, so no derived hydrodynamics) -->
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.045" length="0.1"/>
      </geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="thruster_0_joint" type="fixed">
    <parent link="base_link"/>
    <child link="thruster_0"/>
    <origin xyz="0.156 -0.111 0" rpy="0 0 0.7853981634"/>
  </joint>
  <link name="thruster_1">
    <!-- massless; +x is the thrust direction; visual only (no collision, so no derived hydrodynamics) -->
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.045" length="0.1"/>
      </geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="thruster_1_joint" type="fixed">
    <parent link="base_link"/>
    <child link="thruster_1"/>
    <origin xyz="0.156 0.111 0" rpy="0 0 -0.7853981634"/>
  </joint>
  <link name="thruster_2">
    <!-- massless; +x is the thrust direction; visual only (no collision, so no derived hydrodynamics) -->
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.045" length="0.1"/>
      </geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="thruster_2_joint" type="fixed">
    <parent link="base_link"/>
    <child link="thruster_2"/>
    <origin xyz="-0.156 -0.111 0" rpy="0 0 2.35619449"/>
  </joint>
  <link name="thruster_3">
    <!-- massless; +x is the thrust direction; visual only (no collision, so no derived hydrodynamics) -->
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.045" length="0.1"/>
      </geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="thruster_3_joint" type="fixed">
    <parent link="base_link"/>
    <child link="thruster_3"/>
    <origin xyz="-0.156 0.111 0" rpy="0 0 -2.35619449"/>
  </joint>
  <link name="thruster_4">
    <!-- massless; +x is the thrust direction; visual only (no collision, so no derived hydrodynamics) -->
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.045" length="0.1"/>
      </geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="thruster_4_joint" type="fixed">
    <parent link="base_link"/>
    <child link="thruster_4"/>
    <origin xyz="0.12 0.218 0" rpy="0 -1.570796327 0"/>
  </joint>
  <link name="thruster_5">
    <!-- massless; +x is the thrust direction; visual only (no collision, so no derived hydrodynamics) -->
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.045" length="0.1"/>
      </geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="thruster_5_joint" type="fixed">
    <parent link="base_link"/>
    <child link="thruster_5"/>
    <origin xyz="-0.12 0.218 0" rpy="0 -1.570796327 0"/>
  </joint>
  <link name="thruster_6">
    <!-- massless; +x is the thrust direction; visual only (no collision, so no derived hydrodynamics) -->
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.045" length="0.1"/>
      </geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="thruster_6_joint" type="fixed">
    <parent link="base_link"/>
    <child link="thruster_6"/>
    <origin xyz="0.12 -0.218 0" rpy="0 -1.570796327 0"/>
  </joint>
  <link name="thruster_7">
    <!-- massless; +x is the thrust direction; visual only (no collision, so no derived hydrodynamics) -->
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.045" length="0.1"/>
      </geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="thruster_7_joint" type="fixed">
    <parent link="base_link"/>
    <child link="thruster_7"/>
    <origin xyz="-0.12 -0.218 0" rpy="0 -1.570796327 0"/>
  </joint>

  <gazebo>
    <plugin name="uuv_plugin" filename="libuuv_underwater_object_ros_plugin.so">
      <fluid_density>1028.0</fluid_density>
      <!-- von Benzon et al. (2022): volume 0.0134 m^3, CB 0.01 m above the CoM, added mass, damping -->
      <link name="base_link">
        <neutrally_buoyant>0</neutrally_buoyant>
        <volume>0.0134</volume>
        <center_of_buoyancy>0 0 0.01</center_of_buoyancy>
        <hydrodynamic_model>
          <type>fossen</type>
          <added_mass>
            6.36  0  0  0  0  0
            0  7.12  0  0  0  0
            0  0  18.69  0  0  0
            0  0  0  0.189  0  0
            0  0  0  0  0.135  0
            0  0  0  0  0  0.222
          </added_mass>
          <linear_damping>-13.7  0  -33  0  -0.8  0</linear_damping>
          <quadratic_damping>-141  -217  -190  -1.19  -0.47  -1.5</quadratic_damping>
        </hydrodynamic_model>
      </link>
    </plugin>
  </gazebo>
  <gazebo>
    <!-- T200 +-30 N (von Benzon et al. 2022); time constant 0.05 s is our assumption -->
    <plugin name="urvm_thrusters" filename="urvm_thrusters">
      <thruster link="thruster_0" max_thrust="30" min_thrust="-30" time_constant="0.05"/>
      <thruster link="thruster_1" max_thrust="30" min_thrust="-30" time_constant="0.05"/>
      <thruster link="thruster_2" max_thrust="30" min_thrust="-30" time_constant="0.05"/>
      <thruster link="thruster_3" max_thrust="30" min_thrust="-30" time_constant="0.05"/>
      <thruster link="thruster_4" max_thrust="30" min_thrust="-30" time_constant="0.05"/>
      <thruster link="thruster_5" max_thrust="30" min_thrust="-30" time_constant="0.05"/>
      <thruster link="thruster_6" max_thrust="30" min_thrust="-30" time_constant="0.05"/>
      <thruster link="thruster_7" max_thrust="30" min_thrust="-30" time_constant="0.05"/>
    </plugin>
  </gazebo>
</robot>
