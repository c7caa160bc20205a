<?xml version="1.0"?>
<!-- A kinematic 7-DOF arm (iiwa-like link lengths) written for ferrobot-kin tests: no closed form, DLS only. -->
<robot name="arm7">
  <link name="base"/>
  <joint name="joint1" type="revolute"><parent link="base"/><child link="link1"/><origin xyz="0 0 0.1575" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-2.96" upper="2.96" effort="100" velocity="1.5"/></joint>
  <link name="link1"/>
  <joint name="joint2" type="revolute"><parent link="link1"/><child link="link2"/><origin xyz="0 0 0.1575" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-2.09" upper="2.09" effort="100" velocity="1.5"/></joint>
  <link name="link2"/>
  <joint name="joint3" type="revolute"><parent link="link2"/><child link="link3"/><origin xyz="0 0 0.2025" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-2.96" upper="2.96" effort="100" velocity="1.5"/></joint>
  <link name="link3"/>
  <joint name="joint4" type="revolute"><parent link="link3"/><child link="link4"/><origin xyz="0 0 0.2045" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-2.09" upper="2.09" effort="100" velocity="1.5"/></joint>
  <link name="link4"/>
  <joint name="joint5" type="revolute"><parent link="link4"/><child link="link5"/><origin xyz="0 0 0.2155" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-2.96" upper="2.96" effort="100" velocity="1.5"/></joint>
  <link name="link5"/>
  <joint name="joint6" type="revolute"><parent link="link5"/><child link="link6"/><origin xyz="0 0 0.1845" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-2.09" upper="2.09" effort="100" velocity="1.5"/></joint>
  <link name="link6"/>
  <joint name="joint7" type="revolute"><parent link="link6"/><child link="link7"/><origin xyz="0 0 0.2155" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3.05" upper="3.05" effort="100" velocity="1.5"/></joint>
  <link name="link7"/>
  <joint name="flange" type="fixed"><parent link="link7"/><child link="tool"/><origin xyz="0 0 0.081" rpy="0 0 0"/></joint>
  <link name="tool"/>
</robot>
