<?xml version="1.0"?>
<robot name="cycle">
  <link name="base"/>
  <link name="upper"/>
  <link name="lower"/>
  <joint name="a" type="revolute"><parent link="upper"/><child link="lower"/></joint>
  <joint name="b" type="revolute"><parent link="lower"/><child link="upper"/></joint>
</robot>
