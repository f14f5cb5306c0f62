<?xml version="1.0"?>
<robot name="not_a_number">
  <link name="base"/>
  <link name="upper"/>
  <link name="lower"/>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/><origin rpy="0 0 pi/2"/></joint>
</robot>
