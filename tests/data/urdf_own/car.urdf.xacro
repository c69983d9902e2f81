<?xml version="1.0"?>
<!-- The car of car_rpy157.urdf as a xacro source (exactly pi/2 this time), with the track as an argument.
     Written for agv-mj's importer tests. -->
<robot name="car_xacro" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="track" default="1.6"/>
  <xacro:property name="track" value="$(arg track)"/>
  <xacro:property name="wheelbase" value="2.6"/>
  <xacro:property name="r" value="0.3"/>
  <xacro:include filename="$(find car_parts)/wheel.xacro"/>
  <link name="base_link">
    <inertial><origin xyz="0 0 0.5"/><mass value="1400"/><inertia ixx="500" iyy="2000" izz="2200" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <xacro:wheel name="rear_left" parent="base_link" x="${-wheelbase/2}" y="${track/2}" z="${r}"/>
  <xacro:wheel name="rear_right" parent="base_link" x="${-wheelbase/2}" y="${-track/2}" z="${r}"/>
  <xacro:steered_wheel name="front_left" x="${wheelbase/2}" y="${track/2}"/>
  <xacro:steered_wheel name="front_right" x="${wheelbase/2}" y="${-track/2}"/>
</robot>
