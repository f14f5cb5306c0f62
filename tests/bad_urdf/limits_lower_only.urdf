<?xml version="1.0"?>
<robot name="limits_lower_only">
  <link name="base"/>
  <link name="upper"/>
  <link name="lower"/>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/><limit lower="-1" velocity="1"/></joint>
</robot>
