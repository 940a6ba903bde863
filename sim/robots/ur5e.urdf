<?xml version="1.0"?>
<!--
  A six-axis UR5e-class arm without a gripper: the second, differently built arm that the URDF
  loader is tested with (6 joints, one of them continuous, offsets along the joint axes).
  * kinematics: Universal Robots' published DH table for the UR5e
    (d1 = 0.1625, a2 = -0.425, a3 = -0.3922, d4 = 0.1333, d5 = 0.0997, d6 = 0.0996,
    alpha = pi/2, 0, 0, pi/2, -pi/2, 0), written as URDF joint origins: the frame of link i is DH
    frame i-1 turned by joint i, so each origin is the previous DH row;
  * masses and centres of mass: the same published table (COMs moved from DH frame i into the
    link frame); inertias: uniform cylinders of the link's size (the table gives none);
  * limits: +-2 pi (the wrist's last joint continuous), 180 deg/s, 150 N m (base, shoulder,
    elbow) and 28 N m (wrists).
-->
<robot name="ur5e">
  <material name="ur_grey"><color rgba="0.62 0.64 0.67 1"/></material>
  <material name="ur_blue"><color rgba="0.20 0.45 0.75 1"/></material>

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.045" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.00833" ixy="0" ixz="0" iyy="0.00833" iyz="0" izz="0.01125"/>
    </inertial>
    <visual><origin xyz="0 0 0.045"/><geometry><cylinder radius="0.075" length="0.09"/></geometry><material name="ur_grey"/></visual>
    <collision><origin xyz="0 0 0.045"/><geometry><cylinder radius="0.075" length="0.09"/></geometry></collision>
  </link>

  <joint name="shoulder_pan_joint" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="shoulder_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" velocity="3.1416" effort="150"/>
  </joint>

  <link name="shoulder_link">
    <inertial>
      <origin xyz="0 -0.00193 0.13689" rpy="0 0 0"/>
      <mass value="3.761"/>
      <inertia ixx="0.01044" ixy="0" ixz="0" iyy="0.01044" iyz="0" izz="0.00677"/>
    </inertial>
    <visual><origin xyz="0 0 0.14"/><geometry><cylinder radius="0.06" length="0.12"/></geometry><material name="ur_blue"/></visual>
    <collision><origin xyz="0 0 0.14"/><geometry><cylinder radius="0.06" length="0.12"/></geometry></collision>
  </link>

  <joint name="shoulder_lift_joint" type="revolute">
    <origin xyz="0 0 0.1625" rpy="1.5707963268 0 0"/>
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" velocity="3.1416" effort="150"/>
  </joint>

  <link name="upper_arm_link">
    <inertial>
      <origin xyz="-0.2125 0 0.11336" rpy="0 0 0"/>
      <mass value="8.058"/>
      <inertia ixx="0.0145" ixy="0" ixz="0" iyy="0.1285" iyz="0" izz="0.1285"/>
    </inertial>
    <visual><origin xyz="0 0 0.07"/><geometry><cylinder radius="0.06" length="0.14"/></geometry><material name="ur_blue"/></visual>
    <visual><origin xyz="-0.2125 0 0.138" rpy="0 1.5707963268 0"/><geometry><cylinder radius="0.054" length="0.425"/></geometry><material name="ur_grey"/></visual>
    <collision><origin xyz="0 0 0.07"/><geometry><cylinder radius="0.06" length="0.14"/></geometry></collision>
    <collision><origin xyz="-0.2125 0 0.138" rpy="0 1.5707963268 0"/><geometry><cylinder radius="0.054" length="0.425"/></geometry></collision>
  </link>

  <joint name="elbow_joint" type="revolute">
    <origin xyz="-0.425 0 0" rpy="0 0 0"/>
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1416" upper="3.1416" velocity="3.1416" effort="150"/>
  </joint>

  <link name="forearm_link">
    <inertial>
      <origin xyz="-0.2422 0 0.0265" rpy="0 0 0"/>
      <mass value="2.846"/>
      <inertia ixx="0.00356" ixy="0" ixz="0" iyy="0.03823" iyz="0" izz="0.03823"/>
    </inertial>
    <visual><origin xyz="0 0 0.07"/><geometry><cylinder radius="0.055" length="0.12"/></geometry><material name="ur_blue"/></visual>
    <visual><origin xyz="-0.196 0 0.01" rpy="0 1.5707963268 0"/><geometry><cylinder radius="0.045" length="0.392"/></geometry><material name="ur_grey"/></visual>
    <collision><origin xyz="0 0 0.07"/><geometry><cylinder radius="0.055" length="0.12"/></geometry></collision>
    <collision><origin xyz="-0.196 0 0.01" rpy="0 1.5707963268 0"/><geometry><cylinder radius="0.045" length="0.392"/></geometry></collision>
  </link>

  <joint name="wrist_1_joint" type="revolute">
    <origin xyz="-0.3922 0 0" rpy="0 0 0"/>
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" velocity="3.1416" effort="28"/>
  </joint>

  <link name="wrist_1_link">
    <inertial>
      <origin xyz="0 -0.01634 0.1315" rpy="0 0 0"/>
      <mass value="1.37"/>
      <inertia ixx="0.002338" ixy="0" ixz="0" iyy="0.002338" iyz="0" izz="0.001387"/>
    </inertial>
    <visual><origin xyz="0 0 0.12"/><geometry><cylinder radius="0.045" length="0.09"/></geometry><material name="ur_blue"/></visual>
    <collision><origin xyz="0 0 0.12"/><geometry><cylinder radius="0.045" length="0.09"/></geometry></collision>
  </link>

  <joint name="wrist_2_joint" type="revolute">
    <origin xyz="0 0 0.1333" rpy="1.5707963268 0 0"/>
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" velocity="3.1416" effort="28"/>
  </joint>

  <link name="wrist_2_link">
    <inertial>
      <origin xyz="0 0.01634 0.0979" rpy="0 0 0"/>
      <mass value="1.3"/>
      <inertia ixx="0.002218" ixy="0" ixz="0" iyy="0.002218" iyz="0" izz="0.001316"/>
    </inertial>
    <visual><origin xyz="0 0 0.09"/><geometry><cylinder radius="0.045" length="0.09"/></geometry><material name="ur_blue"/></visual>
    <collision><origin xyz="0 0 0.09"/><geometry><cylinder radius="0.045" length="0.09"/></geometry></collision>
  </link>

  <joint name="wrist_3_joint" type="continuous">
    <origin xyz="0 0 0.0997" rpy="-1.5707963268 0 0"/>
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <axis xyz="0 0 1"/>
    <limit velocity="3.1416" effort="28"/>
  </joint>

  <link name="wrist_3_link">
    <inertial>
      <origin xyz="0 0 0.098441" rpy="0 0 0"/>
      <mass value="0.365"/>
      <inertia ixx="0.0002334" ixy="0" ixz="0" iyy="0.0002334" iyz="0" izz="0.0003696"/>
    </inertial>
    <visual><origin xyz="0 0 0.08"/><geometry><cylinder radius="0.045" length="0.04"/></geometry><material name="ur_grey"/></visual>
    <collision><origin xyz="0 0 0.08"/><geometry><cylinder radius="0.045" length="0.04"/></geometry></collision>
  </link>

  <joint name="flange_joint" type="fixed">
    <origin xyz="0 0 0.0996" rpy="0 0 0"/>
    <parent link="wrist_3_link"/>
    <child link="flange"/>
  </joint>

  <link name="flange"/>
</robot>
