<?xml version="1.0"?>
<robot name="only_fixed">
  <link name="base"/>
  <link name="upper"/>
  <link name="lower"/>
  <joint name="weld" type="fixed"><parent link="base"/><child link="upper"/></joint>
</robot>
