<?xml version="1.0"?>
<!--
  Franka Emika Panda arm with the Franka Hand, written for this simulator from published data:
  * kinematics: Franka's published parameters (docs "Robot and interface specifications",
    Craig's convention: d1 = 0.333, d3 = 0.316, a4 = 0.0825, a5 = -0.0825, d5 = 0.384,
    a7 = 0.088, flange d = 0.107; hand rotated -45 deg about the flange z, TCP 0.1034 m ahead;
    fingers 0.0584 m below the hand frame), expressed as URDF joint origins;
  * joint position, velocity and torque limits: Franka's published limits for the Panda;
  * inertial parameters of links 1-7: the identified, physically consistent set published by
    Gaz, Cognetti, Oliva, Robuffo Giordano, De Luca, "Dynamic Identification of the Franka Emika
    Panda Robot With Retrieval of Feasible Parameters Using Penalty-Based Optimization",
    IEEE RA-L 2019; link 0, the hand (0.73 kg) and the fingers (0.015 kg) as Franka publishes
    them in its robot description;
  * collision geometry: primitives (cylinders, spheres, boxes) sized to the real link envelopes,
    about 6 cm radius along the arm, the hand as a 0.2 m box, box finger pads.
  The gripper stroke is 0-0.08 m (0-0.04 m per finger).
