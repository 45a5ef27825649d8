<?xml version="1.0"?>
<!--
  planar_two_arm.urdf: the paper's laboratory robot (Table 1), a free-flying body on
  an air-bearing table carrying two two-link arms.

  Every number below is from Table 1 of the paper (mm converted to m):
    base mass 50.0 kg, base inertia 3.2 kg m^2 (about the body centre of mass, z);
    left arm mounted at (148, 148) mm, right arm at (148, -148) mm on the base;
    upper arm: centre of mass (59, +-2) mm, mass 1.92 kg, inertia 0.02 kg m^2;
    lower arm mounted at (305, 0) mm on the upper arm, centre of mass (200, 0) mm,
    mass 0.34 kg, inertia 0.012 kg m^2; endpoint at (295, 0) mm on the lower arm.
  Total mass: 50 + 2 (1.92 + 0.34) = 54.52 kg.

  Conventions (not given by the paper):
  - The body frame origin is the body's centre of mass (Table 1 gives no offset).
  - Every joint turns about +z; a zero angle points the link along the body's +x
    axis. Angles of the left and right arm therefore mirror with opposite signs.
  - Table 1 gives only the in-plane (z) inertias. ixx and iyy are set equal to izz:
    they do not enter planar dynamics, and this keeps each inertia physically valid
    (positive definite, triangle inequality) for users who load the file in 3D.
  - Effort limits (20 N m) are not from the paper; they are generous for the lab's
    limited-angle torque motors and only used by limit-aware QP controllers.
  - Visual elements (pictures only, no effect on the dynamics): the body is the
    uniform square plate with the body's mass and inertia (side sqrt(6 izz / m) =
    0.620 m), 0.12 m thick, under the arms' plane; each link is a cylinder from its
    joint to the next joint (or endpoint).
-->
<robot name="planar_two_arm">
  <material name="body_red"><color rgba="0.62 0.16 0.12 1"/></material>
  <material name="arm_blue"><color rgba="0.16 0.36 0.78 1"/></material>
  <link name="body">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="50.0"/>
      <inertia ixx="3.2" ixy="0" ixz="0" iyy="3.2" iyz="0" izz="3.2"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.08" rpy="0 0 0"/>
      <geometry><box size="0.620 0.620 0.12"/></geometry>
      <material name="body_red"/>
    </visual>
  </link>

  <!-- left arm -->
  <joint name="left_shoulder" type="revolute">
    <parent link="body"/>
    <child link="left_upper_arm"/>
    <origin xyz="0.148 0.148 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="20" velocity="6"/>
  </joint>
  <link name="left_upper_arm">
    <inertial>
      <origin xyz="0.059 0.002 0" rpy="0 0 0"/>
      <mass value="1.92"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/>
    </inertial>
    <visual>
      <origin xyz="0.1525 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.02" length="0.305"/></geometry>
      <material name="arm_blue"/>
    </visual>
  </link>
  <joint name="left_elbow" type="revolute">
    <parent link="left_upper_arm"/>
    <child link="left_lower_arm"/>
    <origin xyz="0.305 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="20" velocity="6"/>
  </joint>
  <link name="left_lower_arm">
    <inertial>
      <origin xyz="0.200 0 0" rpy="0 0 0"/>
      <mass value="0.34"/>
      <inertia ixx="0.012" ixy="0" ixz="0" iyy="0.012" iyz="0" izz="0.012"/>
    </inertial>
    <visual>
      <origin xyz="0.1475 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.015" length="0.295"/></geometry>
      <material name="arm_blue"/>
    </visual>
  </link>
  <joint name="left_tip_joint" type="fixed">
    <parent link="left_lower_arm"/>
    <child link="left_tip"/>
    <origin xyz="0.295 0 0" rpy="0 0 0"/>
  </joint>
  <link name="left_tip"/>

  <!-- right arm -->
  <joint name="right_shoulder" type="revolute">
    <parent link="body"/>
    <child link="right_upper_arm"/>
    <origin xyz="0.148 -0.148 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="20" velocity="6"/>
  </joint>
  <link name="right_upper_arm">
    <inertial>
      <origin xyz="0.059 -0.002 0" rpy="0 0 0"/>
      <mass value="1.92"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/>
    </inertial>
    <visual>
      <origin xyz="0.1525 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.02" length="0.305"/></geometry>
      <material name="arm_blue"/>
    </visual>
  </link>
  <joint name="right_elbow" type="revolute">
    <parent link="right_upper_arm"/>
    <child link="right_lower_arm"/>
    <origin xyz="0.305 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.14159265" upper="3.14159265" effort="20" velocity="6"/>
  </joint>
  <link name="right_lower_arm">
    <inertial>
      <origin xyz="0.200 0 0" rpy="0 0 0"/>
      <mass value="0.34"/>
      <inertia ixx="0.012" ixy="0" ixz="0" iyy="0.012" iyz="0" izz="0.012"/>
    </inertial>
    <visual>
      <origin xyz="0.1475 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.015" length="0.295"/></geometry>
      <material name="arm_blue"/>
    </visual>
  </link>
  <joint name="right_tip_joint" type="fixed">
    <parent link="right_lower_arm"/>
    <child link="right_tip"/>
    <origin xyz="0.295 0 0" rpy="0 0 0"/>
  </joint>
  <link name="right_tip"/>
</robot>
