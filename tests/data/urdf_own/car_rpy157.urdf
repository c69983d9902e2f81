<?xml version="1.0"?>
<!-- A front-steered car whose chassis frame is turned by rpy="0 0 1.57" (not exactly pi/2).
     Written for agv-mj's importer tests. In the chassis frame the car drives along -y (its left is +x):
     wheelbase 2.6 m, track 1.6 m, wheel radius 0.3 m, steering hinges at the front wheels. -->
<robot name="car_rpy157">
  <link name="base_link"/>
  <joint name="base_to_chassis" type="fixed">
    <parent link="base_link"/><child link="chassis"/>
    <origin xyz="0 0 0.3" rpy="0 0 1.57"/>
  </joint>
  <link name="chassis">
    <inertial><origin xyz="0 0 0.2"/><mass value="1400"/><inertia ixx="500" iyy="2000" izz="2200" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 0.4"/><geometry><box size="1.6 4.0 0.6"/></geometry></collision>
  </link>

  <joint name="rear_left_wheel_joint" type="continuous">
    <parent link="chassis"/><child link="rear_left_wheel"/>
    <origin xyz="0.8 1.3 0" rpy="0 1.5707963267948966 0"/><axis xyz="0 0 1"/>
  </joint>
  <link name="rear_left_wheel">
    <inertial><mass value="20"/><inertia ixx="0.6" iyy="0.6" izz="0.9" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><cylinder radius="0.3" length="0.2"/></geometry></collision>
  </link>
  <joint name="rear_right_wheel_joint" type="continuous">
    <parent link="chassis"/><child link="rear_right_wheel"/>
    <origin xyz="-0.8 1.3 0" rpy="0 1.5707963267948966 0"/><axis xyz="0 0 1"/>
  </joint>
  <link name="rear_right_wheel">
    <inertial><mass value="20"/><inertia ixx="0.6" iyy="0.6" izz="0.9" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><cylinder radius="0.3" length="0.2"/></geometry></collision>
  </link>

  <joint name="front_left_steer_joint" type="revolute">
    <parent link="chassis"/><child link="front_left_knuckle"/>
    <origin xyz="0.8 -1.3 0"/><axis xyz="0 0 1"/><limit lower="-0.6" upper="0.6" effort="100" velocity="1"/>
  </joint>
  <link name="front_left_knuckle"><inertial><mass value="5"/><inertia ixx="0.05" iyy="0.05" izz="0.05" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="front_left_wheel_joint" type="continuous">
    <parent link="front_left_knuckle"/><child link="front_left_wheel"/>
    <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/><axis xyz="0 0 1"/>
  </joint>
  <link name="front_left_wheel">
    <inertial><mass value="20"/><inertia ixx="0.6" iyy="0.6" izz="0.9" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><cylinder radius="0.3" length="0.2"/></geometry></collision>
  </link>
  <joint name="front_right_steer_joint" type="revolute">
    <parent link="chassis"/><child link="front_right_knuckle"/>
    <origin xyz="-0.8 -1.3 0"/><axis xyz="0 0 1"/><limit lower="-0.6" upper="0.6" effort="100" velocity="1"/>
  </joint>
  <link name="front_right_knuckle"><inertial><mass value="5"/><inertia ixx="0.05" iyy="0.05" izz="0.05" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="front_right_wheel_joint" type="continuous">
    <parent link="front_right_knuckle"/><child link="front_right_wheel"/>
    <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/><axis xyz="0 0 1"/>
  </joint>
  <link name="front_right_wheel">
    <inertial><mass value="20"/><inertia ixx="0.6" iyy="0.6" izz="0.9" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><cylinder radius="0.3" length="0.2"/></geometry></collision>
  </link>

  <transmission name="t_rl"><type>transmission_interface/SimpleTransmission</type><joint name="rear_left_wheel_joint"/></transmission>
  <transmission name="t_rr"><type>transmission_interface/SimpleTransmission</type><joint name="rear_right_wheel_joint"/></transmission>
  <transmission name="t_fl"><type>transmission_interface/SimpleTransmission</type><joint name="front_left_steer_joint"/></transmission>
  <transmission name="t_fr"><type>transmission_interface/SimpleTransmission</type><joint name="front_right_steer_joint"/></transmission>
</robot>
