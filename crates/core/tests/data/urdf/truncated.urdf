<?xml version="1.0" encoding="utf-8"?>
<!-- Bad fixture for tests/urdf_errors.rs: the file ends in the middle of the body link,
     as after an interrupted copy. gaitlab must report an XML error naming this file. -->
<robot name="oct1b">
  <link name="body">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="2.341667e-03" ixy="0" ixz="0" iyy="7.7
