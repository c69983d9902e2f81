<?xml version="1.0"?>
<!-- A four-module swerve base whose wheels sit 0.09 m inboard of their steering axes.
     Written for agv-mj's importer tests. Modules (steering axes) at x = +-0.30, y = +-0.25;
     wheel centres at y = +-0.16 (inboard), radius 0.05 m, steering axes 0.04 m above the wheel centres. -->
<robot name="swerve_inboard">
  <link name="base_link">
    <inertial><origin xyz="0 0 0.15"/><mass value="40"/><inertia ixx="1" iyy="1.5" izz="2" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 0.15"/><geometry><box size="0.8 0.6 0.1"/></geometry></collision>
  </link>
  <!-- module: steering joint, then the wheel joint with the wheel's offset -->
  <joint name="fl_steer" type="continuous"><parent link="base_link"/><child link="fl_module"/><origin xyz="0.30 0.25 0.09"/><axis xyz="0 0 1"/></joint>
  <link name="fl_module"><inertial><mass value="1"/><inertia ixx="0.002" iyy="0.002" izz="0.002" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="fl_drive" type="continuous"><parent link="fl_module"/><child link="fl_wheel"/><origin xyz="0 -0.09 -0.04" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/></joint>
  <link name="fl_wheel"><inertial><mass value="0.8"/><inertia ixx="0.0006" iyy="0.0006" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial><collision><geometry><cylinder radius="0.05" length="0.04"/></geometry></collision></link>

  <joint name="fr_steer" type="continuous"><parent link="base_link"/><child link="fr_module"/><origin xyz="0.30 -0.25 0.09"/><axis xyz="0 0 1"/></joint>
  <link name="fr_module"><inertial><mass value="1"/><inertia ixx="0.002" iyy="0.002" izz="0.002" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="fr_drive" type="continuous"><parent link="fr_module"/><child link="fr_wheel"/><origin xyz="0 0.09 -0.04" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/></joint>
  <link name="fr_wheel"><inertial><mass value="0.8"/><inertia ixx="0.0006" iyy="0.0006" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial><collision><geometry><cylinder radius="0.05" length="0.04"/></geometry></collision></link>

  <joint name="rl_steer" type="continuous"><parent link="base_link"/><child link="rl_module"/><origin xyz="-0.30 0.25 0.09"/><axis xyz="0 0 1"/></joint>
  <link name="rl_module"><inertial><mass value="1"/><inertia ixx="0.002" iyy="0.002" izz="0.002" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="rl_drive" type="continuous"><parent link="rl_module"/><child link="rl_wheel"/><origin xyz="0 -0.09 -0.04" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/></joint>
  <link name="rl_wheel"><inertial><mass value="0.8"/><inertia ixx="0.0006" iyy="0.0006" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial><collision><geometry><cylinder radius="0.05" length="0.04"/></geometry></collision></link>

  <joint name="rr_steer" type="continuous"><parent link="base_link"/><child link="rr_module"/><origin xyz="-0.30 -0.25 0.09"/><axis xyz="0 0 1"/></joint>
  <link name="rr_module"><inertial><mass value="1"/><inertia ixx="0.002" iyy="0.002" izz="0.002" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="rr_drive" type="continuous"><parent link="rr_module"/><child link="rr_wheel"/><origin xyz="0 0.09 -0.04" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/></joint>
  <link name="rr_wheel"><inertial><mass value="0.8"/><inertia ixx="0.0006" iyy="0.0006" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial><collision><geometry><cylinder radius="0.05" length="0.04"/></geometry></collision></link>
</robot>
