<!--
  scene: the room the arm and the replayed human share. Floor, a table, lights and cameras.

  Nominal layout (mjcost.sim.build.build_scene moves the table and re-aims the cameras for the actual
  arm base and human positions): the arm base stands at the origin facing +x, the human about
  1.2 m in front of it facing -x, the table to the arm's left (+y).
  Cameras: front (behind and beside the arm, looking at the human's front), side (profile of the
  arm-human line) and top (overhead). World geoms are contype=1 conaffinity=2: they touch the
  arm (contype=2 conaffinity=1), not each other or the costmap spheres (contype=1 conaffinity=2).
  Built-in procedural textures only.
-->
<mujoco model="scene">
  <compiler angle="radian" autolimits="true"/>

  <visual>
    <global offwidth="1920" offheight="1080" azimuth="-60" elevation="-20"/>
    <quality shadowsize="1024"/>
    <headlight ambient="0.25 0.25 0.25" diffuse="0.3 0.3 0.3" specular="0.1 0.1 0.1"/>
    <rgba haze="0.9 0.92 0.95 1"/>
  </visual>

  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.75 0.82 0.92" rgb2="0.97 0.97 0.98"
             width="256" height="1536"/>
    <texture name="floor_grid" type="2d" builtin="checker" rgb1="0.82 0.82 0.80" rgb2="0.72 0.72 0.72"
             mark="edge" markrgb="0.6 0.6 0.6" width="512" height="512"/>
    <material name="floor_grid" texture="floor_grid" texrepeat="8 8" texuniform="true" reflectance="0.05"/>
    <material name="wood" rgba="0.62 0.45 0.30 1" specular="0.2"/>
  </asset>

  <default>
    <default class="world">
      <geom contype="1" conaffinity="2" group="0"/>
    </default>
  </default>

  <worldbody>
    <light name="key" pos="1.5 -2.0 4.0" dir="-0.3 0.4 -1" directional="true" castshadow="true"
           diffuse="0.5 0.5 0.5"/>
    <light name="fill" pos="-2.0 2.0 3.0" dir="0.4 -0.4 -1" directional="true" castshadow="false"
           diffuse="0.15 0.15 0.15"/>
    <geom name="floor" class="world" type="plane" size="4 4 0.05" material="floor_grid"/>

    <body name="table" pos="0.35 0.75 0">
      <geom name="table_top" class="world" type="box" size="0.3 0.2 0.02" pos="0 0 0.72" material="wood"/>
      <geom name="table_leg1" class="world" type="box" size="0.02 0.02 0.35" pos="0.27 0.17 0.35" material="wood"/>
      <geom name="table_leg2" class="world" type="box" size="0.02 0.02 0.35" pos="-0.27 0.17 0.35" material="wood"/>
      <geom name="table_leg3" class="world" type="box" size="0.02 0.02 0.35" pos="0.27 -0.17 0.35" material="wood"/>
      <geom name="table_leg4" class="world" type="box" size="0.02 0.02 0.35" pos="-0.27 -0.17 0.35" material="wood"/>
    </body>

    <camera name="front" pos="-1.3 -1.1 2.0" xyaxes="0.4315 -0.9021 0 0.3003 0.1436 0.9430" fovy="50"/>
    <camera name="side" pos="0.6 -3.0 1.5" xyaxes="1 0 0 0 0.1322 0.9912" fovy="45"/>
    <camera name="top" pos="0.6 -0.01 4.2" xyaxes="1 0 0 0 1 0.0029" fovy="50"/>
  </worldbody>
</mujoco>
