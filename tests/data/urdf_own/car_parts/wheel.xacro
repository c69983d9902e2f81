<?xml version="1.0"?>
<!-- Wheel macros for car.urdf.xacro (found through $(find car_parts)). -->
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:macro name="wheel" params="name parent x y z">
    <joint name="${name}_wheel_joint" type="continuous">
      <parent link="${parent}"/><child link="${name}_wheel"/>
      <origin xyz="${x} ${y} ${z}" rpy="${-pi/2} 0 0"/><axis xyz="0 0 1"/>
    </joint>
    <link name="${name}_wheel">
      <inertial><mass value="20"/><inertia ixx="0.6" iyy="0.6" izz="0.9" ixy="0" ixz="0" iyz="0"/></inertial>
      <collision><geometry><cylinder radius="${r}" length="0.2"/></geometry></collision>
    </link>
  </xacro:macro>
  <xacro:macro name="steered_wheel" params="name x y">
    <joint name="${name}_steer_joint" type="revolute">
      <parent link="base_link"/><child link="${name}_knuckle"/>
      <origin xyz="${x} ${y} ${r}"/><axis xyz="0 0 1"/><limit lower="-0.6" upper="0.6" effort="100" velocity="1"/>
    </joint>
    <link name="${name}_knuckle"><inertial><mass value="5"/><inertia ixx="0.05" iyy="0.05" izz="0.05" ixy="0" ixz="0" iyz="0"/></inertial></link>
    <xacro:wheel name="${name}" parent="${name}_knuckle" x="0" y="0" z="0"/>
  </xacro:macro>
</robot>
