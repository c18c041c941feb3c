<?xml version="1.0" encoding="utf-8"?>
<!--
  OCT1-b, the eight-legged robot of the gaitlab paper (paper.txt section 3), for gaitlab.

  Where the numbers come from
  ===========================
  No drawing, dimension or mass of OCT1-b is published. Its predecessor OCT-1a is
  described as a body about 50 cm long, about 40 cm wide with the legs extended and
  16 cm high when walking, with two servos per leg; another source gives about 30 cm for
  the length. We take 0.40 m for the BODY, between the two: 0.30 m would put the hips
  0.07 m apart, and with a 0.12 m leg reach a front leg at beta -7 deg and the leg behind
  it at +39 deg would cross (femurs 4 mm apart); 0.11 m between hips clears them by about
  2 cm. So:
    * body box 0.40 m (x) by 0.16 m (y) by 0.05 m (z);
    * hips on the body's side edges, y = +0.08 (left) and -0.08 (right), in the hip plane
      z = 0, at x = +0.165, +0.055, -0.055, -0.165 for legs 1..4: 0.11 m apart, 0.035 m
      from the body ends;
    * leg: coxa (beta servo) 0.03 m, femur 0.09 m outward, tibia 0.12 m down, foot pad
      sphere of radius 0.01 m at the tibia's end;
    * width with legs extended: 0.16 + 2 * (0.03 coxa + 0.09 femur) = 0.40 m, the 40 cm;
    * standing height: the hip sits 0.144 m above the ground at alpha = -10 deg (the
      Table 1 "down" angle), the body top 0.169 m; close to the 16 cm.
  MASSES ARE OUR CHOICE (none is published): 1.0 kg for the body with electronics and
  battery, 0.06 kg per beta servo (hobby servo class), 0.08 kg per leg (femur, tibia and
  the alpha servo), 0.01 kg per foot pad. Total 2.2 kg.
  Inertia tensors are computed from the collision shapes at uniform density (box:
  m/12 (b^2 + c^2), ...; the leg link combines its femur box and tibia cylinder with the
  parallel-axis theorem), not guessed.

  Conventions
  ===========
  Metres, kilograms, radians. Body frame: x forward, y left, z up; origin at the body
  centre, which is also the hip plane (all hips at z = 0).
  Legs L1..L4 on the left (+y), R1..R4 on the right (-y); 1 is the front leg.
  Each leg is a chain
      body -[{L}_beta, revolute]- {L}_coxa -[{L}_alpha, revolute]- {L}_leg
           -[{L}_foot_joint, fixed]- {L}_foot
  The beta joint frame is yawed by +90 deg (left) or -90 deg (right), so that in every
  coxa, leg and foot frame x points OUTWARD from the body, z up. All leg links are
  therefore identical in their own frames; only the hip position and the beta axis sign
  differ between the sides.
    * beta, rotation in the body plane: positive swings the foot FORWARD (+x body) on
      every leg. Left axis (0 0 -1), right axis (0 0 1) in the outward-x frame.
      beta = 0: the leg points straight out sideways.
    * alpha, lift: positive LIFTS the foot (+z) on every leg. Axis (0 -1 0) in the coxa
      frame (outward x, z up). alpha = 0: femur horizontal, tibia vertical.
  Table 1 angles (src/action.rs): beta front in {+39, -7} deg, rear in {+7, -39} deg;
  alpha -10 deg for feet down (codes 1, 2), +35 deg lifted (codes 3, 4).
  Joint limits: beta -45..+45 deg, alpha -20..+45 deg (Table 1 with margin).
  effort 1.5 N m and velocity 5.0 rad/s: a standard hobby servo (about 15 kg cm stall,
  0.2 s per 60 deg); our choice. No <dynamics>: damping and friction are set by the physics
  model, which ignores URDF dynamics anyway (DESIGN.md section 8).
  Every link has an <inertial> (the rapier loader needs it).

  Adjacent legs do not cross at any Table 1 angle: the hips are 0.11 m apart (see above).
