<?xml version="1.0" encoding="utf-8"?>
<!-- Bad fixture for tests/urdf_errors.rs: a valid URDF with a body and no legs.
     gaitlab must reject it naming the first missing leg joint, L1_beta. -->
<robot name="oct1b_body_only">
  <link name="body">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="2.341667e-03" ixy="0" ixz="0" iyy="7.708333e-03" iyz="0" izz="9.633333e-03"/>
    </inertial>
    <collision>
      <geometry>
        <box size="0.30 0.16 0.05"/>
      </geometry>
    </collision>
  </link>
</robot>
