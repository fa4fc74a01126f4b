<!--
  A quadruped with the dimensions, masses, joint ranges and servo gains of the Unitree Go1,
  written for eea in primitive geoms (no meshes). The numbers are those of MuJoCo
  Menagerie's unitree_go1 description (https://github.com/google-deepmind/mujoco_menagerie,
  BSD-3-Clause; derived there from Unitree Robotics' public URDF): trunk 5.204 kg, hips
  0.68 kg, thighs 1.009 kg, calves 0.196 kg with their inertias; hip offsets 0.1881 m x
  0.04675 m, thigh offset 0.08 m, thigh and calf 0.213 m; position servos kp 100 with
  23.7 N m (hip, thigh) and 35.55 N m (knee) limits; the feet's friction, 0.8.

  Chosen for eea: the geometry (boxes, capsules, spheres); a 0.004 s timestep (two
  substeps per 0.008 s control step in go1.toml); friction 0.8 on every geom (MuJoCo takes
  the larger of two touching geoms' coefficients, so the feet's 0.8 is what acts); the
  servos' control ranges narrowed to a walking range whose centre is the standing pose
  (abduction +-0.4 rad, thigh 0.2..1.6, knee -2.4..-1.2), so that the network's [-1, 1]
  spans gaits rather than somersaults and a silent network stands; a touch site on each
  foot and a <sensor> section: touch of the four feet (T1-T4: FR, FL, RR, RL), the thigh
  angles (A1-A4) and the knee angles (K1-K4).
