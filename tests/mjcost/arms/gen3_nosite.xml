<!-- A Kinova Gen3-type arm written for mjcost's tests (not a vendor file): no sites at all,
     joints 1, 3 and 5 continuous (no range), a two-finger gripper with its own slide joints
     and position actuators (gripper joints are not arm joints), a tendon-coupled finger
     actuator, a base 0.12 m above the file's origin (as an xArm's). The end effector must be
     named: a body. -->
<mujoco model="gen3_nosite">
  <compiler angle="radian"/>
  <default>
    <joint damping="0.1" armature="0.1"/>
    <geom type="capsule" size="0.045" rgba="0.2 0.2 0.25 1"/>
    <default class="finger">
      <joint type="slide" axis="0 1 0" range="0 0.04" damping="1"/>
      <geom type="box" size="0.008 0.01 0.03" rgba="0.8 0.8 0.8 1"/>
    </default>
  </default>
  <worldbody>
    <body name="base_link" pos="0 0 0.12">
      <geom type="cylinder" size="0.05 0.05" pos="0 0 0.05"/>
      <body name="shoulder_link" pos="0 0 0.156">
        <joint name="joint_1" axis="0 0 1"/>
        <geom fromto="0 0 0 0 0 0.128"/>
        <body name="half_arm_1_link" pos="0 0 0.128">
          <joint name="joint_2" axis="0 1 0" range="-2.24 2.24" limited="true"/>
          <geom fromto="0 0 0 0 0 0.21"/>
          <body name="half_arm_2_link" pos="0 0 0.21">
            <joint name="joint_3" axis="0 0 1"/>
            <geom fromto="0 0 0 0 0 0.21"/>
            <body name="forearm_link" pos="0 0 0.21">
              <joint name="joint_4" axis="0 1 0" range="-2.57 2.57" limited="true"/>
              <geom fromto="0 0 0 0 0 0.2" size="0.04"/>
              <body name="spherical_wrist_1_link" pos="0 0 0.2">
                <joint name="joint_5" axis="0 0 1"/>
                <geom fromto="0 0 0 0 0 0.1" size="0.035"/>
                <body name="spherical_wrist_2_link" pos="0 0 0.1">
                  <joint name="joint_6" axis="0 1 0" range="-2.09 2.09" limited="true"/>
                  <geom fromto="0 0 0 0 0 0.1" size="0.035"/>
                  <body name="bracelet_link" pos="0 0 0.1">
                    <joint name="joint_7" axis="0 0 1" range="-6.2832 6.2832" limited="true"/>
                    <geom type="cylinder" size="0.04 0.03" pos="0 0 0.03"/>
                    <body name="gripper_base" pos="0 0 0.06">
                      <geom type="box" size="0.03 0.05 0.015"/>
                      <body name="left_finger" pos="0 0.01 0.045">
                        <joint name="left_finger_joint" class="finger"/>
                        <geom class="finger"/>
                      </body>
                      <body name="right_finger" pos="0 -0.01 0.045">
                        <joint name="right_finger_joint" class="finger" axis="0 -1 0"/>
                        <geom class="finger"/>
                      </body>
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
  <tendon>
    <fixed name="split">
      <joint joint="left_finger_joint" coef="0.5"/>
      <joint joint="right_finger_joint" coef="0.5"/>
    </fixed>
  </tendon>
  <actuator>
    <motor name="m1" joint="joint_1" ctrlrange="-39 39"/>
    <motor name="m2" joint="joint_2" ctrlrange="-39 39"/>
    <motor name="m3" joint="joint_3" ctrlrange="-39 39"/>
    <motor name="m4" joint="joint_4" ctrlrange="-39 39"/>
    <motor name="m5" joint="joint_5" ctrlrange="-9 9"/>
    <motor name="m6" joint="joint_6" ctrlrange="-9 9"/>
    <motor name="m7" joint="joint_7" ctrlrange="-9 9"/>
    <position name="fingers" tendon="split" kp="100" ctrlrange="0 0.04"/>
  </actuator>
</mujoco>
