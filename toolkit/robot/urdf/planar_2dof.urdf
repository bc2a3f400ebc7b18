<?xml version="1.0"?>
<robot name="planar_2dof">
  <link name="base_link"/>
  <link name="link1">
    <inertial>
      <origin xyz="0.3 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="5.0"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0" iyz="0.0" izz="0.0"/>
    </inertial>
    <visual name="link1_rod">
      <geometry>
        <cylinder radius="0.012" length="0.3"/>
      </geometry>
      <origin xyz="0.15 0.0 0.0" rpy="-0.0 1.5707963267948966 0.0"/>
      <material name="link_grey">
        <color rgba="0.55 0.57 0.6 1.0"/>
      </material>
    </visual>
    <visual name="joint1_hub">
      <geometry>
        <cylinder radius="0.024" length="0.03"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="1.5707963267948966 -0.0 0.0"/>
      <material name="joint_dark">
        <color rgba="0.15 0.15 0.18 1.0"/>
      </material>
    </visual>
    <visual name="link1_mass">
      <geometry>
        <sphere radius="0.0308"/>
      </geometry>
      <origin xyz="0.3 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="mass_orange">
        <color rgba="0.95 0.45 0.1 1.0"/>
      </material>
    </visual>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="0.3 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="3.0"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0" iyz="0.0" izz="0.0"/>
    </inertial>
    <visual name="link2_rod">
      <geometry>
        <cylinder radius="0.012" length="0.3"/>
      </geometry>
      <origin xyz="0.15 0.0 0.0" rpy="-0.0 1.5707963267948966 0.0"/>
      <material name="link_grey">
        <color rgba="0.55 0.57 0.6 1.0"/>
      </material>
    </visual>
    <visual name="joint2_hub">
      <geometry>
        <cylinder radius="0.024" length="0.03"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="1.5707963267948966 -0.0 0.0"/>
      <material name="joint_dark">
        <color rgba="0.15 0.15 0.18 1.0"/>
      </material>
    </visual>
    <visual name="link2_mass">
      <geometry>
        <sphere radius="0.026"/>
      </geometry>
      <origin xyz="0.3 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="mass_orange">
        <color rgba="0.95 0.45 0.1 1.0"/>
      </material>
    </visual>
  </link>
  <link name="end_effector"/>
  <joint name="joint1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 -1.0 0.0"/>
    <limit effort="500.0" velocity="20.0" lower="-3.141592653589793" upper="3.141592653589793"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.3 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 -1.0 0.0"/>
    <limit effort="500.0" velocity="20.0" lower="-3.141592653589793" upper="3.141592653589793"/>
  </joint>
  <joint name="end_effector_joint" type="fixed">
    <parent link="link2"/>
    <child link="end_effector"/>
    <origin xyz="0.3 0.0 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <material name="link_grey">
    <color rgba="0.55 0.57 0.6 1.0"/>
  </material>
  <material name="mass_orange">
    <color rgba="0.95 0.45 0.1 1.0"/>
  </material>
  <material name="joint_dark">
    <color rgba="0.15 0.15 0.18 1.0"/>
  </material>
</robot>
