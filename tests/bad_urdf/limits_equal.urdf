<?xml version="1.0"?>
<robot name="limits_equal">
  <link name="base"/>
  <link name="upper"/>
  <link name="lower"/>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/><limit lower="0.5" upper="0.5" velocity="1"/></joint>
</robot>
