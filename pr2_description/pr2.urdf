<?xml version="1.0"?>
<!--
  Willow Garage PR2, simplified for PyBullet and Pinocchio (ROSCo-LCM).
  Written from the figures in docs/pr2.md (pr2_description 1.13.1); primitive shapes only.

  Kept as in the reference: joint names, parent/child links, origins, axes, position limits,
  velocity limits (already x0.6 VELOCITY_LIMIT_SCALE), effort limits, damping, link masses and CoMs.
  Inertias are those of the primitive shapes. Every link has an <inertial> so that PyBullet keeps
  it as its own link (frames such as the tool and optical frames must be addressable).

  Simplifications (docs/pr2.md §Model):
  - No casters or wheels: the simulator moves the whole base (holonomic x, y, yaw). Their mass
    (4 x 3.473082 + 8 x 0.44036 = 17.415 kg) is booked on base_link, so the total stays near the
    URDF sum. The base box (0.65 x 0.65 x 0.23, the URDF's own base_size) has its bottom at
    base_link z = 0, i.e. 0.051 m above the floor: the base does not rest on the floor.
    It is 0.23 (not 0.29) high so that the base laser at z 0.252 sees over it.
  - Collision boxes of the torso and the shoulder_pan links are cut at the bottom (the mesh hulls
    reach down to the laser plane), so that the base laser plane is free of the robot itself.
  - No tilting laser, bellow kept as a box, no forearm cameras, no side plates.
  - GRIPPER: the real gripper is a revolute linkage (one actuated finger joint, three mimic joints,
    a fictitious gap joint). Here each finger is ONE prismatic joint along the palm's y axis:
    s_gripper_l_finger_joint moves the l finger toward +y, s_gripper_r_finger_joint moves the
    r finger toward -y, each 0 to 0.045 m, so the gap between the pads is the sum (0 to 0.09 m,
    the real gap range). The joint origins are those of the real finger joints (0.07691, +-0.01, 0);
    each finger carries a fixed fingertip link at (0.09137, +-0.005, 0) (the real tip joint origin,
    y 0.00495 rounded to 0.005 so that the pads meet exactly at gap 0). The fingertip frames follow
    the reference convention (parallel to the palm; x along the finger; for the l tip -y is the
    grasping face and the r tip is its mirror in y). Fingertip box 0.057 x 0.022 x 0.022 spans
    x -0.026..0.031, z -0.011..0.011 and, for the l tip, y -0.015..0.007: its inner face y = -0.015
    carries the 5 x 3 pressure pad of reference 6b. At gap 0 the tip frames are at palm
    (0.16828, +-0.015, 0), the pads span palm x 0.1678..0.1978 and the tool frame (0.18, 0, 0) lies
    between them. There is no s_gripper_joint.
-->
<robot name="pr2">
  <material name="white"><color rgba="0.9 0.9 0.9 1"/></material>
  <material name="grey"><color rgba="0.55 0.55 0.58 1"/></material>
  <material name="dark"><color rgba="0.2 0.2 0.22 1"/></material>
  <material name="red"><color rgba="0.75 0.12 0.12 1"/></material>
  <material name="black"><color rgba="0.05 0.05 0.05 1"/></material>
  <link name="base_footprint">  <!-- root, on the floor below base_link -->
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <link name="base_link">  <!-- 116 kg + casters and wheels (17.415 kg); base box + spine column -->
    <inertial>
      <origin xyz="-0.053037 0 0.138347" rpy="0 0 0"/>
      <mass value="133.415208"/>
      <inertia ixx="5.28547" ixy="0" ixz="0" iyy="5.28547" iyz="0" izz="9.39465"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.115" rpy="0 0 0"/>
      <geometry><box size="0.65 0.65 0.23"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.115" rpy="0 0 0"/>
      <geometry><box size="0.65 0.65 0.23"/></geometry>
    </collision>
    <visual>
      <origin xyz="-0.15 0 0.515" rpy="0 0 0"/>
      <geometry><box size="0.25 0.35 0.57"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="-0.15 0 0.515" rpy="0 0 0"/>
      <geometry><box size="0.25 0.35 0.57"/></geometry>
    </collision>
  </link>
  <joint name="base_footprint_joint" type="fixed">
    <parent link="base_footprint"/>
    <child link="base_link"/>
    <origin xyz="0 0 0.051" rpy="0 0 0"/>
  </joint>
  <link name="base_laser_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="base_laser_joint" type="fixed">
    <parent link="base_link"/>
    <child link="base_laser_link"/>
    <origin xyz="0.275 0 0.252" rpy="0 0 0"/>
  </joint>
  <link name="base_bellow_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.0189083" ixy="0" ixz="0" iyy="0.00770833" iyz="0" izz="0.0116167"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.05 0.37 0.3"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.05 0.37 0.3"/></geometry>
    </collision>
  </link>
  <joint name="base_bellow_joint" type="fixed">
    <parent link="base_link"/>
    <child link="base_bellow_link"/>
    <origin xyz="-0.29 0 0.8" rpy="0 0 0"/>
  </joint>
  <link name="torso_lift_link">
    <inertial>
      <origin xyz="-0.1 0 -0.0885" rpy="0 0 0"/>
      <mass value="36.248046"/>
      <inertia ixx="1.98729" ixy="0" ixz="0" iyy="1.62209" iyz="0" izz="1.33181"/>
    </inertial>
    <visual>
      <origin xyz="-0.088 0 0.007" rpy="0 0 0"/>
      <geometry><box size="0.4 0.53 0.614"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="-0.088 0 0.007" rpy="0 0 0"/>
      <geometry><box size="0.4 0.53 0.614"/></geometry>
    </collision>
  </link>
  <joint name="torso_lift_joint" type="prismatic">
    <parent link="base_link"/>
    <child link="torso_lift_link"/>
    <origin xyz="-0.05 0 0.739675" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="0.33" velocity="0.013" effort="10000"/>
    <dynamics damping="20000"/>
  </joint>
  <link name="imu_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="imu_joint" type="fixed">
    <parent link="torso_lift_link"/>
    <child link="imu_link"/>
    <origin xyz="-0.02977 -0.1497 0.164" rpy="0 3.141593 0"/>
  </joint>
  <link name="head_pan_link">
    <inertial>
      <origin xyz="0.010907 0.031693 0.090507" rpy="0 0 0"/>
      <mass value="6.339"/>
      <inertia ixx="0.0659784" ixy="0" ixz="0" iyy="0.0475953" iyz="0" izz="0.0898025"/>
    </inertial>
    <visual>
      <origin xyz="0.016 0 0.007" rpy="0 0 0"/>
      <geometry><box size="0.26 0.32 0.15"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0.016 0 0.007" rpy="0 0 0"/>
      <geometry><box size="0.26 0.32 0.15"/></geometry>
    </collision>
  </link>
  <joint name="head_pan_joint" type="revolute">
    <parent link="torso_lift_link"/>
    <child link="head_pan_link"/>
    <origin xyz="-0.01707 0 0.38145" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.007" upper="3.007" velocity="6" effort="2.645"/>
    <dynamics damping="0.5"/>
  </joint>
  <link name="head_tilt_link">
    <inertial>
      <origin xyz="0.001716 -0.019556 0.055002" rpy="0 0 0"/>
      <mass value="4.479"/>
      <inertia ixx="0.0359066" ixy="0" ixz="0" iyy="0.029748" iyz="0" izz="0.056622"/>
    </inertial>
    <visual>
      <origin xyz="-0.051 0 0.101" rpy="0 0 0"/>
      <geometry><box size="0.26 0.29 0.11"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="-0.051 0 0.101" rpy="0 0 0"/>
      <geometry><box size="0.26 0.29 0.11"/></geometry>
    </collision>
  </link>
  <joint name="head_tilt_joint" type="revolute">
    <parent link="head_pan_link"/>
    <child link="head_tilt_link"/>
    <origin xyz="0.068 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.471238" upper="1.39626" velocity="5" effort="18"/>
    <dynamics damping="10"/>
  </joint>
  <link name="head_plate_frame">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="head_plate_frame_joint" type="fixed">
    <parent link="head_tilt_link"/>
    <child link="head_plate_frame"/>
    <origin xyz="0.0232 0 0.0645" rpy="0 0 0"/>
  </joint>
  <link name="head_mount_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <!-- KINECT1 bracket: the macro's hard-coded origin (-0.138, 0, 0.091) -->
  <joint name="head_mount_joint" type="fixed">
    <parent link="head_plate_frame"/>
    <child link="head_mount_link"/>
    <origin xyz="-0.138 0 0.091" rpy="0 0 0"/>
  </joint>
  <link name="head_mount_kinect_ir_link">  <!-- Kinect body behind the lens plane (x < -0.005), so the cameras never see it -->
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
    <visual>
      <origin xyz="-0.035 -0.0125 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.28 0.04"/></geometry>
      <material name="black"/>
    </visual>
    <collision>
      <origin xyz="-0.035 -0.0125 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.28 0.04"/></geometry>
    </collision>
  </link>
  <joint name="head_mount_kinect_ir_joint" type="fixed">
    <parent link="head_mount_link"/>
    <child link="head_mount_kinect_ir_link"/>
    <origin xyz="-0.032267 0.0125 0.136453" rpy="0 0 0"/>
  </joint>
  <link name="head_mount_kinect_ir_optical_frame">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="head_mount_kinect_ir_optical_frame_joint" type="fixed">
    <parent link="head_mount_kinect_ir_link"/>
    <child link="head_mount_kinect_ir_optical_frame"/>
    <origin xyz="0 0.01 0" rpy="-1.570796 0 -1.570796"/>
  </joint>
  <link name="head_mount_kinect_rgb_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="head_mount_kinect_rgb_joint" type="fixed">
    <parent link="head_mount_kinect_ir_link"/>
    <child link="head_mount_kinect_rgb_link"/>
    <origin xyz="0 -0.03 0" rpy="0 0 0"/>
  </joint>
  <link name="head_mount_kinect_rgb_optical_frame">  <!-- optical convention: z forward, x right, y down -->
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="head_mount_kinect_rgb_optical_frame_joint" type="fixed">
    <parent link="head_mount_kinect_rgb_link"/>
    <child link="head_mount_kinect_rgb_optical_frame"/>
    <origin xyz="0 0 0" rpy="-1.570796 0 -1.570796"/>
  </joint>
  <link name="head_mount_prosilica_link">  <!-- high-resolution camera -->
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="head_mount_prosilica_joint" type="fixed">
    <parent link="head_mount_link"/>
    <child link="head_mount_prosilica_link"/>
    <origin xyz="-0.046457 0.0125 0.088921" rpy="0 0 0"/>
  </joint>
  <link name="head_mount_prosilica_optical_frame">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="head_mount_prosilica_optical_frame_joint" type="fixed">
    <parent link="head_mount_prosilica_link"/>
    <child link="head_mount_prosilica_optical_frame"/>
    <origin xyz="0 0 0" rpy="-1.570796 0 -1.570796"/>
  </joint>
  <!-- ================= left arm ================= -->
  <link name="l_shoulder_pan_link">
    <inertial>
      <origin xyz="-0.001201 0.024513 -0.098231" rpy="0 0 0"/>
      <mass value="25.799322"/>
      <inertia ixx="0.908351" ixy="0" ixz="0" iyy="1.05261" iyz="0" izz="0.413004"/>
    </inertial>
    <visual>
      <origin xyz="0.051 0 -0.158" rpy="0 0 0"/>
      <geometry><box size="0.36 0.25 0.6"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0.051 0 -0.158" rpy="0 0 0"/>
      <geometry><box size="0.36 0.25 0.6"/></geometry>
    </collision>
  </link>
  <joint name="l_shoulder_pan_joint" type="revolute">
    <parent link="torso_lift_link"/>
    <child link="l_shoulder_pan_link"/>
    <origin xyz="0 0.188 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.7146" upper="2.2854" velocity="2.088" effort="30"/>
    <dynamics damping="10"/>
  </joint>
  <link name="l_shoulder_lift_link">
    <inertial>
      <origin xyz="0.02195 -0.02664 -0.03127" rpy="0 0 0"/>
      <mass value="2.74988"/>
      <inertia ixx="0.0158977" ixy="0" ixz="0" iyy="0.0214834" iyz="0" izz="0.0158977"/>
    </inertial>
    <visual>
      <origin xyz="-0.0025 0 0" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.125" length="0.15"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="-0.0025 0 0" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.125" length="0.15"/></geometry>
    </collision>
  </link>
  <joint name="l_shoulder_lift_joint" type="revolute">
    <parent link="l_shoulder_pan_link"/>
    <child link="l_shoulder_lift_link"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.5236" upper="1.3963" velocity="2.082" effort="30"/>
    <dynamics damping="10"/>
  </joint>
  <link name="l_upper_arm_roll_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="l_upper_arm_roll_joint" type="revolute">
    <parent link="l_shoulder_lift_link"/>
    <child link="l_upper_arm_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.8" upper="3.9" velocity="3.27" effort="30"/>
    <dynamics damping="0.1"/>
  </joint>
  <link name="l_upper_arm_link">
    <inertial>
      <origin xyz="0.21405 0.01658 -0.00057" rpy="0 0 0"/>
      <mass value="6.01769"/>
      <inertia ixx="0.0192566" ixy="0" ixz="0" iyy="0.155858" iyz="0" izz="0.155858"/>
    </inertial>
    <visual>
      <origin xyz="0.216 0 0" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.08" length="0.54"/></geometry>
      <material name="red"/>
    </visual>
    <collision>
      <origin xyz="0.216 0 0" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.08" length="0.54"/></geometry>
    </collision>
  </link>
  <joint name="l_upper_arm_joint" type="fixed">
    <parent link="l_upper_arm_roll_link"/>
    <child link="l_upper_arm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="l_elbow_flex_link">
    <inertial>
      <origin xyz="0.01014 0.00032 -0.01211" rpy="0 0 0"/>
      <mass value="1.90327"/>
      <inertia ixx="0.00441701" ixy="0" ixz="0" iyy="0.00609046" iyz="0" izz="0.00441701"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.08" length="0.093"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.08" length="0.093"/></geometry>
    </collision>
  </link>
  <joint name="l_elbow_flex_joint" type="revolute">
    <parent link="l_upper_arm_link"/>
    <child link="l_elbow_flex_link"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.3213" upper="0" velocity="3.3" effort="30"/>
    <dynamics damping="1"/>
  </joint>
  <link name="l_forearm_roll_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="l_forearm_roll_joint" type="continuous">
    <parent link="l_elbow_flex_link"/>
    <child link="l_forearm_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit velocity="3.6" effort="30"/>
    <dynamics damping="0.1"/>
  </joint>
  <link name="l_forearm_link">
    <inertial>
      <origin xyz="0.18791 -0.00017 -0.00912" rpy="0 0 0"/>
      <mass value="2.57968"/>
      <inertia ixx="0.00619123" ixy="0" ixz="0" iyy="0.0176278" iyz="0" izz="0.0176278"/>
    </inertial>
    <visual>
      <origin xyz="0.226 0 0.006" rpy="0 0 0"/>
      <geometry><box size="0.26 0.12 0.12"/></geometry>
      <material name="red"/>
    </visual>
    <collision>
      <origin xyz="0.226 0 0.006" rpy="0 0 0"/>
      <geometry><box size="0.26 0.12 0.12"/></geometry>
    </collision>
  </link>
  <joint name="l_forearm_joint" type="fixed">
    <parent link="l_forearm_roll_link"/>
    <child link="l_forearm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="l_wrist_flex_link">
    <inertial>
      <origin xyz="-0.00157 0 -0.00075" rpy="0 0 0"/>
      <mass value="0.61402"/>
      <inertia ixx="0.000405918" ixy="0" ixz="0" iyy="0.000527494" iyz="0" izz="0.000310796"/>
    </inertial>
    <visual>
      <origin xyz="-0.0045 0 -0.002" rpy="0 0 0"/>
      <geometry><box size="0.065 0.043 0.078"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="-0.0045 0 -0.002" rpy="0 0 0"/>
      <geometry><box size="0.065 0.043 0.078"/></geometry>
    </collision>
  </link>
  <joint name="l_wrist_flex_joint" type="revolute">
    <parent link="l_forearm_link"/>
    <child link="l_wrist_flex_link"/>
    <origin xyz="0.321 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.18" upper="0" velocity="3.078" effort="10"/>
    <dynamics damping="0.1"/>
  </joint>
  <link name="l_wrist_roll_link">  <!-- placeholder mass, as in the source -->
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="l_wrist_roll_joint" type="continuous">
    <parent link="l_wrist_flex_link"/>
    <child link="l_wrist_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit velocity="3.6" effort="10"/>
    <dynamics damping="0.1"/>
  </joint>
  <link name="l_gripper_palm_link">
    <inertial>
      <origin xyz="0.06623 0.00053 -0.00119" rpy="0 0 0"/>
      <mass value="0.58007"/>
      <inertia ixx="0.000594765" ixy="0" ixz="0" iyy="0.000556867" iyz="0" izz="0.000928885"/>
    </inertial>
    <visual>
      <origin xyz="0.077 0 0" rpy="0 0 0"/>
      <geometry><box size="0.096 0.1 0.048"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0.077 0 0" rpy="0 0 0"/>
      <geometry><box size="0.096 0.1 0.048"/></geometry>
    </collision>
  </link>
  <joint name="l_gripper_palm_joint" type="fixed">
    <parent link="l_wrist_roll_link"/>
    <child link="l_gripper_palm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="l_gripper_tool_frame">  <!-- between the fingertip pads -->
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="l_gripper_tool_joint" type="fixed">
    <parent link="l_gripper_palm_link"/>
    <child link="l_gripper_tool_frame"/>
    <origin xyz="0.18 0 0" rpy="0 0 0"/>
  </joint>
  <link name="l_gripper_led_frame">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="l_gripper_led_joint" type="fixed">
    <parent link="l_gripper_palm_link"/>
    <child link="l_gripper_led_frame"/>
    <origin xyz="0.0513 0 0.0244" rpy="0 0 0"/>
  </joint>
  <link name="l_gripper_motor_accelerometer_link">  <!-- coincides with the palm -->
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="l_gripper_motor_accelerometer_joint" type="fixed">
    <parent link="l_gripper_palm_link"/>
    <child link="l_gripper_motor_accelerometer_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="l_gripper_l_finger_link">  <!-- proximal finger: a block between the palm front (x 0.125) and the tip, set back from the pad -->
    <inertial>
      <origin xyz="0.0605 0.0035 0" rpy="0 0 0"/>
      <mass value="0.17126"/>
      <inertia ixx="1.1032e-05" ixy="0" ixz="0" iyy="1.58273e-05" iyz="0" izz="1.30443e-05"/>
    </inertial>
    <visual>
      <origin xyz="0.0605 0.0035 0" rpy="0 0 0"/>
      <geometry><box size="0.025 0.017 0.022"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0.0605 0.0035 0" rpy="0 0 0"/>
      <geometry><box size="0.025 0.017 0.022"/></geometry>
    </collision>
  </link>
  <!-- simplified gripper: one prismatic finger, opens toward +y of the palm; gap = l + r -->
  <joint name="l_gripper_l_finger_joint" type="prismatic">
    <parent link="l_gripper_palm_link"/>
    <child link="l_gripper_l_finger_link"/>
    <origin xyz="0.07691 0.01 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.045" velocity="0.1" effort="100"/>
    <dynamics damping="1"/>
  </joint>
  <link name="l_gripper_l_finger_tip_link">  <!-- pressure pad on the face y = -0.015 (toward the other finger) -->
    <inertial>
      <origin xyz="0.0025 -0.004 0" rpy="0 0 0"/>
      <mass value="0.04419"/>
      <inertia ixx="3.56466e-06" ixy="0" ixz="0" iyy="1.37468e-05" iyz="0" izz="1.37468e-05"/>
    </inertial>
    <visual>
      <origin xyz="0.0025 -0.004 0" rpy="0 0 0"/>
      <geometry><box size="0.057 0.022 0.022"/></geometry>
      <material name="black"/>
    </visual>
    <collision>
      <origin xyz="0.0025 -0.004 0" rpy="0 0 0"/>
      <geometry><box size="0.057 0.022 0.022"/></geometry>
    </collision>
  </link>
  <joint name="l_gripper_l_finger_tip_joint" type="fixed">
    <parent link="l_gripper_l_finger_link"/>
    <child link="l_gripper_l_finger_tip_link"/>
    <origin xyz="0.09137 0.005 0" rpy="0 0 0"/>
  </joint>
  <link name="l_gripper_r_finger_link">  <!-- proximal finger: a block between the palm front (x 0.125) and the tip, set back from the pad -->
    <inertial>
      <origin xyz="0.0605 -0.0035 0" rpy="0 0 0"/>
      <mass value="0.17389"/>
      <inertia ixx="1.12014e-05" ixy="0" ixz="0" iyy="1.60703e-05" iyz="0" izz="1.32446e-05"/>
    </inertial>
    <visual>
      <origin xyz="0.0605 -0.0035 0" rpy="0 0 0"/>
      <geometry><box size="0.025 0.017 0.022"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0.0605 -0.0035 0" rpy="0 0 0"/>
      <geometry><box size="0.025 0.017 0.022"/></geometry>
    </collision>
  </link>
  <!-- simplified gripper: one prismatic finger, opens toward -y of the palm; gap = l + r -->
  <joint name="l_gripper_r_finger_joint" type="prismatic">
    <parent link="l_gripper_palm_link"/>
    <child link="l_gripper_r_finger_link"/>
    <origin xyz="0.07691 -0.01 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.045" velocity="0.1" effort="100"/>
    <dynamics damping="1"/>
  </joint>
  <link name="l_gripper_r_finger_tip_link">  <!-- pressure pad on the face y = +0.015 (toward the other finger) -->
    <inertial>
      <origin xyz="0.0025 0.004 0" rpy="0 0 0"/>
      <mass value="0.04419"/>
      <inertia ixx="3.56466e-06" ixy="0" ixz="0" iyy="1.37468e-05" iyz="0" izz="1.37468e-05"/>
    </inertial>
    <visual>
      <origin xyz="0.0025 0.004 0" rpy="0 0 0"/>
      <geometry><box size="0.057 0.022 0.022"/></geometry>
      <material name="black"/>
    </visual>
    <collision>
      <origin xyz="0.0025 0.004 0" rpy="0 0 0"/>
      <geometry><box size="0.057 0.022 0.022"/></geometry>
    </collision>
  </link>
  <joint name="l_gripper_r_finger_tip_joint" type="fixed">
    <parent link="l_gripper_r_finger_link"/>
    <child link="l_gripper_r_finger_tip_link"/>
    <origin xyz="0.09137 -0.005 0" rpy="0 0 0"/>
  </joint>
  <!-- ================= right arm ================= -->
  <link name="r_shoulder_pan_link">
    <inertial>
      <origin xyz="-0.001201 0.024513 -0.098231" rpy="0 0 0"/>
      <mass value="25.799322"/>
      <inertia ixx="0.908351" ixy="0" ixz="0" iyy="1.05261" iyz="0" izz="0.413004"/>
    </inertial>
    <visual>
      <origin xyz="0.051 0 -0.158" rpy="0 0 0"/>
      <geometry><box size="0.36 0.25 0.6"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0.051 0 -0.158" rpy="0 0 0"/>
      <geometry><box size="0.36 0.25 0.6"/></geometry>
    </collision>
  </link>
  <joint name="r_shoulder_pan_joint" type="revolute">
    <parent link="torso_lift_link"/>
    <child link="r_shoulder_pan_link"/>
    <origin xyz="0 -0.188 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.2854" upper="0.7146" velocity="2.088" effort="30"/>
    <dynamics damping="10"/>
  </joint>
  <link name="r_shoulder_lift_link">
    <inertial>
      <origin xyz="0.02195 -0.02664 -0.03127" rpy="0 0 0"/>
      <mass value="2.74988"/>
      <inertia ixx="0.0158977" ixy="0" ixz="0" iyy="0.0214834" iyz="0" izz="0.0158977"/>
    </inertial>
    <visual>
      <origin xyz="-0.0025 0 0" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.125" length="0.15"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="-0.0025 0 0" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.125" length="0.15"/></geometry>
    </collision>
  </link>
  <joint name="r_shoulder_lift_joint" type="revolute">
    <parent link="r_shoulder_pan_link"/>
    <child link="r_shoulder_lift_link"/>
    <origin xyz="0.1 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.5236" upper="1.3963" velocity="2.082" effort="30"/>
    <dynamics damping="10"/>
  </joint>
  <link name="r_upper_arm_roll_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="r_upper_arm_roll_joint" type="revolute">
    <parent link="r_shoulder_lift_link"/>
    <child link="r_upper_arm_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-3.9" upper="0.8" velocity="3.27" effort="30"/>
    <dynamics damping="0.1"/>
  </joint>
  <link name="r_upper_arm_link">
    <inertial>
      <origin xyz="0.21398 -0.01621 -0.0002" rpy="0 0 0"/>
      <mass value="6.01769"/>
      <inertia ixx="0.0192566" ixy="0" ixz="0" iyy="0.155858" iyz="0" izz="0.155858"/>
    </inertial>
    <visual>
      <origin xyz="0.216 0 0" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.08" length="0.54"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0.216 0 0" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.08" length="0.54"/></geometry>
    </collision>
  </link>
  <joint name="r_upper_arm_joint" type="fixed">
    <parent link="r_upper_arm_roll_link"/>
    <child link="r_upper_arm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="r_elbow_flex_link">
    <inertial>
      <origin xyz="0.01014 0.00032 -0.01211" rpy="0 0 0"/>
      <mass value="1.90327"/>
      <inertia ixx="0.00441701" ixy="0" ixz="0" iyy="0.00609046" iyz="0" izz="0.00441701"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.08" length="0.093"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.570796 0 0"/>
      <geometry><cylinder radius="0.08" length="0.093"/></geometry>
    </collision>
  </link>
  <joint name="r_elbow_flex_joint" type="revolute">
    <parent link="r_upper_arm_link"/>
    <child link="r_elbow_flex_link"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.3213" upper="0" velocity="3.3" effort="30"/>
    <dynamics damping="1"/>
  </joint>
  <link name="r_forearm_roll_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="r_forearm_roll_joint" type="continuous">
    <parent link="r_elbow_flex_link"/>
    <child link="r_forearm_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit velocity="3.6" effort="30"/>
    <dynamics damping="0.1"/>
  </joint>
  <link name="r_forearm_link">
    <inertial>
      <origin xyz="0.18791 -0.00017 -0.00912" rpy="0 0 0"/>
      <mass value="2.57968"/>
      <inertia ixx="0.00619123" ixy="0" ixz="0" iyy="0.0176278" iyz="0" izz="0.0176278"/>
    </inertial>
    <visual>
      <origin xyz="0.226 0 0.006" rpy="0 0 0"/>
      <geometry><box size="0.26 0.12 0.12"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0.226 0 0.006" rpy="0 0 0"/>
      <geometry><box size="0.26 0.12 0.12"/></geometry>
    </collision>
  </link>
  <joint name="r_forearm_joint" type="fixed">
    <parent link="r_forearm_roll_link"/>
    <child link="r_forearm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="r_wrist_flex_link">
    <inertial>
      <origin xyz="-0.00157 0 -0.00075" rpy="0 0 0"/>
      <mass value="0.61402"/>
      <inertia ixx="0.000405918" ixy="0" ixz="0" iyy="0.000527494" iyz="0" izz="0.000310796"/>
    </inertial>
    <visual>
      <origin xyz="-0.0045 0 -0.002" rpy="0 0 0"/>
      <geometry><box size="0.065 0.043 0.078"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="-0.0045 0 -0.002" rpy="0 0 0"/>
      <geometry><box size="0.065 0.043 0.078"/></geometry>
    </collision>
  </link>
  <joint name="r_wrist_flex_joint" type="revolute">
    <parent link="r_forearm_link"/>
    <child link="r_wrist_flex_link"/>
    <origin xyz="0.321 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.18" upper="0" velocity="3.078" effort="10"/>
    <dynamics damping="0.1"/>
  </joint>
  <link name="r_wrist_roll_link">  <!-- placeholder mass, as in the source -->
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.1"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="r_wrist_roll_joint" type="continuous">
    <parent link="r_wrist_flex_link"/>
    <child link="r_wrist_roll_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit velocity="3.6" effort="10"/>
    <dynamics damping="0.1"/>
  </joint>
  <link name="r_gripper_palm_link">
    <inertial>
      <origin xyz="0.06623 0.00053 -0.00119" rpy="0 0 0"/>
      <mass value="0.58007"/>
      <inertia ixx="0.000594765" ixy="0" ixz="0" iyy="0.000556867" iyz="0" izz="0.000928885"/>
    </inertial>
    <visual>
      <origin xyz="0.077 0 0" rpy="0 0 0"/>
      <geometry><box size="0.096 0.1 0.048"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0.077 0 0" rpy="0 0 0"/>
      <geometry><box size="0.096 0.1 0.048"/></geometry>
    </collision>
  </link>
  <joint name="r_gripper_palm_joint" type="fixed">
    <parent link="r_wrist_roll_link"/>
    <child link="r_gripper_palm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="r_gripper_tool_frame">  <!-- between the fingertip pads -->
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="r_gripper_tool_joint" type="fixed">
    <parent link="r_gripper_palm_link"/>
    <child link="r_gripper_tool_frame"/>
    <origin xyz="0.18 0 0" rpy="0 0 0"/>
  </joint>
  <link name="r_gripper_led_frame">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="r_gripper_led_joint" type="fixed">
    <parent link="r_gripper_palm_link"/>
    <child link="r_gripper_led_frame"/>
    <origin xyz="0.0513 0 0.0244" rpy="0 0 0"/>
  </joint>
  <link name="r_gripper_motor_accelerometer_link">  <!-- coincides with the palm -->
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-06" ixy="0" ixz="0" iyy="1e-06" iyz="0" izz="1e-06"/>
    </inertial>
  </link>
  <joint name="r_gripper_motor_accelerometer_joint" type="fixed">
    <parent link="r_gripper_palm_link"/>
    <child link="r_gripper_motor_accelerometer_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="r_gripper_l_finger_link">  <!-- proximal finger: a block between the palm front (x 0.125) and the tip, set back from the pad -->
    <inertial>
      <origin xyz="0.0605 0.0035 0" rpy="0 0 0"/>
      <mass value="0.17126"/>
      <inertia ixx="1.1032e-05" ixy="0" ixz="0" iyy="1.58273e-05" iyz="0" izz="1.30443e-05"/>
    </inertial>
    <visual>
      <origin xyz="0.0605 0.0035 0" rpy="0 0 0"/>
      <geometry><box size="0.025 0.017 0.022"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0.0605 0.0035 0" rpy="0 0 0"/>
      <geometry><box size="0.025 0.017 0.022"/></geometry>
    </collision>
  </link>
  <!-- simplified gripper: one prismatic finger, opens toward +y of the palm; gap = l + r -->
  <joint name="r_gripper_l_finger_joint" type="prismatic">
    <parent link="r_gripper_palm_link"/>
    <child link="r_gripper_l_finger_link"/>
    <origin xyz="0.07691 0.01 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.045" velocity="0.1" effort="100"/>
    <dynamics damping="1"/>
  </joint>
  <link name="r_gripper_l_finger_tip_link">  <!-- pressure pad on the face y = -0.015 (toward the other finger) -->
    <inertial>
      <origin xyz="0.0025 -0.004 0" rpy="0 0 0"/>
      <mass value="0.04419"/>
      <inertia ixx="3.56466e-06" ixy="0" ixz="0" iyy="1.37468e-05" iyz="0" izz="1.37468e-05"/>
    </inertial>
    <visual>
      <origin xyz="0.0025 -0.004 0" rpy="0 0 0"/>
      <geometry><box size="0.057 0.022 0.022"/></geometry>
      <material name="black"/>
    </visual>
    <collision>
      <origin xyz="0.0025 -0.004 0" rpy="0 0 0"/>
      <geometry><box size="0.057 0.022 0.022"/></geometry>
    </collision>
  </link>
  <joint name="r_gripper_l_finger_tip_joint" type="fixed">
    <parent link="r_gripper_l_finger_link"/>
    <child link="r_gripper_l_finger_tip_link"/>
    <origin xyz="0.09137 0.005 0" rpy="0 0 0"/>
  </joint>
  <link name="r_gripper_r_finger_link">  <!-- proximal finger: a block between the palm front (x 0.125) and the tip, set back from the pad -->
    <inertial>
      <origin xyz="0.0605 -0.0035 0" rpy="0 0 0"/>
      <mass value="0.17389"/>
      <inertia ixx="1.12014e-05" ixy="0" ixz="0" iyy="1.60703e-05" iyz="0" izz="1.32446e-05"/>
    </inertial>
    <visual>
      <origin xyz="0.0605 -0.0035 0" rpy="0 0 0"/>
      <geometry><box size="0.025 0.017 0.022"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0.0605 -0.0035 0" rpy="0 0 0"/>
      <geometry><box size="0.025 0.017 0.022"/></geometry>
    </collision>
  </link>
  <!-- simplified gripper: one prismatic finger, opens toward -y of the palm; gap = l + r -->
  <joint name="r_gripper_r_finger_joint" type="prismatic">
    <parent link="r_gripper_palm_link"/>
    <child link="r_gripper_r_finger_link"/>
    <origin xyz="0.07691 -0.01 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="0.045" velocity="0.1" effort="100"/>
    <dynamics damping="1"/>
  </joint>
  <link name="r_gripper_r_finger_tip_link">  <!-- pressure pad on the face y = +0.015 (toward the other finger) -->
    <inertial>
      <origin xyz="0.0025 0.004 0" rpy="0 0 0"/>
      <mass value="0.04419"/>
      <inertia ixx="3.56466e-06" ixy="0" ixz="0" iyy="1.37468e-05" iyz="0" izz="1.37468e-05"/>
    </inertial>
    <visual>
      <origin xyz="0.0025 0.004 0" rpy="0 0 0"/>
      <geometry><box size="0.057 0.022 0.022"/></geometry>
      <material name="black"/>
    </visual>
    <collision>
      <origin xyz="0.0025 0.004 0" rpy="0 0 0"/>
      <geometry><box size="0.057 0.022 0.022"/></geometry>
    </collision>
  </link>
  <joint name="r_gripper_r_finger_tip_joint" type="fixed">
    <parent link="r_gripper_r_finger_link"/>
    <child link="r_gripper_r_finger_tip_link"/>
    <origin xyz="0.09137 -0.005 0" rpy="0 0 0"/>
  </joint>
</robot>
