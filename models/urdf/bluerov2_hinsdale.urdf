<?xml version="1.0"?>
<!--
  The BlueROV2 of the Hinsdale 2023 pool trials (Kolano, Palmer & Davidson, arXiv 2209.13577;
  /work/shared/data/hinsdale-2023/README.md, "Configuration of the vehicle in these trials";
  their files hkolano/UVMS-SysID-with-EAs src/julia-sim/ConfigFiles/MagicNumBlueROVHardware.jl
  and ConstMagicNums.jl, MIT licence). Every figure and its source: docs/validation.md,
  "The trial system".

  ROS convention (x forward, y left, z up), SI units; base_link origin at the centre of mass of
  the bare vehicle. Fresh pool water, 997 kg/m^3 (the study's density).

  * base_link: dry mass 13.17 kg at the origin; buoyancy 13.082 kg of water (volume
    13.082 / 997 m^3); damping and added mass of Wu (2018), as the README gives them. The rigid
    inertia is Wu's diag(0.16, 0.16, 0.16) kg m^2 for 11.5 kg scaled to 13.17 kg (our
    derivation; the README's diag(0.228, 0.381, 0.4185) is the study's lumped rigid + added
    body of 25.14 kg and is not used).
    The centre of buoyancy's height, 0.02 m, is the README's; its x and y are CALIBRATED on the
    three baseline trials (protocol step 2), by
        python -m urvm.validation.hinsdale_validate calibrate
    which prints the values written below.
  * ballast, DVL and foam: one massive link each, fixed to base_link, with a fossen block that
    carries only its volume and centre of buoyancy (no added mass, no damping: those are in the
    vehicle's lumped figures). The README gives weights IN WATER, W = (m - rho V) g; mass and
    volume follow from an assumed material density: lead 11340 kg/m^3 for the three weights,
    2000 kg/m^3 for the DVL, aluminium 2700 kg/m^3 for the DVL bracket; the foam's 8.46 N and
    8.86 N are net lift, (rho - rho_f) V g, with rho_f = 192 kg/m^3. The densities are our
    assumptions; they change only masses and inertias, never the static forces.
  * arm_mount: the Alpha 5's root at (0.25, -0.10965, 0.005) m, not rotated (README).
  No thrusters: they were off in these trials.
-->
<robot name="bluerov2_hinsdale">
  <material name="blue"><color rgba="0.20 0.40 0.75 0.6"/></material>
  <material name="dark"><color rgba="0.15 0.15 0.17 1.0"/></material>
  <material name="yellow"><color rgba="0.95 0.75 0.10 0.8"/></material>
  <material name="grey"><color rgba="0.55 0.55 0.58 1.0"/></material>

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="13.17"/>
      <inertia ixx="0.1832348" ixy="0" ixz="0" iyy="0.1832348" iyz="0" izz="0.1832348"/>
    </inertial>
    <!-- frame envelope 457 x 338 x 254 mm (the dimensions in the study's files) -->
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.457 0.338 0.254"/>
      </geometry>
      <material name="blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.457 0.338 0.254"/>
      </geometry>
    </collision>
  </link>

  <!-- the Alpha 5's root link is fixed here (README: (0.25, -0.10965, 0.005) m, not rotated) -->
  <link name="arm_mount"/>
  <joint name="arm_mount_joint" type="fixed">
    <parent link="base_link"/>
    <child link="arm_mount"/>
    <origin xyz="0.25 -0.10965 0.005" rpy="0 0 0"/>
  </joint>

  <!-- Ballast and parts. Inertia: a solid sphere of the part's mass and volume about its centre. -->
  <!-- counterweight: 3.24 N in water, lead -->
  <link name="counterweight">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.362235"/>
      <inertia ixx="5.6136e-05" ixy="0" ixz="0" iyy="5.6136e-05" iyz="0" izz="5.6136e-05"/>
    </inertial>
    <visual><geometry><sphere radius="0.01968"/></geometry><material name="dark"/></visual>
  </link>
  <joint name="counterweight_joint" type="fixed">
    <parent link="base_link"/>
    <child link="counterweight"/>
    <origin xyz="-0.20 0.165 -0.075" rpy="0 0 0"/>
  </joint>
  <!-- bottom-left weight: 1.62 N in water, lead -->
  <link name="weight_left">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.181118"/>
      <inertia ixx="1.7682e-05" ixy="0" ixz="0" iyy="1.7682e-05" iyz="0" izz="1.7682e-05"/>
    </inertial>
    <visual><geometry><sphere radius="0.01562"/></geometry><material name="dark"/></visual>
  </link>
  <joint name="weight_left_joint" type="fixed">
    <parent link="base_link"/>
    <child link="weight_left"/>
    <origin xyz="-0.0975 0.1275 -0.1325" rpy="0 0 0"/>
  </joint>
  <!-- bottom-right weight: 1.62 N in water, lead -->
  <link name="weight_right">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.181118"/>
      <inertia ixx="1.7682e-05" ixy="0" ixz="0" iyy="1.7682e-05" iyz="0" izz="1.7682e-05"/>
    </inertial>
    <visual><geometry><sphere radius="0.01562"/></geometry><material name="dark"/></visual>
  </link>
  <joint name="weight_right_joint" type="fixed">
    <parent link="base_link"/>
    <child link="weight_right"/>
    <origin xyz="-0.0975 -0.1275 -0.1325" rpy="0 0 0"/>
  </joint>
  <!-- DVL: 0.69 N in water, 2000 kg/m^3 (our assumption) -->
  <link name="dvl">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.140300"/>
      <inertia ixx="3.6735e-05" ixy="0" ixz="0" iyy="3.6735e-05" iyz="0" izz="3.6735e-05"/>
    </inertial>
    <visual><geometry><sphere radius="0.02558"/></geometry><material name="grey"/></visual>
  </link>
  <joint name="dvl_joint" type="fixed">
    <parent link="base_link"/>
    <child link="dvl"/>
    <origin xyz="-0.1887 0.0439 -0.0595" rpy="0 0 0"/>
  </joint>
  <!-- DVL bracket: 1.01 N in water, aluminium 2700 kg/m^3 (our assumption) -->
  <link name="dvl_bracket">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.163286"/>
      <inertia ixx="3.8726e-05" ixy="0" ixz="0" iyy="3.8726e-05" iyz="0" izz="3.8726e-05"/>
    </inertial>
    <visual><geometry><sphere radius="0.02435"/></geometry><material name="grey"/></visual>
  </link>
  <joint name="dvl_bracket_joint" type="fixed">
    <parent link="base_link"/>
    <child link="dvl_bracket"/>
    <origin xyz="-0.1542 0.0439 -0.0795" rpy="0 0 0"/>
  </joint>
  <!-- foam, left: 8.46 N net lift, 192 kg/m^3 (our assumption) -->
  <link name="foam_left">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.205757"/>
      <inertia ixx="3.3168e-04" ixy="0" ixz="0" iyy="3.3168e-04" iyz="0" izz="3.3168e-04"/>
    </inertial>
    <visual><geometry><sphere radius="0.06348"/></geometry><material name="yellow"/></visual>
  </link>
  <joint name="foam_left_joint" type="fixed">
    <parent link="base_link"/>
    <child link="foam_left"/>
    <origin xyz="0 0.11 0.027" rpy="0 0 0"/>
  </joint>
  <!-- foam, right: 8.86 N net lift, 192 kg/m^3 (our assumption) -->
  <link name="foam_right">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.215486"/>
      <inertia ixx="3.5823e-04" ixy="0" ixz="0" iyy="3.5823e-04" iyz="0" izz="3.5823e-04"/>
    </inertial>
    <visual><geometry><sphere radius="0.06447"/></geometry><material name="yellow"/></visual>
  </link>
  <joint name="foam_right_joint" type="fixed">
    <parent link="base_link"/>
    <child link="foam_right"/>
    <origin xyz="0 -0.11 0.027" rpy="0 0 0"/>
  </joint>

  <gazebo>
    <plugin name="uuv_plugin" filename="libuuv_underwater_object_ros_plugin.so">
      <fluid_density>997.0</fluid_density>
      <!-- 13.082 kg of water (README); centre of buoyancy: x, y calibrated (see the header), z 0.02 m (README) -->
      <link name="base_link">
        <neutrally_buoyant>0</neutrally_buoyant>
        <volume>0.01312136409</volume>
        <center_of_buoyancy>0.007217 -0.000290 0.02</center_of_buoyancy>
        <hydrodynamic_model>
          <type>fossen</type>
          <!-- Wu (2018), as the README gives them: diagonal, so the same in SNAME and ROS axes -->
          <added_mass>
            5.5  0  0  0  0  0
            0  12.7  0  0  0  0
            0  0  14.57  0  0  0
            0  0  0  0.12  0  0
            0  0  0  0  0.12  0
            0  0  0  0  0  0.12
          </added_mass>
          <linear_damping>-4.03  -6.22  -5.18  -0.07  -0.07  -0.07</linear_damping>
          <quadratic_damping>-18.18  -21.66  -36.99  -1.55  -1.55  -1.55</quadratic_damping>
        </hydrodynamic_model>
      </link>
      <!-- the parts: volume and centre of buoyancy only -->
      <link name="counterweight">
        <neutrally_buoyant>0</neutrally_buoyant>
        <volume>3.194316e-05</volume>
        <center_of_buoyancy>0 0 0</center_of_buoyancy>
        <hydrodynamic_model>
          <type>fossen</type>
          <added_mass>0 0 0 0 0 0  0 0 0 0 0 0  0 0 0 0 0 0  0 0 0 0 0 0  0 0 0 0 0 0  0 0 0 0 0 0</added_mass>
        </hydrodynamic_model>
      </link>
      <link name="weight_left">
        <neutrally_buoyant>0</neutrally_buoyant>
        <volume>1.597158e-05</volume>
        <center_of_buoyancy>0 0 0</center_of_buoyancy>
        <hydrodynamic_model>
          <type>fossen</type>
          <added_mass>0 0 0 0 0 0  0 0 0 0 0 0  0 0 0 0 0 0  0 0 0 0 0 0  0 0 0 0 0 0  0 0 0 0 0 0</added_mass>
        </hydrodynamic_model>
      </link>
      <link name="weight_right">
        <neutrally_buoyant>0</neutrally_buoyant>
        <volume>1.597158e-05</volume>
        <center_of_buoyancy>0 0 0</center_of_buoyancy>
        <hydrodynamic_model>
          <type>fossen</type>
          <added_mass>0 0 0 0 0 0  0 0 0 0 0 0  0 0 0 0 0 0  0 0 0 0 0 0  0 0 0 0 0 0  0 0 0 0 0 0</added_mass>
        </hydrodynamic_model>
      </link>
      <link name="dvl">
        <neutrally_buoyant>0</neutrally_buoyant>
        <volume>7.014997e-05</volume>
        <center_of_buoyancy>0 0 0</center_of_buoyancy>
        <hydrodynamic_model>
          <type>fossen</type>
          <added_mass>0 0 0 0 0 0  0 0 0 0 0 0  0 0 0 0 0 0  0 0 0 0 0 0  0 0 0 0 0 0  0 0 0 0 0 0</added_mass>
        </hydrodynamic_model>
      </link>
      <link name="dvl_bracket">
        <neutrally_buoyant>0</neutrally_buoyant>
        <volume>6.047642e-05</volume>
        <center_of_buoyancy>0 0 0</center_of_buoyancy>
        <hydrodynamic_model>
          <type>fossen</type>
          <added_mass>0 0 0 0 0 0  0 0 0 0 0 0  0 0 0 0 0 0  0 0 0 0 0 0  0 0 0 0 0 0  0 0 0 0 0 0</added_mass>
        </hydrodynamic_model>
      </link>
      <link name="foam_left">
        <neutrally_buoyant>0</neutrally_buoyant>
        <volume>1.071652e-03</volume>
        <center_of_buoyancy>0 0 0</center_of_buoyancy>
        <hydrodynamic_model>
          <type>fossen</type>
          <added_mass>0 0 0 0 0 0  0 0 0 0 0 0  0 0 0 0 0 0  0 0 0 0 0 0  0 0 0 0 0 0  0 0 0 0 0 0</added_mass>
        </hydrodynamic_model>
      </link>
      <link name="foam_right">
        <neutrally_buoyant>0</neutrally_buoyant>
        <volume>1.122321e-03</volume>
        <center_of_buoyancy>0 0 0</center_of_buoyancy>
        <hydrodynamic_model>
          <type>fossen</type>
          <added_mass>0 0 0 0 0 0  0 0 0 0 0 0  0 0 0 0 0 0  0 0 0 0 0 0  0 0 0 0 0 0  0 0 0 0 0 0</added_mass>
        </hydrodynamic_model>
      </link>
    </plugin>
  </gazebo>
</robot>
