<!--
  arm7: a 7-DOF arm with Franka Emika Panda kinematics, built from primitives only.

  Body frames follow MuJoCo Menagerie's franka_emika_panda/panda.xml, i.e. the Craig (modified)
  DH table (a, d, alpha) of the Panda:
    j1 (0, 0.333, 0)   j2 (0, 0, -pi/2)   j3 (0, 0.316, pi/2)   j4 (0.0825, 0, pi/2)
    j5 (-0.0825, 0.384, -pi/2)   j6 (0, 0, pi/2)   j7 (0.088, 0, pi/2)   flange (0, 0.107, 0)
  Every joint turns about its body's local z axis. Link shapes are capsules approximating the
  real links; the hand is a box palm with two box fingers (fixed, no gripper DOF).

  Collision bits: arm geoms are contype=2 conaffinity=1, so they never collide with each other
  (2 & 1 = 0) but do collide with the world (table, floor: contype=1 conaffinity=2) and with the
  costmap spheres added by mjcost.sim.costmaps (contype=1 conaffinity=2).

  Actuators: position servos with the Menagerie gains (kp, kv) plus gravity compensation on every
  link, so commanded joint positions are tracked closely.
  Joint limits (mjcost.sim.limits): positions are the joints' ranges; velocity [rad/s], acceleration
  [rad/s^2] and jerk [rad/s^3] limits are the Panda's published values (Franka Control Interface
  specification), one per joint in file order, in the <custom> numerics mjcost_velocity_limit,
  mjcost_acceleration_limit and mjcost_jerk_limit. Your own arm file can carry the same fields.
  Standalone: python -m mujoco.viewer with this file as the mjcf argument (own floor and light).
