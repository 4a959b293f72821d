<?xml version="1.0"?>
<!--
  Work-class ROV: the SF 30k ROV figures (Berg 2012) as published in UUV Simulator's RexROV
  description (uuv_descriptions/urdf/rexrov_base.xacro, rexrov_actuators.xacro, Apache-2.0).
  ROS convention: x forward, y left, z up, SI units. The base_link origin is the centre of
  mass. The hydrodynamic block is in UUV Simulator's format: its 6x6 coefficients are in the
  SNAME body convention (x forward, y starboard, z down), damping written negative.
  See docs/models.md for sources and assumptions.
-->
<robot name="workclass_rov">
  <material name="yellow"><color rgba="0.95 0.75 0.10 0.55"/></material>
  <material name="grey"><color rgba="0.55 0.55 0.58 1.0"/></material>
  <material name="dark"><color rgba="0.15 0.15 0.17 1.0"/></material>
  <material name="orange"><color rgba="0.95 0.45 0.10 1.0"/></material>
  <material name="blue"><color rgba="0.20 0.40 0.75 0.6"/></material>
  <link name="base_link">
    <!-- Berg (2012) / RexROV: mass 1862.87 kg, inertia about the CoM in base_link axes -->
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1862.87"/>
      <inertia ixx="525.39" ixy="1.44" ixz="33.41" iyy="794.2" iyz="2.6" izz="691.23"/>
    </inertial>
    <!-- frame envelope 2.6 x 1.5 x 1.6 m (our assumption; the RexROV mesh is not used) -->
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="2.6 1.5 1.6"/>
      </geometry>
      <material name="yellow"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="2.6 1.5 1.6"/>
      </geometry>
    </collision>
  </link>

  <!-- arms hang from here: front, bottom of the frame (our choice) -->
  <link name="arm_mount"/>
  <joint name="arm_mount_joint" type="fixed">
    <parent link="base_link"/>
    <child link="arm_mount"/>
    <origin xyz="1.2 0 -0.6" rpy="0 0 0"/>
  </joint>

  <!-- eight thrusters at the RexROV positions and orientations (rexrov_actuators.xacro) -->
  <link name="thruster_0">
    <!-- massless; +x is the thrust direction; visual only (no collision, so no derived hydrodynamics) -->
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.1" length="0.2"/>
      </geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="thruster_0_joint" type="fixed">
    <parent link="base_link"/>
    <child link="thruster_0"/>
    <origin xyz="-0.890895 0.334385 0.528822" rpy="0 -1.300793892 -0.928689695"/>
  </joint>
  <link name="thruster_1">
    <!-- massless; +x is the thrust direction; visual only (no collision, so no derived hydrodynamics) -->
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.1" length="0.2"/>
      </geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="thruster_1_joint" type="fixed">
    <parent link="base_link"/>
    <child link="thruster_1"/>
    <origin xyz="-0.890895 -0.334385 0.528822" rpy="0 -1.300793892 0.928689695"/>
  </joint>
  <link name="thruster_2">
    <!-- massless; +x is the thrust direction; visual only (no collision, so no derived hydrodynamics) -->
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.1" length="0.2"/>
      </geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="thruster_2_joint" type="fixed">
    <parent link="base_link"/>
    <child link="thruster_2"/>
    <origin xyz="0.890895 0.334385 0.528822" rpy="0 -1.840798762 0.928689695"/>
  </joint>
  <link name="thruster_3">
    <!-- massless; +x is the thrust direction; visual only (no collision, so no derived hydrodynamics) -->
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.1" length="0.2"/>
      </geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="thruster_3_joint" type="fixed">
    <parent link="base_link"/>
    <child link="thruster_3"/>
    <origin xyz="0.890895 -0.334385 0.528822" rpy="0 -1.840798762 -0.928689695"/>
  </joint>
  <link name="thruster_4">
    <!-- massless; +x is the thrust direction; visual only (no collision, so no derived hydrodynamics) -->
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.1" length="0.2"/>
      </geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="thruster_4_joint" type="fixed">
    <parent link="base_link"/>
    <child link="thruster_4"/>
    <origin xyz="-0.412125 0.505415 0.129" rpy="0 0 0.7853981634"/>
  </joint>
  <link name="thruster_5">
    <!-- massless; +x is the thrust direction; visual only (no collision, so no derived hydrodynamics) -->
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.1" length="0.2"/>
      </geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="thruster_5_joint" type="fixed">
    <parent link="base_link"/>
    <child link="thruster_5"/>
    <origin xyz="-0.412125 -0.505415 0.129" rpy="0 0 -0.7853981634"/>
  </joint>
  <link name="thruster_6">
    <!-- massless; +x is the thrust direction; visual only (no collision, so no derived hydrodynamics) -->
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.1" length="0.2"/>
      </geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="thruster_6_joint" type="fixed">
    <parent link="base_link"/>
    <child link="thruster_6"/>
    <origin xyz="0.412125 0.505415 0.129" rpy="0 0 2.35619449"/>
  </joint>
  <link name="thruster_7">
    <!-- massless; +x is the thrust direction; visual only (no collision, so no derived hydrodynamics) -->
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.1" length="0.2"/>
      </geometry>
      <material name="dark"/>
    </visual>
  </link>
  <joint name="thruster_7_joint" type="fixed">
    <parent link="base_link"/>
    <child link="thruster_7"/>
    <origin xyz="0.412125 -0.505415 0.129" rpy="0 0 -2.35619449"/>
  </joint>

  <gazebo>
    <plugin name="uuv_plugin" filename="libuuv_underwater_object_ros_plugin.so">
      <fluid_density>1028.0</fluid_density>
      <!-- RexROV / Berg (2012): added mass symmetrized (entries (3,6)/(6,3) were 10.774/10.775); volume 1.83826 m^3 at 1028 kg/m^3; CB 0.3 m above the CoM -->
      <link name="base_link">
        <neutrally_buoyant>0</neutrally_buoyant>
        <volume>1.83826</volume>
        <center_of_buoyancy>0 0 0.3</center_of_buoyancy>
        <hydrodynamic_model>
          <type>fossen</type>
          <added_mass>
            779.79  -6.8773  -103.32  8.5426  -165.54  -7.8033
            -6.8773  1222  51.29  409.44  -5.8488  62.726
            -103.32  51.29  3659.9  6.1112  -386.42  10.7745
            8.5426  409.44  6.1112  534.9  -10.027  21.019
            -165.54  -5.8488  -386.42  -10.027  842.69  -1.1162
            -7.8033  62.726  10.7745  21.019  -1.1162  224.32
          </added_mass>
          <linear_damping>-74.82  -69.48  -728.4  -268.8  -309.77  -105</linear_damping>
          <quadratic_damping>-748.22  -992.53  -1821.01  -672  -774.44  -523.27</quadratic_damping>
        </hydrodynamic_model>
      </link>
    </plugin>
  </gazebo>
  <gazebo>
    <!-- RexROV thrusters: 2000 N, first-order lag 0.05 s (rexrov_actuators.xacro dyn_time_constant) -->
    <plugin name="urvm_thrusters" filename="urvm_thrusters">
      <thruster link="thruster_0" max_thrust="2000" min_thrust="-2000" time_constant="0.05"/>
      <thruster link="thruster_1" max_thrust="2000" min_thrust="-2000" time_constant="0.05"/>
      <thruster link="thruster_2" max_thrust="2000" min_thrust="-2000" time_constant="0.05"/>
      <thruster link="thruster_3" max_thrust="2000" min_thrust="-2000" time_constant="0.05"/>
      <thruster link="thruster_4" max_thrust="2000" min_thrust="-2000" time_constant="0.05"/>
      <thruster link="thruster_5" max_thrust="2000" min_thrust="-2000" time_constant="0.05"/>
      <thruster link="thruster_6" max_thrust="2000" min_thrust="-2000" time_constant="0.05"/>
      <thruster link="thruster_7" max_thrust="2000" min_thrust="-2000" time_constant="0.05"/>
    </plugin>
  </gazebo>
</robot>
