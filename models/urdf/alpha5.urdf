<?xml version="1.0"?>
<!--
  Reach Alpha 5 (five joints: axes e, d, c, b and the jaw a), with the kinematics, dry link
  masses and link volumes of the Hinsdale 2023 pool trials (Kolano, Palmer & Davidson,
  arXiv 2209.13577; /work/shared/data/hinsdale-2023/README.md; their URDF
  hkolano/UVMS-SysID-with-EAs urdf/blue_rov_hardware_fixedjaw_pythonhack.urdf, MIT licence).
  Joint origins/rpy, axes (z) and the centres of mass are theirs; the inertia tensors are those
  of uniform solids of the link's dry mass and primitive shape, about the centre of mass (our
  assumption). The jaw is one revolute finger 0.14 m down the wrist, its centre 0.19 m beyond
  the wrist along -z.
  Joint coordinates are those of the original study's model: base = axis_e - 3.07,
  shoulder = axis_d, elbow = axis_c, wrist = axis_b - 2.879 (jaw = axis_a).
  ROS convention, SI units. Hydrodynamics: geometric blocks (cylinder for the slender links,
  sphere for the two short joint housings, box for the jaw) with the measured <volume>; the
  collision primitives are sized to the same volumes.
-->
<robot name="alpha5">
  <material name="yellow"><color rgba="0.95 0.75 0.10 0.55"/></material>
  <material name="grey"><color rgba="0.55 0.55 0.58 1.0"/></material>
  <material name="dark"><color rgba="0.15 0.15 0.17 1.0"/></material>
  <material name="orange"><color rgba="0.95 0.45 0.10 1.0"/></material>
  <material name="blue"><color rgba="0.20 0.40 0.75 0.6"/></material>
  <link name="arm_base">
    <inertial>
      <origin xyz="-0.075 -0.006 -0.003" rpy="0 0 0"/>
      <mass value="0.341"/>
      <inertia ixx="0.0000730861" ixy="0" ixz="0" iyy="0.000675918" iyz="0" izz="0.000675918"/>
    </inertial>
    <visual>
      <origin xyz="-0.075 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.02070404" length="0.15"/>
      </geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="-0.075 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.02070404" length="0.15"/>
      </geometry>
    </collision>
  </link>
  <link name="alpha_shoulder">
    <inertial>
      <origin xyz="0.005 -0.001 0.016" rpy="0 0 0"/>
      <mass value="0.194"/>
      <inertia ixx="0.0000205109" ixy="0" ixz="0" iyy="0.0000205109" iyz="0" izz="0.0000205109"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.01625778"/>
      </geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.01" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.01625778"/>
      </geometry>
    </collision>
  </link>
  <link name="alpha_upper_arm">
    <inertial>
      <origin xyz="0.073 0 0" rpy="0 0 0"/>
      <mass value="0.429"/>
      <inertia ixx="0.0000924022" ixy="0" ixz="0" iyy="0.0008505761" iyz="0" izz="0.0008505761"/>
    </inertial>
    <visual>
      <origin xyz="0.075 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.02075523" length="0.15"/>
      </geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0.075 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.02075523" length="0.15"/>
      </geometry>
    </collision>
  </link>
  <link name="alpha_forearm">
    <inertial>
      <origin xyz="0.017 -0.026 -0.002" rpy="0 0 0"/>
      <mass value="0.115"/>
      <inertia ixx="0.0000151353" ixy="0" ixz="0" iyy="0.0000151353" iyz="0" izz="0.0000151353"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.01813916"/>
      </geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.01813916"/>
      </geometry>
    </collision>
  </link>
  <link name="alpha_wrist">
    <inertial>
      <origin xyz="0 0.003 -0.098" rpy="0 0 0"/>
      <mass value="0.333"/>
      <inertia ixx="0.0005732385" ixy="0" ixz="0" iyy="0.0005732385" iyz="0" izz="0.000058677"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.07" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.01877271" length="0.14"/>
      </geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.07" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.01877271" length="0.14"/>
      </geometry>
    </collision>
  </link>
  <link name="alpha_jaw">
    <inertial>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.0000420833" ixy="0" ixz="0" iyy="0.0000433333" iyz="0" izz="0.0000020833"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <geometry>
        <box size="0.02 0.01 0.1"/>
      </geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <geometry>
        <box size="0.02 0.01 0.1"/>
      </geometry>
    </collision>
  </link>
  <!-- base rotation, axis e = this + 3.07 -->
  <joint name="axis_e" type="revolute">
    <parent link="arm_base"/>
    <child link="alpha_shoulder"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.07" upper="3.13" effort="9" velocity="0.5"/>
  </joint>
  <!-- shoulder, axis d -->
  <joint name="axis_d" type="revolute">
    <parent link="alpha_shoulder"/>
    <child link="alpha_upper_arm"/>
    <origin xyz="0.02 0 0.046" rpy="1.57075 1.3 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="3.5" effort="9" velocity="0.5"/>
  </joint>
  <!-- elbow, axis c -->
  <joint name="axis_c" type="revolute">
    <parent link="alpha_upper_arm"/>
    <child link="alpha_forearm"/>
    <origin xyz="0.15 0 0" rpy="3.1415 0 1.3"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="3.5" effort="9" velocity="0.5"/>
  </joint>
  <!-- wrist rotation, axis b = this + 2.879 -->
  <joint name="axis_b" type="revolute">
    <parent link="alpha_forearm"/>
    <child link="alpha_wrist"/>
    <origin xyz="0.02 0 0" rpy="-1.57075 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.879" upper="3.121" effort="5" velocity="1"/>
  </joint>
  <!-- jaw, axis a (one revolute finger; small range) -->
  <joint name="axis_a" type="revolute">
    <parent link="alpha_wrist"/>
    <child link="alpha_jaw"/>
    <origin xyz="0 0 -0.14" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.5" effort="5" velocity="0.5"/>
  </joint>
  <gazebo>
    <!-- geometric blocks: shapes centred at the centre of buoyancy, volumes as measured (Hinsdale README) -->
    <plugin name="uuv_plugin" filename="libuuv_underwater_object_ros_plugin.so">
      <fluid_density>1028.0</fluid_density>
      <link name="arm_base">
        <neutrally_buoyant>0</neutrally_buoyant>
        <volume>0.000202</volume>
        <center_of_buoyancy>-0.075 0 0</center_of_buoyancy>
        <hydrodynamic_model>
          <type>cylinder</type>
          <radius>0.02070404</radius>
          <length>0.15</length>
          <axis>x</axis>
        </hydrodynamic_model>
      </link>
      <link name="alpha_shoulder">
        <neutrally_buoyant>0</neutrally_buoyant>
        <volume>0.000018</volume>
        <center_of_buoyancy>0 0 0.01</center_of_buoyancy>
        <hydrodynamic_model>
          <type>sphere</type>
          <radius>0.01625778</radius>
        </hydrodynamic_model>
      </link>
      <link name="alpha_upper_arm">
        <neutrally_buoyant>0</neutrally_buoyant>
        <volume>0.000203</volume>
        <center_of_buoyancy>0.075 0 0</center_of_buoyancy>
        <hydrodynamic_model>
          <type>cylinder</type>
          <radius>0.02075523</radius>
          <length>0.15</length>
          <axis>x</axis>
        </hydrodynamic_model>
      </link>
      <link name="alpha_forearm">
        <neutrally_buoyant>0</neutrally_buoyant>
        <volume>0.000025</volume>
        <center_of_buoyancy>0 0 0</center_of_buoyancy>
        <hydrodynamic_model>
          <type>sphere</type>
          <radius>0.01813916</radius>
        </hydrodynamic_model>
      </link>
      <link name="alpha_wrist">
        <neutrally_buoyant>0</neutrally_buoyant>
        <volume>0.000155</volume>
        <center_of_buoyancy>0 0 -0.07</center_of_buoyancy>
        <hydrodynamic_model>
          <type>cylinder</type>
          <radius>0.01877271</radius>
          <length>0.14</length>
          <axis>z</axis>
        </hydrodynamic_model>
      </link>
      <link name="alpha_jaw">
        <neutrally_buoyant>0</neutrally_buoyant>
        <volume>0.00002</volume>
        <center_of_buoyancy>0 0 -0.05</center_of_buoyancy>
        <hydrodynamic_model>
          <type>box</type>
          <length>0.02</length>
          <width>0.01</width>
          <height>0.1</height>
        </hydrodynamic_model>
      </link>
    </plugin>
  </gazebo>
</robot>
