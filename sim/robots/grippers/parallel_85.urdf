<?xml version="1.0"?>
<!--
  A two-finger parallel gripper of the Robotiq 2F-85 class, to be attached at an arm's flange
  (sim::robot_spec attaches it to the UR5e). From the manufacturer's published figures: 85 mm
  stroke, 0.925 kg, grip force 20-235 N, closing speed 20-150 mm/s. Modelled with boxes of its
  size: the body 0.07 x 0.12 x 0.09 m, two fingers sliding apart along y (as the Panda's do, so
  the planner's yaw means the same for both), 0..42.5 mm each, 117 N and 75 mm/s per finger.
  The tool centre point gripper_tcp lies between the fingertips, 9 mm above their ends, with z
  pointing out of the gripper.
-->
<robot name="parallel_85">
  <material name="gripper_dark"><color rgba="0.18 0.18 0.20 1"/></material>
  <material name="gripper_pad"><color rgba="0.35 0.35 0.38 1"/></material>

  <link name="gripper_base">
    <inertial>
      <origin xyz="0 0 0.045" rpy="0 0 0"/>
      <mass value="0.825"/>
      <inertia ixx="0.00155" ixy="0" ixz="0" iyy="0.00090" iyz="0" izz="0.00133"/>
    </inertial>
    <visual><origin xyz="0 0 0.045"/><geometry><box size="0.07 0.12 0.09"/></geometry><material name="gripper_dark"/></visual>
    <collision><origin xyz="0 0 0.045"/><geometry><box size="0.07 0.12 0.09"/></geometry></collision>
  </link>

  <joint name="gripper_tcp_joint" type="fixed">
    <origin xyz="0 0 0.126" rpy="0 0 0"/>
    <parent link="gripper_base"/>
    <child link="gripper_tcp"/>
  </joint>

  <link name="gripper_tcp"/>

  <joint name="gripper_finger_joint1" type="prismatic">
    <origin xyz="0 0 0.09" rpy="0 0 0"/>
    <parent link="gripper_base"/>
    <child link="gripper_leftfinger"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.0425" velocity="0.075" effort="117"/>
  </joint>

  <link name="gripper_leftfinger">
    <inertial>
      <origin xyz="0 0.006 0.0225" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="9.0e-06" ixy="0" ixz="0" iyy="1.0e-05" iyz="0" izz="2.3e-06"/>
    </inertial>
    <visual><origin xyz="0 0.006 0.0225"/><geometry><box size="0.02 0.012 0.045"/></geometry><material name="gripper_pad"/></visual>
    <collision><origin xyz="0 0.006 0.0225"/><geometry><box size="0.02 0.012 0.045"/></geometry></collision>
  </link>

  <joint name="gripper_finger_joint2" type="prismatic">
    <origin xyz="0 0 0.09" rpy="0 0 0"/>
    <parent link="gripper_base"/>
    <child link="gripper_rightfinger"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="0.0425" velocity="0.075" effort="117"/>
  </joint>

  <link name="gripper_rightfinger">
    <inertial>
      <origin xyz="0 -0.006 0.0225" rpy="0 0 0"/>
      <mass value="0.05"/>
      <inertia ixx="9.0e-06" ixy="0" ixz="0" iyy="1.0e-05" iyz="0" izz="2.3e-06"/>
    </inertial>
    <visual><origin xyz="0 -0.006 0.0225"/><geometry><box size="0.02 0.012 0.045"/></geometry><material name="gripper_pad"/></visual>
    <collision><origin xyz="0 -0.006 0.0225"/><geometry><box size="0.02 0.012 0.045"/></geometry></collision>
  </link>
</robot>
