<?xml version="1.0"?>
<robot name="reserved_name">
  <link name="base"/>
  <link name="upper"/>
  <link name="lower"/>
  <joint name="Q" type="revolute"><parent link="base"/><child link="upper"/></joint>
</robot>