-->
<mujoco model="go1_eea">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.004" cone="elliptic" impratio="10"/>
  <default>
    <geom friction="0.8" condim="3" contype="1" conaffinity="0" rgba="0.25 0.25 0.28 1"/>
    <joint axis="0 1 0" damping="2" armature="0.01" frictionloss="0.2"/>
    <position kp="100" forcerange="-23.7 23.7"/>
    <default class="abduction">
      <joint axis="1 0 0" damping="1" range="-0.863 0.863"/>
      <position ctrlrange="-0.4 0.4"/>
    </default>
    <default class="thigh">
      <joint range="-0.686 4.501"/>
      <position ctrlrange="0.2 1.6"/>
    </default>
    <default class="knee">
      <joint range="-2.818 -0.888"/>
      <position forcerange="-35.55 35.55" ctrlrange="-2.4 -1.2"/>
    </default>
    <default class="foot">
      <geom type="sphere" size="0.023" pos="0 0 -0.213" rgba="0.1 0.1 0.1 1"/>
    </default>
  </default>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="40 40 0.1" conaffinity="1" rgba="0.8 0.9 0.8 1"/>
    <body name="trunk" pos="0 0 0.3">
      <camera name="track" mode="trackcom" pos="0 -1.2 0.5" xyaxes="1 0 0 0 0.5 1"/>
      <freejoint name="root"/>
      <inertial pos="0.0223 0.002 -0.0005" mass="5.204" diaginertia="0.0168 0.0630 0.0717"/>
      <geom name="trunk_box" type="box" size="0.19 0.06 0.05"/>
      <body name="FR_hip" pos="0.1881 -0.04675 0">
        <inertial pos="-0.0049 0.0076 0" mass="0.68" diaginertia="0.000734 0.000468 0.000399"/>
        <joint class="abduction" name="FR_hip_joint"/>
        <geom type="cylinder" size="0.046 0.02" pos="0 -0.045 0" quat="1 1 0 0"/>
        <body name="FR_thigh" pos="0 -0.08 0">
          <inertial pos="-0.003 0.019 -0.031" mass="1.009" diaginertia="0.00479 0.00461 0.00071"/>
          <joint class="thigh" name="FR_thigh_joint"/>
          <geom type="capsule" size="0.02" fromto="0 0 0 0 0 -0.2"/>
          <body name="FR_calf" pos="0 0 -0.213">
            <inertial pos="0.0043 0.001 -0.146" mass="0.196" diaginertia="0.0015 0.00148 0.0000358"/>
            <joint class="knee" name="FR_calf_joint"/>
            <geom type="capsule" size="0.012" fromto="0 0 0 0 0 -0.19"/>
            <geom name="FR_foot" class="foot"/>
            <site name="FR_touch" type="sphere" pos="0 0 -0.213" size="0.026"/>
          </body>
        </body>
      </body>
      <body name="FL_hip" pos="0.1881 0.04675 0">
        <inertial pos="-0.0049 -0.0076 0" mass="0.68" diaginertia="0.000734 0.000468 0.000399"/>
        <joint class="abduction" name="FL_hip_joint"/>
        <geom type="cylinder" size="0.046 0.02" pos="0 0.045 0" quat="1 1 0 0"/>
        <body name="FL_thigh" pos="0 0.08 0">
          <inertial pos="-0.003 -0.019 -0.031" mass="1.009" diaginertia="0.00479 0.00461 0.00071"/>
          <joint class="thigh" name="FL_thigh_joint"/>
          <geom type="capsule" size="0.02" fromto="0 0 0 0 0 -0.2"/>
          <body name="FL_calf" pos="0 0 -0.213">
            <inertial pos="0.0043 0.001 -0.146" mass="0.196" diaginertia="0.0015 0.00148 0.0000358"/>
            <joint class="knee" name="FL_calf_joint"/>
            <geom type="capsule" size="0.012" fromto="0 0 0 0 0 -0.19"/>
            <geom name="FL_foot" class="foot"/>
            <site name="FL_touch" type="sphere" pos="0 0 -0.213" size="0.026"/>
          </body>
        </body>
      </body>
      <body name="RR_hip" pos="-0.1881 -0.04675 0">
        <inertial pos="0.0049 0.0076 0" mass="0.68" diaginertia="0.000734 0.000468 0.000399"/>
        <joint class="abduction" name="RR_hip_joint"/>
        <geom type="cylinder" size="0.046 0.02" pos="0 -0.045 0" quat="1 1 0 0"/>
        <body name="RR_thigh" pos="0 -0.08 0">
          <inertial pos="-0.003 0.019 -0.031" mass="1.009" diaginertia="0.00479 0.00461 0.00071"/>
          <joint class="thigh" name="RR_thigh_joint"/>
          <geom type="capsule" size="0.02" fromto="0 0 0 0 0 -0.2"/>
          <body name="RR_calf" pos="0 0 -0.213">
            <inertial pos="0.0043 0.001 -0.146" mass="0.196" diaginertia="0.0015 0.00148 0.0000358"/>
            <joint class="knee" name="RR_calf_joint"/>
            <geom type="capsule" size="0.012" fromto="0 0 0 0 0 -0.19"/>
            <geom name="RR_foot" class="foot"/>
            <site name="RR_touch" type="sphere" pos="0 0 -0.213" size="0.026"/>
          </body>
        </body>
      </body>
      <body name="RL_hip" pos="-0.1881 0.04675 0">
        <inertial pos="0.0049 -0.0076 0" mass="0.68" diaginertia="0.000734 0.000468 0.000399"/>
        <joint class="abduction" name="RL_hip_joint"/>
        <geom type="cylinder" size="0.046 0.02" pos="0 0.045 0" quat="1 1 0 0"/>
        <body name="RL_thigh" pos="0 0.08 0">
          <inertial pos="-0.003 -0.019 -0.031" mass="1.009" diaginertia="0.00479 0.00461 0.00071"/>
          <joint class="thigh" name="RL_thigh_joint"/>
          <geom type="capsule" size="0.02" fromto="0 0 0 0 0 -0.2"/>
          <body name="RL_calf" pos="0 0 -0.213">
            <inertial pos="0.0043 0.001 -0.146" mass="0.196" diaginertia="0.0015 0.00148 0.0000358"/>
            <joint class="knee" name="RL_calf_joint"/>
            <geom type="capsule" size="0.012" fromto="0 0 0 0 0 -0.19"/>
            <geom name="RL_foot" class="foot"/>
            <site name="RL_touch" type="sphere" pos="0 0 -0.213" size="0.026"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position class="abduction" name="FR_hip" joint="FR_hip_joint"/>
    <position class="thigh" name="FR_thigh" joint="FR_thigh_joint"/>
    <position class="knee" name="FR_calf" joint="FR_calf_joint"/>
    <position class="abduction" name="FL_hip" joint="FL_hip_joint"/>
    <position class="thigh" name="FL_thigh" joint="FL_thigh_joint"/>
    <position class="knee" name="FL_calf" joint="FL_calf_joint"/>
    <position class="abduction" name="RR_hip" joint="RR_hip_joint"/>
    <position class="thigh" name="RR_thigh" joint="RR_thigh_joint"/>
    <position class="knee" name="RR_calf" joint="RR_calf_joint"/>
    <position class="abduction" name="RL_hip" joint="RL_hip_joint"/>
    <position class="thigh" name="RL_thigh" joint="RL_thigh_joint"/>
    <position class="knee" name="RL_calf" joint="RL_calf_joint"/>
  </actuator>
  <sensor>
    <touch name="T1" site="FR_touch"/>
    <touch name="T2" site="FL_touch"/>
    <touch name="T3" site="RR_touch"/>
    <touch name="T4" site="RL_touch"/>
    <jointpos name="A1" joint="FR_thigh_joint"/>
    <jointpos name="A2" joint="FL_thigh_joint"/>
    <jointpos name="A3" joint="RR_thigh_joint"/>
    <jointpos name="A4" joint="RL_thigh_joint"/>
    <jointpos name="K1" joint="FR_calf_joint"/>
    <jointpos name="K2" joint="FL_calf_joint"/>
    <jointpos name="K3" joint="RR_calf_joint"/>
    <jointpos name="K4" joint="RL_calf_joint"/>
  </sensor>
  <keyframe>
    <key name="home" qpos="0 0 0.27 1 0 0 0 0 0.9 -1.8 0 0.9 -1.8 0 0.9 -1.8 0 0.9 -1.8"
      ctrl="0 0.9 -1.8 0 0.9 -1.8 0 0.9 -1.8 0 0.9 -1.8"/>
  </keyframe>
</mujoco>
