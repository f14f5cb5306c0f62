<?xml version="1.0"?>
<robot name="origins_overflow">
  <link name="base"/>
  <link name="upper"/>
  <link name="lower"/>
  <joint name="fix1" type="fixed"><parent link="base"/><child link="upper"/><origin xyz="1e308 0 0"/></joint>
  <joint name="fix2" type="fixed"><parent link="upper"/><child link="lower"/><origin xyz="1e308 0 0"/></joint>
  <link name="fore"/>
  <joint name="elbow" type="revolute"><parent link="lower"/><child link="fore"/><origin xyz="1e308 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1"/></joint>
</robot>
