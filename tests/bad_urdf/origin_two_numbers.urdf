<?xml version="1.0"?>
<robot name="origin_two_numbers">
  <link name="base"/>
  <link name="upper"/>
  <link name="lower"/>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/><origin xyz="0 0"/></joint>
</robot>
