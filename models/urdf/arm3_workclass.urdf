<?xml version="1.0"?>
<!--
  The paper's three-joint arm (Soylu, Buckham & Podhorodeski, case study, section 4), with
  work-class dimensions of our own choosing: an azimuth joint about the mount z axis and two
  pitch joints; about 1 m reach from the shoulder; 30 kg in air, 22.5 kg of water displaced.
  ROS convention (x forward, y left, z up), SI units. At q = 0 the arm points forward (+x)
  from below its base.
  The hydrodynamic blocks are explicit (type fossen), computed by strip theory for slender
  cylinders (urvm.hydro.geometry.cylinder, then moved to the link origin), stated about the
  link origin in the SNAME axes of the link; see docs/models.md.
  The paper uses no joint limits: the limits below are large (four turns) and not meant to bind.
-->
<robot name="arm3_workclass">
  <material name="yellow"><color rgba="0.95 0.75 0.10 0.55"/></material>
  <material name="grey"><color rgba="0.55 0.55 0.58 1.0"/></material>
  <material name="dark"><color rgba="0.15 0.15 0.17 1.0"/></material>
  <material name="orange"><color rgba="0.95 0.45 0.10 1.0"/></material>
  <material name="blue"><color rgba="0.20 0.40 0.75 0.6"/></material>
  <link name="arm_base">
    <inertial>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <mass value="12"/>
      <inertia ixx="0.0925" ixy="0" ixz="0" iyy="0.0925" iyz="0" izz="0.06"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.1" length="0.25"/>
      </geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.125" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.1" length="0.25"/>
      </geometry>
    </collision>
  </link>
  <link name="turret">
    <inertial>
      <origin xyz="0 0 -0.08" rpy="0 0 0"/>
      <mass value="4.5"/>
      <inertia ixx="0.0168" ixy="0" ixz="0" iyy="0.0168" iyz="0" izz="0.0144"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.08" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.08" length="0.16"/>
      </geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.08" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.08" length="0.16"/>
      </geometry>
    </collision>
  </link>
  <link name="upper_arm">
    <inertial>
      <origin xyz="0.275 0 0" rpy="0 0 0"/>
      <mass value="9"/>
      <inertia ixx="0.0190125" ixy="0" ixz="0" iyy="0.2363813" iyz="0" izz="0.2363813"/>
    </inertial>
    <visual>
      <origin xyz="0.275 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.065" length="0.55"/>
      </geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.275 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.065" length="0.55"/>
      </geometry>
    </collision>
  </link>
  <link name="forearm">
    <inertial>
      <origin xyz="0.225 0 0" rpy="0 0 0"/>
      <mass value="4.5"/>
      <inertia ixx="0.005625" ixy="0" ixz="0" iyy="0.07875" iyz="0" izz="0.07875"/>
    </inertial>
    <visual>
      <origin xyz="0.225 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.05" length="0.45"/>
      </geometry>
      <material name="orange"/>
    </visual>
    <collision>
      <origin xyz="0.225 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.05" length="0.45"/>
      </geometry>
    </collision>
  </link>
  <!-- azimuth (yaw) about the mount z axis -->
  <joint name="joint1" type="revolute">
    <parent link="arm_base"/>
    <child link="turret"/>
    <origin xyz="0 0 -0.25" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-25.132741" upper="25.132741" effort="1000" velocity="20"/>
  </joint>
  <!-- shoulder pitch -->
  <joint name="joint2" type="revolute">
    <parent link="turret"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 -0.16" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-25.132741" upper="25.132741" effort="1000" velocity="20"/>
  </joint>
  <!-- elbow pitch -->
  <joint name="joint3" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0.55 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-25.132741" upper="25.132741" effort="1000" velocity="20"/>
  </joint>
  <gazebo>
    <!-- explicit strip-theory coefficients (linear damping zero; see docs/models.md) -->
    <plugin name="uuv_plugin" filename="libuuv_underwater_object_ros_plugin.so">
      <fluid_density>1028.0</fluid_density>
      <!-- arm_base: cylinder r=0.1 m, L=0.25 m along z; strip theory, about the link origin -->
      <link name="arm_base">
        <neutrally_buoyant>0</neutrally_buoyant>
        <volume>0.007853982</volume>
        <center_of_buoyancy>0 0 -0.125</center_of_buoyancy>
        <hydrodynamic_model>
          <type>fossen</type>
          <added_mass>
            8.073893  0  0  0  1.009237  0
            0  8.073893  0  -1.009237  0  0
            0  0  2.051843  0  0  0
            0  -1.009237  0  0.1682061  0  0
            1.009237  0  0  0  0.1682061  0
            0  0  0  0  0  0
          </added_mass>
          <linear_damping>0  0  0  0  0  0</linear_damping>
          <quadratic_damping>-25.7  -25.7  -13.24118  -0.1003906  -0.1003906  0</quadratic_damping>
        </hydrodynamic_model>
      </link>
      <!-- turret: cylinder r=0.08 m, L=0.16 m along z; strip theory, about the link origin -->
      <link name="turret">
        <neutrally_buoyant>0</neutrally_buoyant>
        <volume>0.003216991</volume>
        <center_of_buoyancy>0 0 -0.08</center_of_buoyancy>
        <hydrodynamic_model>
          <type>fossen</type>
          <added_mass>
            3.307067  0  0  0  0.2645653  0
            0  3.307067  0  -0.2645653  0  0
            0  0  1.102356  0  0  0
            0  -0.2645653  0  0.0282203  0  0
            0.2645653  0  0  0  0.0282203  0
            0  0  0  0  0  0
          </added_mass>
          <linear_damping>0  0  0  0  0  0</linear_damping>
          <quadratic_damping>-13.1584  -13.1584  -8.474358  -0.0134742  -0.0134742  0</quadratic_damping>
        </hydrodynamic_model>
      </link>
      <!-- upper_arm: cylinder r=0.065 m, L=0.55 m along x; strip theory, about the link origin -->
      <link name="upper_arm">
        <neutrally_buoyant>0</neutrally_buoyant>
        <volume>0.007300276</volume>
        <center_of_buoyancy>0.275 0 0</center_of_buoyancy>
        <hydrodynamic_model>
          <type>fossen</type>
          <added_mass>
            0.3766349  0  0  0  0  0
            0  7.504684  0  0  0  2.063788
            0  0  7.504684  0  -2.063788  0
            0  0  0  0  0  0
            0  0  -2.063788  0  0.7567223  0
            0  2.063788  0  0  0  0.7567223
          </added_mass>
          <linear_damping>0  0  0  0  0  0</linear_damping>
          <quadratic_damping>-5.594401  -36.751  -36.751  0  -1.528612  -1.528612</quadratic_damping>
        </hydrodynamic_model>
      </link>
      <!-- forearm: cylinder r=0.05 m, L=0.45 m along x; strip theory, about the link origin -->
      <link name="forearm">
        <neutrally_buoyant>0</neutrally_buoyant>
        <volume>0.003534292</volume>
        <center_of_buoyancy>0.225 0 0</center_of_buoyancy>
        <hydrodynamic_model>
          <type>fossen</type>
          <added_mass>
            0.166864  0  0  0  0  0
            0  3.633252  0  0  0  0.8174817
            0  0  3.633252  0  -0.8174817  0
            0  0  0  0  0  0
            0  0  -0.8174817  0  0.2452445  0
            0  0.8174817  0  0  0  0.2452445
          </added_mass>
          <linear_damping>0  0  0  0  0  0</linear_damping>
          <quadratic_damping>-3.310296  -23.13  -23.13  0  -0.5269303  -0.5269303</quadratic_damping>
        </hydrodynamic_model>
      </link>
    </plugin>
  </gazebo>
</robot>
