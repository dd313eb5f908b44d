<!-- A Sawyer-type 7-DOF arm on its own pedestal, written for mjcost's tests (not a vendor
     file): a 0.8 m pedestal body, a floor and a light of its own (dropped by mjcost), velocity
     actuators whose ctrlrange is the joint speed limit, a head with a pan joint of its own on the
     first link (not an arm joint), two sites on the last link (so the end effector must be
     named), a keyframe that is not "home". -->
<mujoco model="sawyer_pedestal7">
  <compiler angle="radian" autolimits="true"/>
  <default>
    <default class="sawyer">
      <joint axis="0 0 1" range="-3.05 3.05" damping="5"/>
      <geom type="capsule" size="0.05" rgba="0.7 0.1 0.1 1"/>
      <velocity kv="20"/>
      <default class="bend">
        <joint axis="0 1 0" range="-2.2 2.2"/>
      </default>
    </default>
  </default>
  <worldbody>
    <light name="top" pos="0 0 3"/>
    <geom name="ground" type="plane" size="3 3 0.1" rgba="0.3 0.3 0.3 1"/>
    <body name="pedestal" childclass="sawyer">
      <geom name="pedestal_column" type="cylinder" size="0.12 0.4" pos="0 0 0.4" rgba="0.2 0.2 0.2 1"/>
      <geom name="pedestal_foot" type="box" size="0.3 0.3 0.02" pos="0 0 0.02" rgba="0.2 0.2 0.2 1"/>
      <body name="right_arm_base_link" pos="0 0 0.8">
        <geom type="cylinder" size="0.08 0.04" pos="0 0 0.04"/>
        <body name="right_l0" pos="0 0 0.08">
          <joint name="right_j0"/>
          <geom fromto="0 0 0 0.081 0 0.237"/>
          <body name="head" pos="0 0 0.3">
            <joint name="head_pan" range="-5.1 0.9"/>
            <geom type="box" size="0.02 0.1 0.07" pos="-0.05 0 0.03" rgba="0.1 0.1 0.1 1"/>
            <site name="head_camera" pos="0 0 0.06"/>
          </body>
          <body name="right_l1" pos="0.081 0 0.237">
            <joint name="right_j1" class="bend"/>
            <geom fromto="0 0 0 0 0 0.2"/>
            <body name="right_l2" pos="0 0 0.2">
              <joint name="right_j2"/>
              <geom fromto="0 0 0 0 0 0.2" size="0.045"/>
              <body name="right_l3" pos="0 0 0.2">
                <joint name="right_j3" class="bend" axis="0 -1 0"/>
                <geom fromto="0 0 0 0 0 0.2" size="0.045"/>
                <body name="right_l4" pos="0 0 0.2">
                  <joint name="right_j4"/>
                  <geom fromto="0 0 0 0 0 0.18" size="0.04"/>
                  <body name="right_l5" pos="0 0 0.18">
                    <joint name="right_j5" class="bend"/>
                    <geom fromto="0 0 0 0 0 0.1" size="0.04"/>
                    <body name="right_l6" pos="0 0 0.1">
                      <joint name="right_j6" range="-4.7 4.7"/>
                      <geom type="cylinder" size="0.04 0.02" pos="0 0 0.02"/>
                      <site name="right_hand" pos="0 0 0.06"/>
                      <site name="right_hand_camera" pos="0.04 0 0.03"/>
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
    <velocity class="sawyer" name="v0" joint="right_j0" ctrlrange="-1.74 1.74"/>
    <velocity class="sawyer" name="v1" joint="right_j1" ctrlrange="-1.33 1.33"/>
    <velocity class="sawyer" name="v2" joint="right_j2" ctrlrange="-1.95 1.95"/>
    <velocity class="sawyer" name="v3" joint="right_j3" ctrlrange="-1.95 1.95"/>
    <velocity class="sawyer" name="v4" joint="right_j4" ctrlrange="-3.48 3.48"/>
    <velocity class="sawyer" name="v5" joint="right_j5" ctrlrange="-3.48 3.48"/>
    <velocity class="sawyer" name="v6" joint="right_j6" ctrlrange="-4.63 4.63"/>
  </actuator>
  <keyframe>
    <key name="ready" qpos="0 0 -0.5 0 1.2 0 0.8 0"/>
  </keyframe>
</mujoco>
