<?xml version="1.0"?>
<!--
  Seed 002 (Tandel et al. 2014) on our double-wishbone geometry: a 200 kg quarter body, about
  40 kg unsprung (upright 11 kg, wheel 27 kg, arms and tie rod), tyre 20000 N/m, and the first
  point of the paper's grid at the wheel (Ka 1500 N/m, Ca 30 N·s/m; override them per case).
  The geometry is that of quarter_car_double_wishbone.urdf:
  ISO 8855 axes (X forward, Y left, Z up), SI units, origin on the ground under the car's
  centreline at the axle. Every link frame is parallel to the world at the design position and
  sits at the link's joint point, so hardpoints read directly off the joint origins.

  Standard URDF tags hold the tree (check_urdf and rerun's importer load it). The ball joints in
  the tree are written as `floating` joints and marked as balls by <wb:ball>; loop closures,
  force elements and hardpoints live in the wb namespace, which other tools ignore.
-->
<robot name="seed002_double_wishbone" xmlns:wb="https://wishbone.dev/urdf/1">
  <!-- Quarter of the sprung mass, the root: its frame is the world's, so the joints' origins
       below are the hardpoints. The loader puts it on the rig (a vertical slide). -->
  <link name="chassis">
    <inertial>
      <origin xyz="0 0.3 0.55"/>
      <mass value="200"/>
      <inertia ixx="50" ixy="0" ixz="0" iyy="50" iyz="0" izz="50"/>
    </inertial>
    <visual>
      <origin xyz="0 0.4 0.65"/>
      <geometry><box size="0.8 0.4 0.3"/></geometry>
    </visual>
  </link>

  <!-- Lower A-arm: pivots LCA_F (0.20, 0.35, 0.15) and LCA_B (-0.20, 0.38, 0.16). -->
  <link name="lower_arm">
    <inertial>
      <origin xyz="-0.2 0.1333 0.0"/>
      <mass value="4.0"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.075"/>
    </inertial>
    <visual>
      <origin xyz="-0.2 0.1333 0.0"/>
      <geometry><box size="0.4 0.3 0.03"/></geometry>
    </visual>
  </link>
  <joint name="lower_pivot" type="revolute">
    <parent link="chassis"/>
    <child link="lower_arm"/>
    <origin xyz="0.2 0.35 0.15"/>
    <axis xyz="0.996889572558454 -0.074766717941884 -0.024922239313961"/>
    <limit lower="-0.6" upper="0.6" effort="10000" velocity="50"/>
  </joint>

  <!-- Upper A-arm: pivots UCA_F (0.12, 0.45, 0.50) and UCA_B (-0.12, 0.46, 0.50). -->
  <link name="upper_arm">
    <inertial>
      <origin xyz="-0.1267 0.08 0.0067"/>
      <mass value="2.5"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.012" iyz="0" izz="0.03"/>
    </inertial>
    <visual>
      <origin xyz="-0.1267 0.08 0.0067"/>
      <geometry><box size="0.24 0.2 0.025"/></geometry>
    </visual>
  </link>
  <joint name="upper_pivot" type="revolute">
    <parent link="chassis"/>
    <child link="upper_arm"/>
    <origin xyz="0.12 0.45 0.5"/>
    <axis xyz="0.999133073092352 -0.041630544712181 0"/>
    <limit lower="-0.6" upper="0.6" effort="10000" velocity="50"/>
  </joint>

  <!-- Upright (kingpin): lower ball joint LCA_U (0, 0.72, 0.14). -->
  <link name="upright">
    <inertial>
      <origin xyz="0 -0.02 0.16"/>
      <mass value="11.0"/>
      <inertia ixx="0.165" ixy="0" ixz="0" iyy="0.07" iyz="0" izz="0.14"/>
    </inertial>
    <visual>
      <origin xyz="-0.01 -0.02 0.19"/>
      <geometry><cylinder radius="0.03" length="0.38"/></geometry>
    </visual>
  </link>
  <joint name="lower_ball" type="floating">
    <parent link="lower_arm"/>
    <child link="upright"/>
    <origin xyz="-0.20 0.37 -0.01"/>
  </joint>

  <!-- Wheel, tyre, hub and brake: spins about Y at the spindle, SPINDLE (0, 0.75, 0.30). -->
  <link name="wheel">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="27.0"/>
      <inertia ixx="1.2" ixy="0" ixz="0" iyy="2.2" iyz="0" izz="1.2"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.30" length="0.205"/></geometry>
    </visual>
  </link>
  <joint name="spindle" type="continuous">
    <parent link="upright"/>
    <child link="wheel"/>
    <origin xyz="0 0.03 0.16"/>
    <axis xyz="0 1 0"/>
  </joint>

  <!-- Tie rod: inner ball TIEROD_C (-0.15, 0.40, 0.20) on the chassis (the rack). -->
  <link name="tie_rod">
    <inertial>
      <origin xyz="0.005 0.15 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.0075" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0075"/>
    </inertial>
    <visual>
      <origin xyz="0.005 0.15 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.01" length="0.30"/></geometry>
    </visual>
  </link>
  <joint name="tierod_inner" type="floating">
    <parent link="chassis"/>
    <child link="tie_rod"/>
    <origin xyz="-0.15 0.4 0.2"/>
  </joint>

  <!-- Wishbone extension: what URDF cannot say. Points are in the world frame at the design
       position. -->
  <wb:ball joint="lower_ball"/>
  <wb:ball joint="tierod_inner"/>
  <wb:loop name="upper_ball" link1="upper_arm" link2="upright" xyz="-0.02 0.68 0.52"/>
  <wb:loop name="tierod_outer" link1="tie_rod" link2="upright" xyz="-0.14 0.70 0.20"/>
  <wb:coilover name="coilover" link1="chassis" link2="lower_arm"
               xyz1="0 0.55 0.60" xyz2="0 0.60 0.17"
               wheel_rate="1500" wheel_damping="30"/>
  <wb:actuator name="actuator" link1="chassis" link2="lower_arm"
               xyz1="0 0.55 0.60" xyz2="0 0.60 0.17"/>
  <wb:tire link="wheel" radius="0.30" stiffness="20000" damping="0"/>

  <wb:hardpoint name="LCA_F" xyz="0.20 0.35 0.15"/>
  <wb:hardpoint name="LCA_B" xyz="-0.20 0.38 0.16"/>
  <wb:hardpoint name="LCA_U" xyz="0 0.72 0.14"/>
  <wb:hardpoint name="UCA_F" xyz="0.12 0.45 0.50"/>
  <wb:hardpoint name="UCA_B" xyz="-0.12 0.46 0.50"/>
  <wb:hardpoint name="UCA_U" xyz="-0.02 0.68 0.52"/>
  <wb:hardpoint name="TIEROD_C" xyz="-0.15 0.40 0.20"/>
  <wb:hardpoint name="TIEROD_U" xyz="-0.14 0.70 0.20"/>
  <wb:hardpoint name="SPRING_C" xyz="0 0.55 0.60"/>
  <wb:hardpoint name="SPRING_A" xyz="0 0.60 0.17"/>
  <wb:hardpoint name="SHOCK_C" xyz="0 0.55 0.60"/>
  <wb:hardpoint name="SHOCK_A" xyz="0 0.60 0.17"/>
  <wb:hardpoint name="SPINDLE" xyz="0 0.75 0.30"/>
</robot>