-->
<robot name="oct1b">

  <material name="body_grey">
    <color rgba="0.55 0.57 0.60 1.0"/>
  </material>
  <material name="servo_black">
    <color rgba="0.10 0.10 0.10 1.0"/>
  </material>
  <material name="leg_aluminium">
    <color rgba="0.80 0.82 0.85 1.0"/>
  </material>
  <material name="foot_rubber">
    <color rgba="0.20 0.20 0.25 1.0"/>
  </material>

  <!-- Body: frame, electronics and battery as one box, 0.40 x 0.16 x 0.05 m, 1.0 kg
       (chosen, see the header). Centre of mass at the geometric centre.
       ixx = m/12 (0.16^2 + 0.05^2), iyy = m/12 (0.40^2 + 0.05^2), izz = m/12 (0.40^2 + 0.16^2). -->
  <link name="body">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="2.341667e-03" ixy="0" ixz="0" iyy="1.354167e-02" iyz="0" izz="1.546667e-02"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.40 0.16 0.05"/>
      </geometry>
      <material name="body_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.40 0.16 0.05"/>
      </geometry>
    </collision>
  </link>

  <!-- ===================================================================================
       Leg L1 (left, front): hip at x = +0.165, y = +0.08, z = 0.
       =================================================================================== -->
  <!-- beta: yaw +90 deg turns the frame so x points out (+y); axis 0 0 -1
       makes positive beta swing the foot forward (+x body). -->
  <joint name="L1_beta" type="revolute">
    <origin xyz="0.165 0.08 0" rpy="0 0 1.5707963267948966"/>
    <parent link="body"/>
    <child link="L1_coxa"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="1.5" velocity="5.0"/>
  </joint>

  <!-- Coxa: the beta servo and bracket, 0.03 m outward (x) by 0.025 m by 0.03 m, 0.06 kg.
       ixx = m/12 (0.025^2 + 0.03^2), iyy = m/12 (0.03^2 + 0.03^2), izz = m/12 (0.03^2 + 0.025^2). -->
  <link name="L1_coxa">
    <inertial>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="7.625000e-06" ixy="0" ixz="0" iyy="9.000000e-06" iyz="0" izz="7.625000e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.03 0.025 0.03"/>
      </geometry>
      <material name="servo_black"/>
    </visual>
    <collision>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.03 0.025 0.03"/>
      </geometry>
    </collision>
  </link>

  <!-- alpha: 0.03 m out from beta, at the coxa's outer end. Axis (0 -1 0) in the
       outward-x frame: positive alpha turns the femur (+x) up (+z), lifting the foot. -->
  <joint name="L1_alpha" type="revolute">
    <origin xyz="0.03 0 0" rpy="0 0 0"/>
    <parent link="L1_coxa"/>
    <child link="L1_leg"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.3490658503988659" upper="0.7853981633974483" effort="1.5" velocity="5.0"/>
  </joint>

  <!-- Leg: femur box 0.09 m outward (0.09 x 0.02 x 0.015) and tibia cylinder 0.12 m down
       (radius 0.008) from the femur's outer end; 0.08 kg at uniform density over both
       (femur 0.0422 kg, tibia 0.0378 kg). Combined COM (0.066236, 0, -0.028314); inertia
       about it by the parallel-axis theorem (ixz from the femur/tibia offset). -->
  <link name="L1_leg">
    <inertial>
      <origin xyz="0.066236 0 -0.028314" rpy="0 0 0"/>
      <mass value="0.08"/>
      <inertia ixx="1.198803e-04" ixy="0" ixz="5.382954e-05" iyy="1.873612e-04" iyz="0" izz="7.150546e-05"/>
    </inertial>
    <visual name="femur">
      <origin xyz="0.045 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.09 0.02 0.015"/>
      </geometry>
      <material name="leg_aluminium"/>
    </visual>
    <visual name="tibia">
      <origin xyz="0.09 0 -0.06" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.008" length="0.12"/>
      </geometry>
      <material name="leg_aluminium"/>
    </visual>
    <collision name="femur">
      <origin xyz="0.045 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.09 0.02 0.015"/>
      </geometry>
    </collision>
    <collision name="tibia">
      <origin xyz="0.09 0 -0.06" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.008" length="0.12"/>
      </geometry>
    </collision>
  </link>

  <!-- Foot: at the tibia's lower end (0.09 out, 0.12 down from alpha). -->
  <joint name="L1_foot_joint" type="fixed">
    <origin xyz="0.09 0 -0.12" rpy="0 0 0"/>
    <parent link="L1_leg"/>
    <child link="L1_foot"/>
  </joint>

  <!-- Foot pad: sphere of radius 0.01 m centred on the link origin, 0.01 kg;
       i = 2/5 m r^2. The sphere is the contact the stability check and the physics use. -->
  <link name="L1_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="4.000000e-07" ixy="0" ixz="0" iyy="4.000000e-07" iyz="0" izz="4.000000e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.01"/>
      </geometry>
      <material name="foot_rubber"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.01"/>
      </geometry>
    </collision>
  </link>

  <!-- ===================================================================================
       Leg L2 (left, second): hip at x = +0.055, y = +0.08, z = 0.
       =================================================================================== -->
  <!-- beta: yaw +90 deg turns the frame so x points out (+y); axis 0 0 -1
       makes positive beta swing the foot forward (+x body). -->
  <joint name="L2_beta" type="revolute">
    <origin xyz="0.055 0.08 0" rpy="0 0 1.5707963267948966"/>
    <parent link="body"/>
    <child link="L2_coxa"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="1.5" velocity="5.0"/>
  </joint>

  <!-- Coxa: the beta servo and bracket, 0.03 m outward (x) by 0.025 m by 0.03 m, 0.06 kg.
       ixx = m/12 (0.025^2 + 0.03^2), iyy = m/12 (0.03^2 + 0.03^2), izz = m/12 (0.03^2 + 0.025^2). -->
  <link name="L2_coxa">
    <inertial>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="7.625000e-06" ixy="0" ixz="0" iyy="9.000000e-06" iyz="0" izz="7.625000e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.03 0.025 0.03"/>
      </geometry>
      <material name="servo_black"/>
    </visual>
    <collision>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.03 0.025 0.03"/>
      </geometry>
    </collision>
  </link>

  <!-- alpha: 0.03 m out from beta, at the coxa's outer end. Axis (0 -1 0) in the
       outward-x frame: positive alpha turns the femur (+x) up (+z), lifting the foot. -->
  <joint name="L2_alpha" type="revolute">
    <origin xyz="0.03 0 0" rpy="0 0 0"/>
    <parent link="L2_coxa"/>
    <child link="L2_leg"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.3490658503988659" upper="0.7853981633974483" effort="1.5" velocity="5.0"/>
  </joint>

  <!-- Leg: femur box 0.09 m outward (0.09 x 0.02 x 0.015) and tibia cylinder 0.12 m down
       (radius 0.008) from the femur's outer end; 0.08 kg at uniform density over both
       (femur 0.0422 kg, tibia 0.0378 kg). Combined COM (0.066236, 0, -0.028314); inertia
       about it by the parallel-axis theorem (ixz from the femur/tibia offset). -->
  <link name="L2_leg">
    <inertial>
      <origin xyz="0.066236 0 -0.028314" rpy="0 0 0"/>
      <mass value="0.08"/>
      <inertia ixx="1.198803e-04" ixy="0" ixz="5.382954e-05" iyy="1.873612e-04" iyz="0" izz="7.150546e-05"/>
    </inertial>
    <visual name="femur">
      <origin xyz="0.045 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.09 0.02 0.015"/>
      </geometry>
      <material name="leg_aluminium"/>
    </visual>
    <visual name="tibia">
      <origin xyz="0.09 0 -0.06" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.008" length="0.12"/>
      </geometry>
      <material name="leg_aluminium"/>
    </visual>
    <collision name="femur">
      <origin xyz="0.045 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.09 0.02 0.015"/>
      </geometry>
    </collision>
    <collision name="tibia">
      <origin xyz="0.09 0 -0.06" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.008" length="0.12"/>
      </geometry>
    </collision>
  </link>

  <!-- Foot: at the tibia's lower end (0.09 out, 0.12 down from alpha). -->
  <joint name="L2_foot_joint" type="fixed">
    <origin xyz="0.09 0 -0.12" rpy="0 0 0"/>
    <parent link="L2_leg"/>
    <child link="L2_foot"/>
  </joint>

  <!-- Foot pad: sphere of radius 0.01 m centred on the link origin, 0.01 kg;
       i = 2/5 m r^2. The sphere is the contact the stability check and the physics use. -->
  <link name="L2_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="4.000000e-07" ixy="0" ixz="0" iyy="4.000000e-07" iyz="0" izz="4.000000e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.01"/>
      </geometry>
      <material name="foot_rubber"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.01"/>
      </geometry>
    </collision>
  </link>

  <!-- ===================================================================================
       Leg L3 (left, third): hip at x = -0.055, y = +0.08, z = 0.
       =================================================================================== -->
  <!-- beta: yaw +90 deg turns the frame so x points out (+y); axis 0 0 -1
       makes positive beta swing the foot forward (+x body). -->
  <joint name="L3_beta" type="revolute">
    <origin xyz="-0.055 0.08 0" rpy="0 0 1.5707963267948966"/>
    <parent link="body"/>
    <child link="L3_coxa"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="1.5" velocity="5.0"/>
  </joint>

  <!-- Coxa: the beta servo and bracket, 0.03 m outward (x) by 0.025 m by 0.03 m, 0.06 kg.
       ixx = m/12 (0.025^2 + 0.03^2), iyy = m/12 (0.03^2 + 0.03^2), izz = m/12 (0.03^2 + 0.025^2). -->
  <link name="L3_coxa">
    <inertial>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="7.625000e-06" ixy="0" ixz="0" iyy="9.000000e-06" iyz="0" izz="7.625000e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.03 0.025 0.03"/>
      </geometry>
      <material name="servo_black"/>
    </visual>
    <collision>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.03 0.025 0.03"/>
      </geometry>
    </collision>
  </link>

  <!-- alpha: 0.03 m out from beta, at the coxa's outer end. Axis (0 -1 0) in the
       outward-x frame: positive alpha turns the femur (+x) up (+z), lifting the foot. -->
  <joint name="L3_alpha" type="revolute">
    <origin xyz="0.03 0 0" rpy="0 0 0"/>
    <parent link="L3_coxa"/>
    <child link="L3_leg"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.3490658503988659" upper="0.7853981633974483" effort="1.5" velocity="5.0"/>
  </joint>

  <!-- Leg: femur box 0.09 m outward (0.09 x 0.02 x 0.015) and tibia cylinder 0.12 m down
       (radius 0.008) from the femur's outer end; 0.08 kg at uniform density over both
       (femur 0.0422 kg, tibia 0.0378 kg). Combined COM (0.066236, 0, -0.028314); inertia
       about it by the parallel-axis theorem (ixz from the femur/tibia offset). -->
  <link name="L3_leg">
    <inertial>
      <origin xyz="0.066236 0 -0.028314" rpy="0 0 0"/>
      <mass value="0.08"/>
      <inertia ixx="1.198803e-04" ixy="0" ixz="5.382954e-05" iyy="1.873612e-04" iyz="0" izz="7.150546e-05"/>
    </inertial>
    <visual name="femur">
      <origin xyz="0.045 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.09 0.02 0.015"/>
      </geometry>
      <material name="leg_aluminium"/>
    </visual>
    <visual name="tibia">
      <origin xyz="0.09 0 -0.06" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.008" length="0.12"/>
      </geometry>
      <material name="leg_aluminium"/>
    </visual>
    <collision name="femur">
      <origin xyz="0.045 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.09 0.02 0.015"/>
      </geometry>
    </collision>
    <collision name="tibia">
      <origin xyz="0.09 0 -0.06" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.008" length="0.12"/>
      </geometry>
    </collision>
  </link>

  <!-- Foot: at the tibia's lower end (0.09 out, 0.12 down from alpha). -->
  <joint name="L3_foot_joint" type="fixed">
    <origin xyz="0.09 0 -0.12" rpy="0 0 0"/>
    <parent link="L3_leg"/>
    <child link="L3_foot"/>
  </joint>

  <!-- Foot pad: sphere of radius 0.01 m centred on the link origin, 0.01 kg;
       i = 2/5 m r^2. The sphere is the contact the stability check and the physics use. -->
  <link name="L3_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="4.000000e-07" ixy="0" ixz="0" iyy="4.000000e-07" iyz="0" izz="4.000000e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.01"/>
      </geometry>
      <material name="foot_rubber"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.01"/>
      </geometry>
    </collision>
  </link>

  <!-- ===================================================================================
       Leg L4 (left, rear): hip at x = -0.165, y = +0.08, z = 0.
       =================================================================================== -->
  <!-- beta: yaw +90 deg turns the frame so x points out (+y); axis 0 0 -1
       makes positive beta swing the foot forward (+x body). -->
  <joint name="L4_beta" type="revolute">
    <origin xyz="-0.165 0.08 0" rpy="0 0 1.5707963267948966"/>
    <parent link="body"/>
    <child link="L4_coxa"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="1.5" velocity="5.0"/>
  </joint>

  <!-- Coxa: the beta servo and bracket, 0.03 m outward (x) by 0.025 m by 0.03 m, 0.06 kg.
       ixx = m/12 (0.025^2 + 0.03^2), iyy = m/12 (0.03^2 + 0.03^2), izz = m/12 (0.03^2 + 0.025^2). -->
  <link name="L4_coxa">
    <inertial>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="7.625000e-06" ixy="0" ixz="0" iyy="9.000000e-06" iyz="0" izz="7.625000e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.03 0.025 0.03"/>
      </geometry>
      <material name="servo_black"/>
    </visual>
    <collision>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.03 0.025 0.03"/>
      </geometry>
    </collision>
  </link>

  <!-- alpha: 0.03 m out from beta, at the coxa's outer end. Axis (0 -1 0) in the
       outward-x frame: positive alpha turns the femur (+x) up (+z), lifting the foot. -->
  <joint name="L4_alpha" type="revolute">
    <origin xyz="0.03 0 0" rpy="0 0 0"/>
    <parent link="L4_coxa"/>
    <child link="L4_leg"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.3490658503988659" upper="0.7853981633974483" effort="1.5" velocity="5.0"/>
  </joint>

  <!-- Leg: femur box 0.09 m outward (0.09 x 0.02 x 0.015) and tibia cylinder 0.12 m down
       (radius 0.008) from the femur's outer end; 0.08 kg at uniform density over both
       (femur 0.0422 kg, tibia 0.0378 kg). Combined COM (0.066236, 0, -0.028314); inertia
       about it by the parallel-axis theorem (ixz from the femur/tibia offset). -->
  <link name="L4_leg">
    <inertial>
      <origin xyz="0.066236 0 -0.028314" rpy="0 0 0"/>
      <mass value="0.08"/>
      <inertia ixx="1.198803e-04" ixy="0" ixz="5.382954e-05" iyy="1.873612e-04" iyz="0" izz="7.150546e-05"/>
    </inertial>
    <visual name="femur">
      <origin xyz="0.045 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.09 0.02 0.015"/>
      </geometry>
      <material name="leg_aluminium"/>
    </visual>
    <visual name="tibia">
      <origin xyz="0.09 0 -0.06" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.008" length="0.12"/>
      </geometry>
      <material name="leg_aluminium"/>
    </visual>
    <collision name="femur">
      <origin xyz="0.045 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.09 0.02 0.015"/>
      </geometry>
    </collision>
    <collision name="tibia">
      <origin xyz="0.09 0 -0.06" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.008" length="0.12"/>
      </geometry>
    </collision>
  </link>

  <!-- Foot: at the tibia's lower end (0.09 out, 0.12 down from alpha). -->
  <joint name="L4_foot_joint" type="fixed">
    <origin xyz="0.09 0 -0.12" rpy="0 0 0"/>
    <parent link="L4_leg"/>
    <child link="L4_foot"/>
  </joint>

  <!-- Foot pad: sphere of radius 0.01 m centred on the link origin, 0.01 kg;
       i = 2/5 m r^2. The sphere is the contact the stability check and the physics use. -->
  <link name="L4_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="4.000000e-07" ixy="0" ixz="0" iyy="4.000000e-07" iyz="0" izz="4.000000e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.01"/>
      </geometry>
      <material name="foot_rubber"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.01"/>
      </geometry>
    </collision>
  </link>

  <!-- ===================================================================================
       Leg R1 (right, front): hip at x = +0.165, y = -0.08, z = 0.
       =================================================================================== -->
  <!-- beta: yaw -90 deg turns the frame so x points out (-y); axis 0 0 1
       makes positive beta swing the foot forward (+x body). -->
  <joint name="R1_beta" type="revolute">
    <origin xyz="0.165 -0.08 0" rpy="0 0 -1.5707963267948966"/>
    <parent link="body"/>
    <child link="R1_coxa"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="1.5" velocity="5.0"/>
  </joint>

  <!-- Coxa: the beta servo and bracket, 0.03 m outward (x) by 0.025 m by 0.03 m, 0.06 kg.
       ixx = m/12 (0.025^2 + 0.03^2), iyy = m/12 (0.03^2 + 0.03^2), izz = m/12 (0.03^2 + 0.025^2). -->
  <link name="R1_coxa">
    <inertial>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="7.625000e-06" ixy="0" ixz="0" iyy="9.000000e-06" iyz="0" izz="7.625000e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.03 0.025 0.03"/>
      </geometry>
      <material name="servo_black"/>
    </visual>
    <collision>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.03 0.025 0.03"/>
      </geometry>
    </collision>
  </link>

  <!-- alpha: 0.03 m out from beta, at the coxa's outer end. Axis (0 -1 0) in the
       outward-x frame: positive alpha turns the femur (+x) up (+z), lifting the foot. -->
  <joint name="R1_alpha" type="revolute">
    <origin xyz="0.03 0 0" rpy="0 0 0"/>
    <parent link="R1_coxa"/>
    <child link="R1_leg"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.3490658503988659" upper="0.7853981633974483" effort="1.5" velocity="5.0"/>
  </joint>

  <!-- Leg: femur box 0.09 m outward (0.09 x 0.02 x 0.015) and tibia cylinder 0.12 m down
       (radius 0.008) from the femur's outer end; 0.08 kg at uniform density over both
       (femur 0.0422 kg, tibia 0.0378 kg). Combined COM (0.066236, 0, -0.028314); inertia
       about it by the parallel-axis theorem (ixz from the femur/tibia offset). -->
  <link name="R1_leg">
    <inertial>
      <origin xyz="0.066236 0 -0.028314" rpy="0 0 0"/>
      <mass value="0.08"/>
      <inertia ixx="1.198803e-04" ixy="0" ixz="5.382954e-05" iyy="1.873612e-04" iyz="0" izz="7.150546e-05"/>
    </inertial>
    <visual name="femur">
      <origin xyz="0.045 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.09 0.02 0.015"/>
      </geometry>
      <material name="leg_aluminium"/>
    </visual>
    <visual name="tibia">
      <origin xyz="0.09 0 -0.06" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.008" length="0.12"/>
      </geometry>
      <material name="leg_aluminium"/>
    </visual>
    <collision name="femur">
      <origin xyz="0.045 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.09 0.02 0.015"/>
      </geometry>
    </collision>
    <collision name="tibia">
      <origin xyz="0.09 0 -0.06" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.008" length="0.12"/>
      </geometry>
    </collision>
  </link>

  <!-- Foot: at the tibia's lower end (0.09 out, 0.12 down from alpha). -->
  <joint name="R1_foot_joint" type="fixed">
    <origin xyz="0.09 0 -0.12" rpy="0 0 0"/>
    <parent link="R1_leg"/>
    <child link="R1_foot"/>
  </joint>

  <!-- Foot pad: sphere of radius 0.01 m centred on the link origin, 0.01 kg;
       i = 2/5 m r^2. The sphere is the contact the stability check and the physics use. -->
  <link name="R1_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="4.000000e-07" ixy="0" ixz="0" iyy="4.000000e-07" iyz="0" izz="4.000000e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.01"/>
      </geometry>
      <material name="foot_rubber"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.01"/>
      </geometry>
    </collision>
  </link>

  <!-- ===================================================================================
       Leg R2 (right, second): hip at x = +0.055, y = -0.08, z = 0.
       =================================================================================== -->
  <!-- beta: yaw -90 deg turns the frame so x points out (-y); axis 0 0 1
       makes positive beta swing the foot forward (+x body). -->
  <joint name="R2_beta" type="revolute">
    <origin xyz="0.055 -0.08 0" rpy="0 0 -1.5707963267948966"/>
    <parent link="body"/>
    <child link="R2_coxa"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="1.5" velocity="5.0"/>
  </joint>

  <!-- Coxa: the beta servo and bracket, 0.03 m outward (x) by 0.025 m by 0.03 m, 0.06 kg.
       ixx = m/12 (0.025^2 + 0.03^2), iyy = m/12 (0.03^2 + 0.03^2), izz = m/12 (0.03^2 + 0.025^2). -->
  <link name="R2_coxa">
    <inertial>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="7.625000e-06" ixy="0" ixz="0" iyy="9.000000e-06" iyz="0" izz="7.625000e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.03 0.025 0.03"/>
      </geometry>
      <material name="servo_black"/>
    </visual>
    <collision>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.03 0.025 0.03"/>
      </geometry>
    </collision>
  </link>

  <!-- alpha: 0.03 m out from beta, at the coxa's outer end. Axis (0 -1 0) in the
       outward-x frame: positive alpha turns the femur (+x) up (+z), lifting the foot. -->
  <joint name="R2_alpha" type="revolute">
    <origin xyz="0.03 0 0" rpy="0 0 0"/>
    <parent link="R2_coxa"/>
    <child link="R2_leg"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.3490658503988659" upper="0.7853981633974483" effort="1.5" velocity="5.0"/>
  </joint>

  <!-- Leg: femur box 0.09 m outward (0.09 x 0.02 x 0.015) and tibia cylinder 0.12 m down
       (radius 0.008) from the femur's outer end; 0.08 kg at uniform density over both
       (femur 0.0422 kg, tibia 0.0378 kg). Combined COM (0.066236, 0, -0.028314); inertia
       about it by the parallel-axis theorem (ixz from the femur/tibia offset). -->
  <link name="R2_leg">
    <inertial>
      <origin xyz="0.066236 0 -0.028314" rpy="0 0 0"/>
      <mass value="0.08"/>
      <inertia ixx="1.198803e-04" ixy="0" ixz="5.382954e-05" iyy="1.873612e-04" iyz="0" izz="7.150546e-05"/>
    </inertial>
    <visual name="femur">
      <origin xyz="0.045 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.09 0.02 0.015"/>
      </geometry>
      <material name="leg_aluminium"/>
    </visual>
    <visual name="tibia">
      <origin xyz="0.09 0 -0.06" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.008" length="0.12"/>
      </geometry>
      <material name="leg_aluminium"/>
    </visual>
    <collision name="femur">
      <origin xyz="0.045 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.09 0.02 0.015"/>
      </geometry>
    </collision>
    <collision name="tibia">
      <origin xyz="0.09 0 -0.06" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.008" length="0.12"/>
      </geometry>
    </collision>
  </link>

  <!-- Foot: at the tibia's lower end (0.09 out, 0.12 down from alpha). -->
  <joint name="R2_foot_joint" type="fixed">
    <origin xyz="0.09 0 -0.12" rpy="0 0 0"/>
    <parent link="R2_leg"/>
    <child link="R2_foot"/>
  </joint>

  <!-- Foot pad: sphere of radius 0.01 m centred on the link origin, 0.01 kg;
       i = 2/5 m r^2. The sphere is the contact the stability check and the physics use. -->
  <link name="R2_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="4.000000e-07" ixy="0" ixz="0" iyy="4.000000e-07" iyz="0" izz="4.000000e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.01"/>
      </geometry>
      <material name="foot_rubber"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.01"/>
      </geometry>
    </collision>
  </link>

  <!-- ===================================================================================
       Leg R3 (right, third): hip at x = -0.055, y = -0.08, z = 0.
       =================================================================================== -->
  <!-- beta: yaw -90 deg turns the frame so x points out (-y); axis 0 0 1
       makes positive beta swing the foot forward (+x body). -->
  <joint name="R3_beta" type="revolute">
    <origin xyz="-0.055 -0.08 0" rpy="0 0 -1.5707963267948966"/>
    <parent link="body"/>
    <child link="R3_coxa"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="1.5" velocity="5.0"/>
  </joint>

  <!-- Coxa: the beta servo and bracket, 0.03 m outward (x) by 0.025 m by 0.03 m, 0.06 kg.
       ixx = m/12 (0.025^2 + 0.03^2), iyy = m/12 (0.03^2 + 0.03^2), izz = m/12 (0.03^2 + 0.025^2). -->
  <link name="R3_coxa">
    <inertial>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="7.625000e-06" ixy="0" ixz="0" iyy="9.000000e-06" iyz="0" izz="7.625000e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.03 0.025 0.03"/>
      </geometry>
      <material name="servo_black"/>
    </visual>
    <collision>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.03 0.025 0.03"/>
      </geometry>
    </collision>
  </link>

  <!-- alpha: 0.03 m out from beta, at the coxa's outer end. Axis (0 -1 0) in the
       outward-x frame: positive alpha turns the femur (+x) up (+z), lifting the foot. -->
  <joint name="R3_alpha" type="revolute">
    <origin xyz="0.03 0 0" rpy="0 0 0"/>
    <parent link="R3_coxa"/>
    <child link="R3_leg"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.3490658503988659" upper="0.7853981633974483" effort="1.5" velocity="5.0"/>
  </joint>

  <!-- Leg: femur box 0.09 m outward (0.09 x 0.02 x 0.015) and tibia cylinder 0.12 m down
       (radius 0.008) from the femur's outer end; 0.08 kg at uniform density over both
       (femur 0.0422 kg, tibia 0.0378 kg). Combined COM (0.066236, 0, -0.028314); inertia
       about it by the parallel-axis theorem (ixz from the femur/tibia offset). -->
  <link name="R3_leg">
    <inertial>
      <origin xyz="0.066236 0 -0.028314" rpy="0 0 0"/>
      <mass value="0.08"/>
      <inertia ixx="1.198803e-04" ixy="0" ixz="5.382954e-05" iyy="1.873612e-04" iyz="0" izz="7.150546e-05"/>
    </inertial>
    <visual name="femur">
      <origin xyz="0.045 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.09 0.02 0.015"/>
      </geometry>
      <material name="leg_aluminium"/>
    </visual>
    <visual name="tibia">
      <origin xyz="0.09 0 -0.06" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.008" length="0.12"/>
      </geometry>
      <material name="leg_aluminium"/>
    </visual>
    <collision name="femur">
      <origin xyz="0.045 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.09 0.02 0.015"/>
      </geometry>
    </collision>
    <collision name="tibia">
      <origin xyz="0.09 0 -0.06" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.008" length="0.12"/>
      </geometry>
    </collision>
  </link>

  <!-- Foot: at the tibia's lower end (0.09 out, 0.12 down from alpha). -->
  <joint name="R3_foot_joint" type="fixed">
    <origin xyz="0.09 0 -0.12" rpy="0 0 0"/>
    <parent link="R3_leg"/>
    <child link="R3_foot"/>
  </joint>

  <!-- Foot pad: sphere of radius 0.01 m centred on the link origin, 0.01 kg;
       i = 2/5 m r^2. The sphere is the contact the stability check and the physics use. -->
  <link name="R3_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="4.000000e-07" ixy="0" ixz="0" iyy="4.000000e-07" iyz="0" izz="4.000000e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.01"/>
      </geometry>
      <material name="foot_rubber"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.01"/>
      </geometry>
    </collision>
  </link>

  <!-- ===================================================================================
       Leg R4 (right, rear): hip at x = -0.165, y = -0.08, z = 0.
       =================================================================================== -->
  <!-- beta: yaw -90 deg turns the frame so x points out (-y); axis 0 0 1
       makes positive beta swing the foot forward (+x body). -->
  <joint name="R4_beta" type="revolute">
    <origin xyz="-0.165 -0.08 0" rpy="0 0 -1.5707963267948966"/>
    <parent link="body"/>
    <child link="R4_coxa"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7853981633974483" upper="0.7853981633974483" effort="1.5" velocity="5.0"/>
  </joint>

  <!-- Coxa: the beta servo and bracket, 0.03 m outward (x) by 0.025 m by 0.03 m, 0.06 kg.
       ixx = m/12 (0.025^2 + 0.03^2), iyy = m/12 (0.03^2 + 0.03^2), izz = m/12 (0.03^2 + 0.025^2). -->
  <link name="R4_coxa">
    <inertial>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <mass value="0.06"/>
      <inertia ixx="7.625000e-06" ixy="0" ixz="0" iyy="9.000000e-06" iyz="0" izz="7.625000e-06"/>
    </inertial>
    <visual>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.03 0.025 0.03"/>
      </geometry>
      <material name="servo_black"/>
    </visual>
    <collision>
      <origin xyz="0.015 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.03 0.025 0.03"/>
      </geometry>
    </collision>
  </link>

  <!-- alpha: 0.03 m out from beta, at the coxa's outer end. Axis (0 -1 0) in the
       outward-x frame: positive alpha turns the femur (+x) up (+z), lifting the foot. -->
  <joint name="R4_alpha" type="revolute">
    <origin xyz="0.03 0 0" rpy="0 0 0"/>
    <parent link="R4_coxa"/>
    <child link="R4_leg"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.3490658503988659" upper="0.7853981633974483" effort="1.5" velocity="5.0"/>
  </joint>

  <!-- Leg: femur box 0.09 m outward (0.09 x 0.02 x 0.015) and tibia cylinder 0.12 m down
       (radius 0.008) from the femur's outer end; 0.08 kg at uniform density over both
       (femur 0.0422 kg, tibia 0.0378 kg). Combined COM (0.066236, 0, -0.028314); inertia
       about it by the parallel-axis theorem (ixz from the femur/tibia offset). -->
  <link name="R4_leg">
    <inertial>
      <origin xyz="0.066236 0 -0.028314" rpy="0 0 0"/>
      <mass value="0.08"/>
      <inertia ixx="1.198803e-04" ixy="0" ixz="5.382954e-05" iyy="1.873612e-04" iyz="0" izz="7.150546e-05"/>
    </inertial>
    <visual name="femur">
      <origin xyz="0.045 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.09 0.02 0.015"/>
      </geometry>
      <material name="leg_aluminium"/>
    </visual>
    <visual name="tibia">
      <origin xyz="0.09 0 -0.06" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.008" length="0.12"/>
      </geometry>
      <material name="leg_aluminium"/>
    </visual>
    <collision name="femur">
      <origin xyz="0.045 0 0" rpy="0 0 0"/>
      <geometry>
        <box size="0.09 0.02 0.015"/>
      </geometry>
    </collision>
    <collision name="tibia">
      <origin xyz="0.09 0 -0.06" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.008" length="0.12"/>
      </geometry>
    </collision>
  </link>

  <!-- Foot: at the tibia's lower end (0.09 out, 0.12 down from alpha). -->
  <joint name="R4_foot_joint" type="fixed">
    <origin xyz="0.09 0 -0.12" rpy="0 0 0"/>
    <parent link="R4_leg"/>
    <child link="R4_foot"/>
  </joint>

  <!-- Foot pad: sphere of radius 0.01 m centred on the link origin, 0.01 kg;
       i = 2/5 m r^2. The sphere is the contact the stability check and the physics use. -->
  <link name="R4_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="4.000000e-07" ixy="0" ixz="0" iyy="4.000000e-07" iyz="0" izz="4.000000e-07"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.01"/>
      </geometry>
      <material name="foot_rubber"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <sphere radius="0.01"/>
      </geometry>
    </collision>
  </link>

</robot>
