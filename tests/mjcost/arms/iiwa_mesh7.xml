<!-- An iiwa-type 7-DOF arm written for mjcost's tests (not a vendor file): mesh collision
     geoms (STL and OBJ in assets/, resolved relative to this file), ranges in degrees,
     motor (torque) actuators, a keyframe "home", the site "tcp" on the flange body. -->
<mujoco model="iiwa_mesh7">
  <compiler angle="degree" meshdir="assets" autolimits="true"/>
  <option timestep="0.002"/>
  <asset>
    <mesh name="base" file="base.stl"/>
    <mesh name="link" file="link.stl"/>
    <mesh name="link_short" file="link.stl" scale="0.9 0.9 0.6"/>
    <mesh name="flange" file="flange.obj"/>
    <material name="orange" rgba="0.95 0.45 0.1 1"/>
  </asset>
  <default>
    <default class="iiwa">
      <joint damping="0.5" axis="0 0 1"/>
      <geom type="mesh" material="orange"/>
      <motor ctrlrange="-176 176"/>
      <default class="pitch">
        <joint axis="0 1 0" range="-120 120"/>
      </default>
      <default class="roll">
        <joint range="-170 170"/>
      </default>
    </default>
  </default>
  <worldbody>
    <body name="iiwa_link_0" childclass="iiwa">
      <geom mesh="base"/>
      <body name="iiwa_link_1" pos="0 0 0.1575">
        <joint name="iiwa_joint_1" class="roll"/>
        <geom mesh="link_short"/>
        <body name="iiwa_link_2" pos="0 0 0.2025">
          <joint name="iiwa_joint_2" class="pitch"/>
          <geom mesh="link_short"/>
          <body name="iiwa_link_3" pos="0 0 0.2">
            <joint name="iiwa_joint_3" class="roll"/>
            <geom mesh="link_short"/>
            <body name="iiwa_link_4" pos="0 0 0.22">
              <joint name="iiwa_joint_4" class="pitch" axis="0 -1 0"/>
              <geom mesh="link_short"/>
              <body name="iiwa_link_5" pos="0 0 0.2">
                <joint name="iiwa_joint_5" class="roll"/>
                <geom mesh="link_short" pos="0 0 0.02"/>
                <body name="iiwa_link_6" pos="0 0 0.2">
                  <joint name="iiwa_joint_6" class="pitch"/>
                  <geom mesh="flange"/>
                  <body name="iiwa_link_7" pos="0 0 0.06">
                    <joint name="iiwa_joint_7" range="-175 175"/>
                    <geom mesh="flange"/>
                    <body name="flange" pos="0 0 0.066">
                      <site name="tcp" size="0.01"/>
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
    <motor class="iiwa" name="a1" joint="iiwa_joint_1"/>
    <motor class="iiwa" name="a2" joint="iiwa_joint_2"/>
    <motor class="iiwa" name="a3" joint="iiwa_joint_3"/>
    <motor class="iiwa" name="a4" joint="iiwa_joint_4"/>
    <motor class="iiwa" name="a5" joint="iiwa_joint_5" ctrlrange="-110 110"/>
    <motor class="iiwa" name="a6" joint="iiwa_joint_6" ctrlrange="-40 40"/>
    <motor class="iiwa" name="a7" joint="iiwa_joint_7" ctrlrange="-40 40"/>
  </actuator>
  <keyframe>
    <key name="home" qpos="0 -0.6 0 1.9 0 -0.9 0"/>
  </keyframe>
</mujoco>
