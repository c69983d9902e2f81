<?xml version="1.0"?>
<!-- A display-only differential-drive description: its wheels are on fixed joints.
     Written for agv-mj's importer tests. Wheels at x = 0, y = +-0.15, radius 0.06; a ball caster
     (sphere radius 0.02) at x = -0.2. -->
<robot name="fixed_wheels">
  <link name="base_link">
    <inertial><origin xyz="-0.05 0 0.1"/><mass value="8"/><inertia ixx="0.1" iyy="0.1" izz="0.12" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="left_wheel_joint" type="fixed"><parent link="base_link"/><child link="left_wheel"/><origin xyz="0 0.15 0.06" rpy="-1.5707963267948966 0 0"/></joint>
  <link name="left_wheel"><inertial><mass value="0.4"/><inertia ixx="0.0004" iyy="0.0004" izz="0.0007" ixy="0" ixz="0" iyz="0"/></inertial><collision><geometry><cylinder radius="0.06" length="0.025"/></geometry></collision></link>
  <joint name="right_wheel_joint" type="fixed"><parent link="base_link"/><child link="right_wheel"/><origin xyz="0 -0.15 0.06" rpy="-1.5707963267948966 0 0"/></joint>
  <link name="right_wheel"><inertial><mass value="0.4"/><inertia ixx="0.0004" iyy="0.0004" izz="0.0007" ixy="0" ixz="0" iyz="0"/></inertial><collision><geometry><cylinder radius="0.06" length="0.025"/></geometry></collision></link>
  <joint name="caster_joint" type="fixed"><parent link="base_link"/><child link="caster_ball"/><origin xyz="-0.2 0 0.02"/></joint>
  <link name="caster_ball"><inertial><mass value="0.05"/><inertia ixx="0.00001" iyy="0.00001" izz="0.00001" ixy="0" ixz="0" iyz="0"/></inertial><collision><geometry><sphere radius="0.02"/></geometry></collision></link>
</robot>
