<?xml version="1.0"?>
<!--
  The Rethink Sawyer arm as Meta-World v2 simulates it, with Meta-World's two-finger gripper.
  Written for mpdt from reference/env_facts.md §3.3, §3.4 and §10:
  - joint origins, axes and limits: the Sawyer URDF (sawyer_base.urdf.xacro); right_j1 uses
    Meta-World's range [-3.8, -0.5]; head_pan is removed (the head is welded to l0) as in
    Meta-World's xyz_base.xml;
  - link inertials: Meta-World xyz_base.xml (mass, COM, principal inertia and its frame),
    written here as the full inertia tensor in the link frame (rpy 0), because rapier3d-urdf
    reads the inertial origin's translation only;
  - gripper (Meta-World): `hand` 0.12 m along right_hand's z, rotated -90° about y; two slide
    fingers along the hand's y axis (r_close [0, 0.04], l_close [-0.03, 0]), each a claw box with
    a pad box 3 mm inward. Claws weigh 0.0162 kg each (inertiagrouprange 4-5: only the claws
    carry mass); hand and pads are massless.
  - collision: only the gripper base (the eGripperBase mesh's bounding box), the claws and the
    pads collide, as in Meta-World. The arm links' URDF collision primitives are listed as
    visuals: in Meta-World they touch nothing.
  Joint damping (10 on the arm, 1000 on the fingers), armature (0.001 / 100), the finger
  position actuators and the contact frictions are in scene.toml: URDF has no field for them.
-->
<robot name="sawyer_metaworld">
  <link name="right_arm_base_link">
    <inertial>
      <origin xyz="-0.0006241 -2.8025e-05 0.065404" rpy="0 0 0"/>
      <mass value="2.0687"/>
      <inertia ixx="6.759898e-03" ixy="-4.202276e-05" ixz="-6.197233e-07" iyy="6.787697e-03" iyz="1.588799e-05" izz="7.403096e-03"/>
    </inertial>
  </link>

  <joint name="right_j0" type="revolute">
    <parent link="right_arm_base_link"/>
    <child link="right_l0"/>
    <origin xyz="0 0 0.08" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0503" upper="3.0503" effort="80" velocity="1.74"/>
  </joint>
  <link name="right_l0">
    <inertial>
      <origin xyz="0.024366 0.010969 0.14363" rpy="0 0 0"/>
      <mass value="5.3213"/>
      <inertia ixx="5.331399e-02" ixy="4.709287e-03" ixz="1.173404e-02" iyy="5.790202e-02" iyz="8.017931e-03" izz="2.365898e-02"/>
    </inertial>
    <visual>
      <origin xyz="0.08 0 0.23" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
    </visual>
  </link>

  <joint name="head_weld" type="fixed">
    <parent link="right_l0"/>
    <child link="head"/>
    <origin xyz="0 0 0.2965" rpy="0 0 0"/>
  </joint>
  <link name="head">
    <inertial>
      <origin xyz="0.0053207 -2.6549e-05 0.1021" rpy="0 0 0"/>
      <mass value="1.5795"/>
      <inertia ixx="1.183304e-02" ixy="-4.466954e-06" ixz="4.942587e-05" iyy="8.270896e-03" iyz="4.212392e-07" izz="4.966096e-03"/>
    </inertial>
  </link>

  <joint name="right_j1" type="revolute">
    <parent link="right_l0"/>
    <child link="right_l1"/>
    <origin xyz="0.081 0.05 0.237" rpy="-1.5707963268 1.5707963268 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.8" upper="-0.5" effort="80" velocity="1.328"/>
  </joint>
  <link name="right_l1">
    <inertial>
      <origin xyz="-0.0030849 -0.026811 0.092521" rpy="0 0 0"/>
      <mass value="4.505"/>
      <inertia ixx="2.239801e-02" ixy="-2.398620e-04" ixz="-2.936242e-04" iyy="1.461299e-02" iyz="-6.087501e-03" izz="1.729500e-02"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1225" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
    </visual>
  </link>

  <joint name="right_j2" type="revolute">
    <parent link="right_l1"/>
    <child link="right_l2"/>
    <origin xyz="0 -0.14 0.1425" rpy="1.5707963268 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0426" upper="3.0426" effort="40" velocity="1.957"/>
  </joint>
  <link name="right_l2">
    <inertial>
      <origin xyz="-0.00016044 -0.014967 0.13582" rpy="0 0 0"/>
      <mass value="1.745"/>
      <inertia ixx="2.550601e-02" ixy="4.410070e-06" ixz="1.495211e-05" iyy="2.530004e-02" iyz="-3.320406e-03" izz="3.417905e-03"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.08" rpy="0 0 0"/>
      <geometry><cylinder radius="0.06" length="0.34"/></geometry>
    </visual>
  </link>

  <joint name="right_j3" type="revolute">
    <parent link="right_l2"/>
    <child link="right_l3"/>
    <origin xyz="0 -0.042 0.26" rpy="-1.5707963268 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0439" upper="3.0439" effort="40" velocity="1.957"/>
  </joint>
  <link name="right_l3">
    <inertial>
      <origin xyz="-0.0048135 -0.0281 -0.084154" rpy="0 0 0"/>
      <mass value="2.5097"/>
      <inertia ixx="1.016002e-02" ixy="-9.740178e-06" ixz="2.662451e-04" iyy="6.568503e-03" iyz="3.031599e-03" izz="6.907801e-03"/>
    </inertial>
    <visual>
      <origin xyz="0 -0.01 -0.12" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </visual>
  </link>

  <joint name="right_j4" type="revolute">
    <parent link="right_l3"/>
    <child link="right_l4"/>
    <origin xyz="0 -0.125 -0.1265" rpy="1.5707963268 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9761" upper="2.9761" effort="9" velocity="3.485"/>
  </joint>
  <link name="right_l4">
    <inertial>
      <origin xyz="-0.0018844 0.0069001 0.1341" rpy="0 0 0"/>
      <mass value="1.1136"/>
      <inertia ixx="1.355696e-02" ixy="1.811491e-05" ixz="1.352308e-04" iyy="1.355497e-02" iyz="1.056098e-03" izz="1.365800e-03"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.11" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.30"/></geometry>
    </visual>
  </link>

  <joint name="right_j5" type="revolute">
    <parent link="right_l4"/>
    <child link="right_l5"/>
    <origin xyz="0 0.031 0.275" rpy="-1.5707963268 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9761" upper="2.9761" effort="9" velocity="3.485"/>
  </joint>
  <link name="right_l5">
    <inertial>
      <origin xyz="0.0061133 -0.023697 0.076416" rpy="0 0 0"/>
      <mass value="1.5625"/>
      <inertia ixx="4.732797e-03" ixy="1.152595e-04" ixz="4.626908e-05" iyy="2.967603e-03" iyz="-1.155698e-03" izz="3.176201e-03"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </visual>
  </link>

  <joint name="right_j6" type="revolute">
    <parent link="right_l5"/>
    <child link="right_l6"/>
    <origin xyz="0 -0.11 0.1053" rpy="-1.5707963268 -0.17453 3.1416"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.7124" upper="4.7124" effort="9" velocity="4.545"/>
  </joint>
  <link name="right_l6">
    <inertial>
      <origin xyz="-8.0726e-06 0.0085838 -0.0049566" rpy="0 0 0"/>
      <mass value="0.3292"/>
      <inertia ixx="3.110503e-04" ixy="1.477071e-06" ixz="-3.707372e-07" iyy="2.154896e-04" iyz="-8.453236e-06" izz="3.597602e-04"/>
    </inertial>
    <visual>
      <origin xyz="0 0.015 -0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.05"/></geometry>
    </visual>
  </link>

  <joint name="right_hand" type="fixed">
    <parent link="right_l6"/>
    <child link="right_hand"/>
    <origin xyz="0 0 0.0245" rpy="0 0 1.5707963268"/>
  </joint>
  <link name="right_hand">
    <collision>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <geometry><box size="0.058 0.080 0.106"/></geometry>
    </collision>
  </link>

  <joint name="hand_mount" type="fixed">
    <parent link="right_hand"/>
    <child link="hand"/>
    <origin xyz="0 0 0.12" rpy="0 -1.5707963268 0"/>
  </joint>
  <link name="hand"/>

  <joint name="r_close" type="prismatic">
    <parent link="hand"/>
    <child link="rightclaw"/>
    <origin xyz="0 -0.05 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="400" velocity="1"/>
  </joint>
  <link name="rightclaw">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0162"/>
      <inertia ixx="1.2636e-06" ixy="0" ixz="0" iyy="1.2150e-05" iyz="0" izz="1.09836e-05"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.09 0.006 0.03"/></geometry>
    </collision>
  </link>
  <joint name="rightpad_mount" type="fixed">
    <parent link="rightclaw"/>
    <child link="rightpad"/>
    <origin xyz="0 0.003 0" rpy="0 0 0"/>
  </joint>
  <link name="rightpad">
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.09 0.006 0.03"/></geometry>
    </collision>
  </link>

  <joint name="l_close" type="prismatic">
    <parent link="hand"/>
    <child link="leftclaw"/>
    <origin xyz="0 0.05 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.03" upper="0" effort="400" velocity="1"/>
  </joint>
  <link name="leftclaw">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.0162"/>
      <inertia ixx="1.2636e-06" ixy="0" ixz="0" iyy="1.2150e-05" iyz="0" izz="1.09836e-05"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.09 0.006 0.03"/></geometry>
    </collision>
  </link>
  <joint name="leftpad_mount" type="fixed">
    <parent link="leftclaw"/>
    <child link="leftpad"/>
    <origin xyz="0 -0.003 0" rpy="0 0 0"/>
  </joint>
  <link name="leftpad">
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.09 0.006 0.03"/></geometry>
    </collision>
  </link>
</robot>