-->
<mujoco model="arm7">
  <compiler angle="radian" autolimits="true"/>
  <option integrator="implicitfast"/>

  <default>
    <default class="arm">
      <joint axis="0 0 1" armature="0.1" damping="1" range="-2.8973 2.8973"/>
      <geom type="capsule" contype="2" conaffinity="1" group="1" condim="3" rgba="0.92 0.92 0.95 1"/>
      <position ctrlrange="-2.8973 2.8973" forcerange="-87 87" kp="4500" kv="450"/>
      <default class="arm_dark">
        <geom rgba="0.25 0.25 0.28 1"/>
      </default>
      <default class="wrist">
        <position kp="2000" kv="200" forcerange="-12 12"/>
      </default>
    </default>
  </default>

  <worldbody>
    <light name="arm_light" pos="0 -1 3" dir="0 0.3 -1" directional="true"/>
    <geom name="arm_floor" type="plane" size="2 2 0.05" rgba="0.6 0.6 0.6 1" contype="1" conaffinity="2"/>

    <body name="link0" childclass="arm">
      <inertial pos="-0.04 0 0.05" mass="0.63" diaginertia="0.0032 0.0035 0.0028"/>
      <geom name="link0_c" class="arm_dark" type="cylinder" size="0.09 0.07" pos="0 0 0.07"/>
      <body name="link1" pos="0 0 0.333" gravcomp="1">
        <inertial pos="0 -0.03 -0.07" mass="4.97" diaginertia="0.035 0.035 0.012"/>
        <joint name="joint1"/>
        <geom name="link1_c" size="0.065" fromto="0 0 -0.19 0 0 -0.03"/>
        <body name="link2" quat="1 -1 0 0" gravcomp="1">
          <inertial pos="0 -0.07 0.0035" mass="0.65" diaginertia="0.006 0.002 0.006"/>
          <joint name="joint2" range="-1.7628 1.7628"/>
          <geom name="link2_c" size="0.065" fromto="0 0 -0.07 0 0 0.07"/>
          <geom name="link2_c2" size="0.06" fromto="0 0 0 0 -0.2 0"/>
          <body name="link3" pos="0 -0.316 0" quat="1 1 0 0" gravcomp="1">
            <inertial pos="0.044 0.024 -0.038" mass="3.23" diaginertia="0.02 0.02 0.01"/>
            <joint name="joint3"/>
            <geom name="link3_c" size="0.06" fromto="0 0 -0.13 0 0 -0.01"/>
            <geom name="link3_c2" size="0.055" fromto="0 0 0 0.0825 0 0"/>
            <body name="link4" pos="0.0825 0 0" quat="1 1 0 0" gravcomp="1">
              <inertial pos="-0.038 0.10 0.027" mass="3.59" diaginertia="0.02 0.015 0.02"/>
              <joint name="joint4" range="-3.0718 -0.0698"/>
              <geom name="link4_c" class="arm_dark" size="0.06" fromto="0 0 -0.06 0 0 0.06"/>
              <geom name="link4_c2" size="0.055" fromto="0 0 0 -0.0825 0.1 0"/>
              <body name="link5" pos="-0.0825 0.384 0" quat="1 -1 0 0" gravcomp="1">
                <inertial pos="0 0.038 -0.11" mass="1.23" diaginertia="0.02 0.02 0.004"/>
                <joint name="joint5"/>
                <geom name="link5_c" size="0.05" fromto="0 0 -0.27 0 0 -0.07"/>
                <geom name="link5_c2" size="0.045" fromto="0 0.07 -0.2 0 0.06 -0.06"/>
                <body name="link6" quat="1 1 0 0" gravcomp="1">
                  <inertial pos="0.051 0.007 0.006" mass="1.67" diaginertia="0.002 0.004 0.005"/>
                  <joint name="joint6" range="-0.0175 3.7525"/>
                  <geom name="link6_c" class="arm_dark" size="0.05" fromto="0 0 -0.06 0 0 0.04"/>
                  <geom name="link6_c2" size="0.045" fromto="0 0 0 0.088 0 0"/>
                  <body name="link7" pos="0.088 0 0" quat="1 1 0 0" gravcomp="1">
                    <inertial pos="0 0 0.08" mass="0.74" diaginertia="0.005 0.005 0.003"/>
                    <joint name="joint7"/>
                    <geom name="link7_c" class="arm_dark" size="0.045" fromto="0 0 -0.03 0 0 0.08"/>
                    <body name="hand" pos="0 0 0.107" quat="0.9238795 0 0 -0.3826834" gravcomp="1">
                      <inertial pos="0 0 0.04" mass="0.73" diaginertia="0.001 0.0025 0.0017"/>
                      <geom name="hand_c" type="box" size="0.02 0.09 0.028" pos="0 0 0.03"/>
                      <geom name="finger_left_c" class="arm_dark" type="box" size="0.009 0.01 0.024"
                            pos="0 0.03 0.08"/>
                      <geom name="finger_right_c" class="arm_dark" type="box" size="0.009 0.01 0.024"
                            pos="0 -0.03 0.08"/>
                      <site name="ee" pos="0 0 0.1034" size="0.012" rgba="1 0.3 0.1 1" group="1"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position class="arm" name="actuator1" joint="joint1"/>
    <position class="arm" name="actuator2" joint="joint2" ctrlrange="-1.7628 1.7628"/>
    <position class="arm" name="actuator3" joint="joint3"/>
    <position class="arm" name="actuator4" joint="joint4" ctrlrange="-3.0718 -0.0698"/>
    <position class="wrist" name="actuator5" joint="joint5"/>
    <position class="wrist" name="actuator6" joint="joint6" ctrlrange="-0.0175 3.7525"/>
    <position class="wrist" name="actuator7" joint="joint7"/>
  </actuator>

  <custom>
    <numeric name="mjcost_velocity_limit" data="2.175 2.175 2.175 2.175 2.61 2.61 2.61"/>
    <numeric name="mjcost_acceleration_limit" data="15 7.5 10 12.5 15 20 20"/>
    <numeric name="mjcost_jerk_limit" data="7500 3750 5000 6250 7500 10000 10000"/>
  </custom>

  <keyframe>
    <key name="home" qpos="0 0 0 -1.5708 0 1.5708 -0.7853" ctrl="0 0 0 -1.5708 0 1.5708 -0.7853"/>
  </keyframe>
</mujoco>
