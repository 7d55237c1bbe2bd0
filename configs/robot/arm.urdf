<?xml version="1.0"?>
<!-- Nominal kinematics of the simulated 7-DOF arm (what the controller believes), for
     drivers/ArmKinematics (Orocos KDL). Units: metres, radians.

     Every number is copied from configs/sim/grasp_scene.xml (MuJoCo 2.2.2 MJCF), body
     "arm_base" and its descendants; keep the two in step (the test
     ArmKinematicsVsMjcf.ForwardKinematicsAgree in tests/sim checks it):
     - joint <origin xyz>: the child body's `pos` in its parent body (the MJCF joints
       have no `pos` of their own, so each joint sits at its body's origin);
     - joint <axis>: the MJCF joint `axis`; joint names are the MJCF joint names;
     - <limit lower/upper>: the MJCF joint `range`;
       <limit effort>: the position actuator's `forcerange` (N m; 150 by default, j2 300, j4 200);
       <limit velocity>: configs/sim.yaml arm.max_joint_speed_rad_s (1.0 rad/s), the
       simulated servo's set-point speed;
     - link names are the MJCF body names; the MJCF bodies "upper_arm_roll" and
       "forearm_roll" carry only a roll joint;
     - gripper_basis: the MJCF site "gripper_basis" on body "hand" (pos 0 0 0.05,
       euler 3.14159265 0 0, one rotation about x, so the Euler sequence does not matter):
       the gripper basis G of configs/robot.yaml (origin at the finger roots, x across the
       opening, z from the fingertips back to the wrist). drivers/sim/SimArm uses this site
       for the gripper pose, and the body "forearm" (the elbow j4) for its IK's elbow preference.
     Not modelled: the fingers (two coupled slide joints of the gripper, commanded apart
     from the arm) and the inertials (only kinematics and limits are needed).

     Base frame: arm_base is the arm's base frame of the controller (configs/robot.yaml
     `base`: x forward, y left, z up). In the MJCF, body arm_base sits at the world origin
     with no rotation (pos 0 0 0), so the MJCF world frame and the base frame coincide:
     SimArm reads MuJoCo's world poses as base-frame poses, and the pan-tilt mount
     (configs/robot.yaml pan_tilt.pan_axis_in_base_m = MJCF body "pan" pos -0.10 0.55 0.65)
     is given in the same frame. -->
<robot name="vsgrasp_arm">
  <link name="arm_base"/>
  <link name="shoulder"/>
  <link name="upper_arm"/>
  <link name="upper_arm_roll"/>
  <link name="forearm"/>
  <link name="forearm_roll"/>
  <link name="wrist"/>
  <link name="hand"/>
  <link name="gripper_basis"/>

  <joint name="j1_shoulder_yaw" type="revolute">
    <parent link="arm_base"/>
    <child link="shoulder"/>
    <origin xyz="0 0 0.10" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="150" velocity="1.0"/>
  </joint>
  <joint name="j2_shoulder_pitch" type="revolute">
    <parent link="shoulder"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="300" velocity="1.0"/>
  </joint>
  <joint name="j3_upper_arm_roll" type="revolute">
    <parent link="upper_arm"/>
    <child link="upper_arm_roll"/>
    <origin xyz="0 0 0.20" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="150" velocity="1.0"/>
  </joint>
  <joint name="j4_elbow" type="revolute">
    <parent link="upper_arm_roll"/>
    <child link="forearm"/>
    <origin xyz="0 0 0.20" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.4" upper="2.4" effort="200" velocity="1.0"/>
  </joint>
  <joint name="j5_forearm_roll" type="revolute">
    <parent link="forearm"/>
    <child link="forearm_roll"/>
    <origin xyz="0 0 0.20" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="150" velocity="1.0"/>
  </joint>
  <joint name="j6_wrist_pitch" type="revolute">
    <parent link="forearm_roll"/>
    <child link="wrist"/>
    <origin xyz="0 0 0.20" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="150" velocity="1.0"/>
  </joint>
  <joint name="j7_wrist_roll" type="revolute">
    <parent link="wrist"/>
    <child link="hand"/>
    <origin xyz="0 0 0.04" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="150" velocity="1.0"/>
  </joint>
  <joint name="gripper_basis" type="fixed">
    <parent link="hand"/>
    <child link="gripper_basis"/>
    <origin xyz="0 0 0.05" rpy="3.14159265 0 0"/>
  </joint>
</robot>
