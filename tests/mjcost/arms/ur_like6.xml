<!-- A UR-type 6-DOF arm written for mjcost's tests (not a vendor file): <default> classes,
     joints of +-2 pi, a continuous wrist (limited="false"), general position actuators,
     the end-effector site "attachment_site" on the last link, no keyframe, no limits numerics. -->
<mujoco model="ur_like6">
  <compiler angle="radian" autolimits="true"/>
  <option integrator="implicitfast"/>
  <default>
    <default class="ur">
      <joint axis="0 1 0" range="-6.28319 6.28319" damping="200" armature="0.1"/>
      <general gaintype="fixed" biastype="affine" gainprm="3500" biasprm="0 -3500 0"
               forcerange="-150 150"/>
      <default class="visual">
        <geom type="capsule" contype="0" conaffinity="0" group="2" rgba="0.7 0.7 0.75 1"/>
      </default>
      <default class="collision">
        <geom type="capsule" group="2" rgba="0.45 0.65 0.8 1"/>
      </default>
      <default class="wrist">
        <joint damping="15"/>
        <general forcerange="-28 28" gainprm="3000" biasprm="0 -3000 0"/>
      </default>
    </default>
  </default>
  <worldbody>
    <light name="spot" pos="0 0 3" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="2 2 0.1"/>
    <body name="base" childclass="ur">
      <geom class="collision" type="cylinder" size="0.075 0.045" pos="0 0 0.045"/>
      <body name="shoulder_link" pos="0 0 0.163">
        <joint name="shoulder_pan_joint" axis="0 0 1"/>
        <geom class="collision" size="0.06 0.06"/>
        <body name="upper_arm_link" pos="0 0.138 0" quat="1 0 1 0">
          <joint name="shoulder_lift_joint"/>
          <geom class="collision" size="0.055 0.2" pos="0 0 0.2125"/>
          <geom class="visual" size="0.057 0.2" pos="0 0 0.2125"/>
          <body name="forearm_link" pos="0 -0.131 0.425">
            <joint name="elbow_joint" range="-3.1415 3.1415"/>
            <geom class="collision" size="0.04 0.19" pos="0 0 0.196"/>
            <body name="wrist_1_link" pos="0 0 0.392" quat="1 0 1 0">
              <joint name="wrist_1_joint" class="wrist"/>
              <geom class="collision" size="0.04 0.04" pos="0 0.127 0" quat="1 1 0 0"/>
              <body name="wrist_2_link" pos="0 0.127 0">
                <joint name="wrist_2_joint" class="wrist" axis="0 0 1"/>
                <geom class="collision" size="0.04 0.04" pos="0 0 0.1"/>
                <body name="wrist_3_link" pos="0 0 0.1">
                  <joint name="wrist_3_joint" class="wrist" limited="false"/>
                  <geom class="collision" size="0.038 0.02" pos="0 0.08 0" quat="1 1 0 0"/>
                  <site name="attachment_site" pos="0 0.1 0" quat="-1 1 0 0"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <general class="ur" name="shoulder_pan" joint="shoulder_pan_joint" ctrlrange="-6.2831 6.2831"/>
    <general class="ur" name="shoulder_lift" joint="shoulder_lift_joint" ctrlrange="-6.2831 6.2831"/>
    <general class="ur" name="elbow" joint="elbow_joint" ctrlrange="-3.1415 3.1415"/>
    <general class="wrist" name="wrist_1" joint="wrist_1_joint" ctrlrange="-6.2831 6.2831"/>
    <general class="wrist" name="wrist_2" joint="wrist_2_joint" ctrlrange="-6.2831 6.2831"/>
    <general class="wrist" name="wrist_3" joint="wrist_3_joint"/>
  </actuator>
</mujoco>