-->
<robot name="panda">
  <material name="panda_white"><color rgba="0.93 0.93 0.92 1"/></material>
  <material name="panda_dark"><color rgba="0.22 0.22 0.24 1"/></material>
  <material name="panda_finger"><color rgba="0.30 0.30 0.32 1"/></material>

  <link name="panda_link0">
    <inertial>
      <origin xyz="-0.041018 -0.00014 0.049974" rpy="0 0 0"/>
      <mass value="0.629769"/>
      <inertia ixx="0.00315" ixy="8.2904e-07" ixz="0.00015" iyy="0.00388" iyz="8.2299e-06" izz="0.004285"/>
    </inertial>
    <visual><origin xyz="0 0 0.07" rpy="0 0 0"/><geometry><cylinder radius="0.075" length="0.14"/></geometry><material name="panda_white"/></visual>
    <visual><origin xyz="-0.085 0 0.045" rpy="0 0 0"/><geometry><box size="0.11 0.13 0.09"/></geometry><material name="panda_dark"/></visual>
    <collision><origin xyz="0 0 0.07" rpy="0 0 0"/><geometry><cylinder radius="0.075" length="0.14"/></geometry></collision>
    <collision><origin xyz="-0.085 0 0.045" rpy="0 0 0"/><geometry><box size="0.11 0.13 0.09"/></geometry></collision>
  </link>

  <joint name="panda_joint1" type="revolute">
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.1750" effort="87"/>
  </joint>

  <link name="panda_link1">
    <inertial>
      <origin xyz="0.003875 0.002081 -0.04762" rpy="0 0 0"/>
      <mass value="4.970684"/>
      <inertia ixx="0.70337" ixy="-0.000139" ixz="0.006772" iyy="0.70661" iyz="0.019169" izz="0.009117"/>
    </inertial>
    <visual><origin xyz="0 0 -0.11" rpy="0 0 0"/><geometry><cylinder radius="0.065" length="0.16"/></geometry><material name="panda_white"/></visual>
    <visual><origin xyz="0 0 0" rpy="1.5707963268 0 0"/><geometry><cylinder radius="0.065" length="0.13"/></geometry><material name="panda_white"/></visual>
    <collision><origin xyz="0 0 -0.11" rpy="0 0 0"/><geometry><cylinder radius="0.065" length="0.16"/></geometry></collision>
    <collision><origin xyz="0 0 0" rpy="1.5707963268 0 0"/><geometry><cylinder radius="0.065" length="0.13"/></geometry></collision>
  </link>

  <joint name="panda_joint2" type="revolute">
    <origin xyz="0 0 0" rpy="-1.5707963268 0 0"/>
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" velocity="2.1750" effort="87"/>
  </joint>

  <link name="panda_link2">
    <inertial>
      <origin xyz="-0.003141 -0.02872 0.003495" rpy="0 0 0"/>
      <mass value="0.646926"/>
      <inertia ixx="0.007962" ixy="-0.003925" ixz="0.010254" iyy="0.02811" iyz="0.000704" izz="0.025995"/>
    </inertial>
    <visual><origin xyz="0 -0.14 0" rpy="1.5707963268 0 0"/><geometry><cylinder radius="0.06" length="0.18"/></geometry><material name="panda_white"/></visual>
    <collision><origin xyz="0 -0.14 0" rpy="1.5707963268 0 0"/><geometry><cylinder radius="0.06" length="0.18"/></geometry></collision>
  </link>

  <joint name="panda_joint3" type="revolute">
    <origin xyz="0 -0.316 0" rpy="1.5707963268 0 0"/>
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.1750" effort="87"/>
  </joint>

  <link name="panda_link3">
    <inertial>
      <origin xyz="0.027518 0.039252 -0.066502" rpy="0 0 0"/>
      <mass value="3.228604"/>
      <inertia ixx="0.037242" ixy="-0.004761" ixz="-0.011396" iyy="0.036155" iyz="-0.012805" izz="0.01083"/>
    </inertial>
    <visual><origin xyz="0 0 -0.05" rpy="0 0 0"/><geometry><cylinder radius="0.06" length="0.1"/></geometry><material name="panda_white"/></visual>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.063"/></geometry><material name="panda_white"/></visual>
    <visual><origin xyz="0.0825 0 0" rpy="1.5707963268 0 0"/><geometry><cylinder radius="0.06" length="0.12"/></geometry><material name="panda_dark"/></visual>
    <collision><origin xyz="0 0 -0.05" rpy="0 0 0"/><geometry><cylinder radius="0.06" length="0.1"/></geometry></collision>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><sphere radius="0.063"/></geometry></collision>
    <collision><origin xyz="0.0825 0 0" rpy="1.5707963268 0 0"/><geometry><cylinder radius="0.06" length="0.12"/></geometry></collision>
  </link>

  <joint name="panda_joint4" type="revolute">
    <origin xyz="0.0825 0 0" rpy="1.5707963268 0 0"/>
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" velocity="2.1750" effort="87"/>
  </joint>

  <link name="panda_link4">
    <inertial>
      <origin xyz="-0.05317 0.104419 0.027454" rpy="0 0 0"/>
      <mass value="3.587895"/>
      <inertia ixx="0.025853" ixy="0.007796" ixz="-0.001332" iyy="0.019552" iyz="0.008641" izz="0.028323"/>
    </inertial>
    <visual><origin xyz="-0.0825 0.085 0" rpy="0 0 0"/><geometry><sphere radius="0.06"/></geometry><material name="panda_white"/></visual>
    <visual><origin xyz="-0.041 0.0425 0" rpy="0 0 0"/><geometry><box size="0.0825 0.085 0.11"/></geometry><material name="panda_white"/></visual>
    <collision><origin xyz="-0.0825 0.085 0" rpy="0 0 0"/><geometry><sphere radius="0.06"/></geometry></collision>
    <collision><origin xyz="-0.041 0.0425 0" rpy="0 0 0"/><geometry><box size="0.0825 0.085 0.11"/></geometry></collision>
  </link>

  <joint name="panda_joint5" type="revolute">
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963268 0 0"/>
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.6100" effort="12"/>
  </joint>

  <link name="panda_link5">
    <inertial>
      <origin xyz="-0.011953 0.041065 -0.038437" rpy="0 0 0"/>
      <mass value="1.225946"/>
      <inertia ixx="0.035549" ixy="-0.002117" ixz="-0.004037" iyy="0.029474" iyz="0.000229" izz="0.008627"/>
    </inertial>
    <visual><origin xyz="0 0 -0.17" rpy="0 0 0"/><geometry><cylinder radius="0.055" length="0.22"/></geometry><material name="panda_white"/></visual>
    <collision><origin xyz="0 0 -0.17" rpy="0 0 0"/><geometry><cylinder radius="0.055" length="0.22"/></geometry></collision>
  </link>

  <joint name="panda_joint6" type="revolute">
    <origin xyz="0 0 0" rpy="1.5707963268 0 0"/>
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" velocity="2.6100" effort="12"/>
  </joint>

  <link name="panda_link6">
    <inertial>
      <origin xyz="0.060149 -0.014117 -0.010517" rpy="0 0 0"/>
      <mass value="1.666555"/>
      <inertia ixx="0.001964" ixy="0.000109" ixz="-0.001158" iyy="0.004354" iyz="0.000341" izz="0.005433"/>
    </inertial>
    <visual><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.06" length="0.11"/></geometry><material name="panda_dark"/></visual>
    <visual><origin xyz="0.044 0 0" rpy="0 1.5707963268 0"/><geometry><cylinder radius="0.05" length="0.088"/></geometry><material name="panda_white"/></visual>
    <collision><origin xyz="0 0 0" rpy="0 0 0"/><geometry><cylinder radius="0.06" length="0.11"/></geometry></collision>
    <collision><origin xyz="0.044 0 0" rpy="0 1.5707963268 0"/><geometry><cylinder radius="0.05" length="0.088"/></geometry></collision>
  </link>

  <joint name="panda_joint7" type="revolute">
    <origin xyz="0.088 0 0" rpy="1.5707963268 0 0"/>
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" velocity="2.6100" effort="12"/>
  </joint>

  <link name="panda_link7">
    <inertial>
      <origin xyz="0.010517 -0.004252 0.061597" rpy="0 0 0"/>
      <mass value="0.735522"/>
      <inertia ixx="0.012516" ixy="-0.000428" ixz="-0.001196" iyy="0.010027" iyz="-0.000741" izz="0.004815"/>
    </inertial>
    <visual><origin xyz="0 0 0.03" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.12"/></geometry><material name="panda_white"/></visual>
    <visual><origin xyz="0 0 0.097" rpy="0 0 0"/><geometry><cylinder radius="0.04" length="0.02"/></geometry><material name="panda_dark"/></visual>
    <collision><origin xyz="0 0 0.03" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.12"/></geometry></collision>
    <collision><origin xyz="0 0 0.097" rpy="0 0 0"/><geometry><cylinder radius="0.04" length="0.02"/></geometry></collision>
  </link>

  <joint name="panda_joint8" type="fixed">
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
    <parent link="panda_link7"/>
    <child link="panda_link8"/>
  </joint>

  <link name="panda_link8"/>

  <joint name="panda_hand_joint" type="fixed">
    <origin xyz="0 0 0" rpy="0 0 -0.7853981634"/>
    <parent link="panda_link8"/>
    <child link="panda_hand"/>
  </joint>

  <link name="panda_hand">
    <inertial>
      <origin xyz="-0.01 0 0.03" rpy="0 0 0"/>
      <mass value="0.73"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.0025" iyz="0" izz="0.0017"/>
    </inertial>
    <visual><origin xyz="0 0 0.0315" rpy="0 0 0"/><geometry><box size="0.06 0.2 0.053"/></geometry><material name="panda_white"/></visual>
    <visual><origin xyz="0 0 0.006" rpy="0 0 0"/><geometry><cylinder radius="0.035" length="0.012"/></geometry><material name="panda_dark"/></visual>
    <collision><origin xyz="0 0 0.0315" rpy="0 0 0"/><geometry><box size="0.06 0.2 0.053"/></geometry></collision>
  </link>

  <joint name="panda_hand_tcp_joint" type="fixed">
    <origin xyz="0 0 0.1034" rpy="0 0 0"/>
    <parent link="panda_hand"/>
    <child link="panda_hand_tcp"/>
  </joint>

  <link name="panda_hand_tcp"/>

  <joint name="panda_finger_joint1" type="prismatic">
    <origin xyz="0 0 0.0584" rpy="0 0 0"/>
    <parent link="panda_hand"/>
    <child link="panda_leftfinger"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="0.04" velocity="0.05" effort="70"/>
  </joint>

  <link name="panda_leftfinger">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="2.375e-06" ixy="0" ixz="0" iyy="2.375e-06" iyz="0" izz="7.5e-07"/>
    </inertial>
    <visual><origin xyz="0 0.0085 0.027" rpy="0 0 0"/><geometry><box size="0.02 0.017 0.054"/></geometry><material name="panda_finger"/></visual>
    <collision><origin xyz="0 0.0085 0.027" rpy="0 0 0"/><geometry><box size="0.02 0.017 0.054"/></geometry></collision>
  </link>

  <joint name="panda_finger_joint2" type="prismatic">
    <origin xyz="0 0 0.0584" rpy="0 0 0"/>
    <parent link="panda_hand"/>
    <child link="panda_rightfinger"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.0" upper="0.04" velocity="0.05" effort="70"/>
  </joint>

  <link name="panda_rightfinger">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.015"/>
      <inertia ixx="2.375e-06" ixy="0" ixz="0" iyy="2.375e-06" iyz="0" izz="7.5e-07"/>
    </inertial>
    <visual><origin xyz="0 -0.0085 0.027" rpy="0 0 0"/><geometry><box size="0.02 0.017 0.054"/></geometry><material name="panda_finger"/></visual>
    <collision><origin xyz="0 -0.0085 0.027" rpy="0 0 0"/><geometry><box size="0.02 0.017 0.054"/></geometry></collision>
  </link>
</robot>
