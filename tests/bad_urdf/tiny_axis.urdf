<?xml version="1.0"?>
<robot name="tiny_axis">
  <link name="base"/>
  <link name="upper"/>
  <link name="lower"/>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/><axis xyz="0 1e-12 0"/></joint>
</robot>
