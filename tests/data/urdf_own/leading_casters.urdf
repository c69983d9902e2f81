<?xml version="1.0"?>
<!-- A differential-drive base with two swivel casters in front whose wheels lead their swivel axes
     by 0.03 m (as a URDF at zero joint angles often shows them). Written for agv-mj's importer tests.
     Drive wheels at x = 0, y = +-0.20, radius 0.08; swivels at x = 0.35, y = +-0.15, 0.05 m above
     the caster wheel centres; caster wheels radius 0.03 at x = 0.38. A suspension joint (prismatic)
     carries each drive wheel. -->
<robot name="leading_casters">
  <link name="base_link">
    <inertial><origin xyz="0.1 0 0.15"/><mass value="25"/><inertia ixx="0.5" iyy="0.6" izz="0.8" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="left_suspension" type="prismatic"><parent link="base_link"/><child link="left_hub"/><origin xyz="0 0.20 0.08"/><axis xyz="0 0 1"/><limit lower="-0.01" upper="0.01" effort="100" velocity="1"/></joint>
  <link name="left_hub"><inertial><mass value="0.5"/><inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="left_wheel_joint" type="continuous"><parent link="left_hub"/><child link="left_wheel"/><origin rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/></joint>
  <link name="left_wheel"><inertial><mass value="1"/><inertia ixx="0.002" iyy="0.002" izz="0.003" ixy="0" ixz="0" iyz="0"/></inertial><collision><geometry><cylinder radius="0.08" length="0.03"/></geometry></collision></link>
  <joint name="right_suspension" type="prismatic"><parent link="base_link"/><child link="right_hub"/><origin xyz="0 -0.20 0.08"/><axis xyz="0 0 1"/><limit lower="-0.01" upper="0.01" effort="100" velocity="1"/></joint>
  <link name="right_hub"><inertial><mass value="0.5"/><inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="right_wheel_joint" type="continuous"><parent link="right_hub"/><child link="right_wheel"/><origin rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/></joint>
  <link name="right_wheel"><inertial><mass value="1"/><inertia ixx="0.002" iyy="0.002" izz="0.003" ixy="0" ixz="0" iyz="0"/></inertial><collision><geometry><cylinder radius="0.08" length="0.03"/></geometry></collision></link>

  <joint name="left_caster_swivel" type="continuous"><parent link="base_link"/><child link="left_fork"/><origin xyz="0.35 0.15 0.08"/><axis xyz="0 0 1"/></joint>
  <link name="left_fork"><inertial><mass value="0.2"/><inertia ixx="0.0001" iyy="0.0001" izz="0.0001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="left_caster_wheel" type="continuous"><parent link="left_fork"/><child link="left_caster"/><origin xyz="0.03 0 -0.05" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/></joint>
  <link name="left_caster"><inertial><mass value="0.1"/><inertia ixx="0.00002" iyy="0.00002" izz="0.00004" ixy="0" ixz="0" iyz="0"/></inertial><collision><geometry><cylinder radius="0.03" length="0.02"/></geometry></collision></link>
  <joint name="right_caster_swivel" type="continuous"><parent link="base_link"/><child link="right_fork"/><origin xyz="0.35 -0.15 0.08"/><axis xyz="0 0 1"/></joint>
  <link name="right_fork"><inertial><mass value="0.2"/><inertia ixx="0.0001" iyy="0.0001" izz="0.0001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="right_caster_wheel" type="continuous"><parent link="right_fork"/><child link="right_caster"/><origin xyz="0.03 0 -0.05" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/></joint>
  <link name="right_caster"><inertial><mass value="0.1"/><inertia ixx="0.00002" iyy="0.00002" izz="0.00004" ixy="0" ixz="0" iyz="0"/></inertial><collision><geometry><cylinder radius="0.03" length="0.02"/></geometry></collision></link>

  <transmission name="t_l"><type>transmission_interface/SimpleTransmission</type><joint name="left_wheel_joint"/></transmission>
  <transmission name="t_r"><type>transmission_interface/SimpleTransmission</type><joint name="right_wheel_joint"/></transmission>
</robot>
