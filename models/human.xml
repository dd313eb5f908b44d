<!--
  human: a capsule skeleton of one person, replayed from Kinect v2 joint positions.

  Every one of the 25 Kinect joints is a mocap body <joint> (snake case, e.g. hand_right =
  HandRight, joint 11) with a sphere; every one of the 24 bones is a mocap body bone_<child joint>
  (e.g. bone_elbow_right = ShoulderRight-ElbowRight) with a capsule along its local z axis.
  mjcost.sim.build attaches this file with the prefix "human_", so the scene's names are
  human_hand_right, human_bone_elbow_right, ... (mjcost.sim.skeleton.JOINT_BODY_NAMES). mjcost.sim.replay computes the bone poses (midpoint, +z along the bone) and
  capsule half-lengths from the joint positions every frame; see mjcost/skeleton.py.
  The default pose below stands at the origin facing +x. No geom collides with anything
  (contype = conaffinity = 0). Geom group 2.

  Bone lengths of a standing ~1.75 m adult (as irl.data.synth.standing_pose) and mjcost.sim.skeleton (BONES, BONE_RADII).
  Standalone it has its own floor and light, which mjcost.sim.build drops.
-->
<mujoco model="human">
  <compiler angle="radian" autolimits="true"/>
  <default>
    <default class="human">
      <geom contype="0" conaffinity="0" group="2" density="0"/>
    </default>
  </default>
  <worldbody>
    <light name="light" pos="1 -1 3" dir="-0.3 0.3 -1" directional="true"/>
    <geom name="floor" type="plane" size="2 2 0.05" rgba="0.6 0.6 0.6 1"/>
    <body name="spine_base" mocap="true" pos="0 0 0.95"><!-- 0 SpineBase -->
      <geom name="spine_base" class="human" type="sphere" size="0.06" rgba="0.22 0.22 0.30 1"/>
    </body>
    <body name="spine_mid" mocap="true" pos="0 0 1.2"><!-- 1 SpineMid -->
      <geom name="spine_mid" class="human" type="sphere" size="0.06" rgba="0.30 0.42 0.68 1"/>
    </body>
    <body name="neck" mocap="true" pos="0 0 1.5"><!-- 2 Neck -->
      <geom name="neck" class="human" type="sphere" size="0.035" rgba="0.30 0.42 0.68 1"/>
    </body>
    <body name="head" mocap="true" pos="0.01 0 1.63"><!-- 3 Head -->
      <geom name="head" class="human" type="sphere" size="0.1" rgba="0.88 0.72 0.60 1"/>
    </body>
    <body name="shoulder_left" mocap="true" pos="0 0.19 1.41"><!-- 4 ShoulderLeft -->
      <geom name="shoulder_left" class="human" type="sphere" size="0.035" rgba="0.30 0.42 0.68 1"/>
    </body>
    <body name="elbow_left" mocap="true" pos="0 0.22 1.13"><!-- 5 ElbowLeft -->
      <geom name="elbow_left" class="human" type="sphere" size="0.035" rgba="0.30 0.42 0.68 1"/>
    </body>
    <body name="wrist_left" mocap="true" pos="0.02 0.23 0.88"><!-- 6 WristLeft -->
      <geom name="wrist_left" class="human" type="sphere" size="0.035" rgba="0.30 0.42 0.68 1"/>
    </body>
    <body name="hand_left" mocap="true" pos="0.02 0.23 0.81"><!-- 7 HandLeft -->
      <geom name="hand_left" class="human" type="sphere" size="0.04" rgba="0.88 0.72 0.60 1"/>
    </body>
    <body name="shoulder_right" mocap="true" pos="0 -0.19 1.41"><!-- 8 ShoulderRight -->
      <geom name="shoulder_right" class="human" type="sphere" size="0.035" rgba="0.30 0.42 0.68 1"/>
    </body>
    <body name="elbow_right" mocap="true" pos="0 -0.22 1.13"><!-- 9 ElbowRight -->
      <geom name="elbow_right" class="human" type="sphere" size="0.035" rgba="0.30 0.42 0.68 1"/>
    </body>
    <body name="wrist_right" mocap="true" pos="0.02 -0.23 0.88"><!-- 10 WristRight -->
      <geom name="wrist_right" class="human" type="sphere" size="0.035" rgba="0.30 0.42 0.68 1"/>
    </body>
    <body name="hand_right" mocap="true" pos="0.02 -0.23 0.81"><!-- 11 HandRight -->
      <geom name="hand_right" class="human" type="sphere" size="0.04" rgba="0.88 0.72 0.60 1"/>
    </body>
    <body name="hip_left" mocap="true" pos="0 0.09 0.9"><!-- 12 HipLeft -->
      <geom name="hip_left" class="human" type="sphere" size="0.035" rgba="0.22 0.22 0.30 1"/>
    </body>
    <body name="knee_left" mocap="true" pos="0.02 0.1 0.5"><!-- 13 KneeLeft -->
      <geom name="knee_left" class="human" type="sphere" size="0.035" rgba="0.22 0.22 0.30 1"/>
    </body>
    <body name="ankle_left" mocap="true" pos="0 0.1 0.08"><!-- 14 AnkleLeft -->
      <geom name="ankle_left" class="human" type="sphere" size="0.035" rgba="0.22 0.22 0.30 1"/>
    </body>
    <body name="foot_left" mocap="true" pos="0.1 0.1 0.03"><!-- 15 FootLeft -->
      <geom name="foot_left" class="human" type="sphere" size="0.035" rgba="0.22 0.22 0.30 1"/>
    </body>
    <body name="hip_right" mocap="true" pos="0 -0.09 0.9"><!-- 16 HipRight -->
      <geom name="hip_right" class="human" type="sphere" size="0.035" rgba="0.22 0.22 0.30 1"/>
    </body>
    <body name="knee_right" mocap="true" pos="0.02 -0.1 0.5"><!-- 17 KneeRight -->
      <geom name="knee_right" class="human" type="sphere" size="0.035" rgba="0.22 0.22 0.30 1"/>
    </body>
    <body name="ankle_right" mocap="true" pos="0 -0.1 0.08"><!-- 18 AnkleRight -->
      <geom name="ankle_right" class="human" type="sphere" size="0.035" rgba="0.22 0.22 0.30 1"/>
    </body>
    <body name="foot_right" mocap="true" pos="0.1 -0.1 0.03"><!-- 19 FootRight -->
      <geom name="foot_right" class="human" type="sphere" size="0.035" rgba="0.22 0.22 0.30 1"/>
    </body>
    <body name="spine_shoulder" mocap="true" pos="0 0 1.43"><!-- 20 SpineShoulder -->
      <geom name="spine_shoulder" class="human" type="sphere" size="0.06" rgba="0.30 0.42 0.68 1"/>
    </body>
    <body name="hand_tip_left" mocap="true" pos="0.03 0.23 0.74"><!-- 21 HandTipLeft -->
      <geom name="hand_tip_left" class="human" type="sphere" size="0.018" rgba="0.88 0.72 0.60 1"/>
    </body>
    <body name="thumb_left" mocap="true" pos="0.05 0.21 0.83"><!-- 22 ThumbLeft -->
      <geom name="thumb_left" class="human" type="sphere" size="0.018" rgba="0.88 0.72 0.60 1"/>
    </body>
    <body name="hand_tip_right" mocap="true" pos="0.03 -0.23 0.74"><!-- 23 HandTipRight -->
      <geom name="hand_tip_right" class="human" type="sphere" size="0.018" rgba="0.88 0.72 0.60 1"/>
    </body>
    <body name="thumb_right" mocap="true" pos="0.05 -0.21 0.83"><!-- 24 ThumbRight -->
      <geom name="thumb_right" class="human" type="sphere" size="0.018" rgba="0.88 0.72 0.60 1"/>
    </body>
    <body name="bone_spine_mid" mocap="true" pos="0 0 1.075" quat="1 -0 0 0"><!-- SpineBase - SpineMid -->
      <geom name="bone_spine_mid" class="human" type="capsule" size="0.12 0.125" rgba="0.30 0.42 0.68 1"/>
    </body>
    <body name="bone_spine_shoulder" mocap="true" pos="0 0 1.315" quat="1 -0 0 0"><!-- SpineMid - SpineShoulder -->
      <geom name="bone_spine_shoulder" class="human" type="capsule" size="0.13 0.115" rgba="0.30 0.42 0.68 1"/>
    </body>
    <body name="bone_neck" mocap="true" pos="0 0 1.465" quat="1 -0 0 0"><!-- SpineShoulder - Neck -->
      <geom name="bone_neck" class="human" type="capsule" size="0.05 0.035" rgba="0.30 0.42 0.68 1"/>
    </body>
    <body name="bone_head" mocap="true" pos="0.005 0 1.565" quat="0.9993 -0 0.03838 0"><!-- Neck - Head -->
      <geom name="bone_head" class="human" type="capsule" size="0.055 0.06519" rgba="0.88 0.72 0.60 1"/>
    </body>
    <body name="bone_shoulder_left" mocap="true" pos="0 0.095 1.42" quat="0.6691 -0.7432 0 0"><!-- SpineShoulder - ShoulderLeft -->
      <geom name="bone_shoulder_left" class="human" type="capsule" size="0.055 0.09552" rgba="0.30 0.42 0.68 1"/>
    </body>
    <body name="bone_elbow_left" mocap="true" pos="0 0.205 1.27" quat="0.05334 -0.9986 0 0"><!-- ShoulderLeft - ElbowLeft -->
      <geom name="bone_elbow_left" class="human" type="capsule" size="0.05 0.1408" rgba="0.30 0.42 0.68 1"/>
    </body>
    <body name="bone_wrist_left" mocap="true" pos="0.01 0.225 1.005" quat="0.04459 -0.4468 0.8935 0"><!-- ElbowLeft - WristLeft -->
      <geom name="bone_wrist_left" class="human" type="capsule" size="0.042 0.1255" rgba="0.30 0.42 0.68 1"/>
    </body>
    <body name="bone_hand_left" mocap="true" pos="0.02 0.23 0.845" quat="0 1 0 0"><!-- WristLeft - HandLeft -->
      <geom name="bone_hand_left" class="human" type="capsule" size="0.035 0.035" rgba="0.88 0.72 0.60 1"/>
    </body>
    <body name="bone_hand_tip_left" mocap="true" pos="0.025 0.23 0.775" quat="0.07089 -0 0.9975 0"><!-- HandLeft - HandTipLeft -->
      <geom name="bone_hand_tip_left" class="human" type="capsule" size="0.02 0.03536" rgba="0.88 0.72 0.60 1"/>
    </body>
    <body name="bone_thumb_left" mocap="true" pos="0.035 0.22 0.855" quat="0.3073 0.5279 0.7918 0"><!-- WristLeft - ThumbLeft -->
      <geom name="bone_thumb_left" class="human" type="capsule" size="0.015 0.03082" rgba="0.88 0.72 0.60 1"/>
    </body>
    <body name="bone_shoulder_right" mocap="true" pos="0 -0.095 1.42" quat="0.6691 0.7432 0 0"><!-- SpineShoulder - ShoulderRight -->
      <geom name="bone_shoulder_right" class="human" type="capsule" size="0.055 0.09552" rgba="0.30 0.42 0.68 1"/>
    </body>
    <body name="bone_elbow_right" mocap="true" pos="0 -0.205 1.27" quat="0.05334 0.9986 0 0"><!-- ShoulderRight - ElbowRight -->
      <geom name="bone_elbow_right" class="human" type="capsule" size="0.05 0.1408" rgba="0.30 0.42 0.68 1"/>
    </body>
    <body name="bone_wrist_right" mocap="true" pos="0.01 -0.225 1.005" quat="0.04459 0.4468 0.8935 0"><!-- ElbowRight - WristRight -->
      <geom name="bone_wrist_right" class="human" type="capsule" size="0.042 0.1255" rgba="0.30 0.42 0.68 1"/>
    </body>
    <body name="bone_hand_right" mocap="true" pos="0.02 -0.23 0.845" quat="0 1 0 0"><!-- WristRight - HandRight -->
      <geom name="bone_hand_right" class="human" type="capsule" size="0.035 0.035" rgba="0.88 0.72 0.60 1"/>
    </body>
    <body name="bone_hand_tip_right" mocap="true" pos="0.025 -0.23 0.775" quat="0.07089 -0 0.9975 0"><!-- HandRight - HandTipRight -->
      <geom name="bone_hand_tip_right" class="human" type="capsule" size="0.02 0.03536" rgba="0.88 0.72 0.60 1"/>
    </body>
    <body name="bone_thumb_right" mocap="true" pos="0.035 -0.22 0.855" quat="0.3073 -0.5279 0.7918 0"><!-- WristRight - ThumbRight -->
      <geom name="bone_thumb_right" class="human" type="capsule" size="0.015 0.03082" rgba="0.88 0.72 0.60 1"/>
    </body>
    <body name="bone_hip_left" mocap="true" pos="0 0.045 0.925" quat="0.5071 -0.8619 0 0"><!-- SpineBase - HipLeft -->
      <geom name="bone_hip_left" class="human" type="capsule" size="0.08 0.05148" rgba="0.22 0.22 0.30 1"/>
    </body>
    <body name="bone_knee_left" mocap="true" pos="0.01 0.095 0.7" quat="0.02792 -0.447 0.8941 0"><!-- HipLeft - KneeLeft -->
      <geom name="bone_knee_left" class="human" type="capsule" size="0.075 0.2003" rgba="0.22 0.22 0.30 1"/>
    </body>
    <body name="bone_ankle_left" mocap="true" pos="0.01 0.1 0.29" quat="0.02379 -0 -0.9997 0"><!-- KneeLeft - AnkleLeft -->
      <geom name="bone_ankle_left" class="human" type="capsule" size="0.055 0.2102" rgba="0.22 0.22 0.30 1"/>
    </body>
    <body name="bone_foot_left" mocap="true" pos="0.05 0.1 0.055" quat="0.5257 -0 0.8507 0"><!-- AnkleLeft - FootLeft -->
      <geom name="bone_foot_left" class="human" type="capsule" size="0.04 0.0559" rgba="0.22 0.22 0.30 1"/>
    </body>
    <body name="bone_hip_right" mocap="true" pos="0 -0.045 0.925" quat="0.5071 0.8619 0 0"><!-- SpineBase - HipRight -->
      <geom name="bone_hip_right" class="human" type="capsule" size="0.08 0.05148" rgba="0.22 0.22 0.30 1"/>
    </body>
    <body name="bone_knee_right" mocap="true" pos="0.01 -0.095 0.7" quat="0.02792 0.447 0.8941 0"><!-- HipRight - KneeRight -->
      <geom name="bone_knee_right" class="human" type="capsule" size="0.075 0.2003" rgba="0.22 0.22 0.30 1"/>
    </body>
    <body name="bone_ankle_right" mocap="true" pos="0.01 -0.1 0.29" quat="0.02379 -0 -0.9997 0"><!-- KneeRight - AnkleRight -->
      <geom name="bone_ankle_right" class="human" type="capsule" size="0.055 0.2102" rgba="0.22 0.22 0.30 1"/>
    </body>
    <body name="bone_foot_right" mocap="true" pos="0.05 -0.1 0.055" quat="0.5257 -0 0.8507 0"><!-- AnkleRight - FootRight -->
      <geom name="bone_foot_right" class="human" type="capsule" size="0.04 0.0559" rgba="0.22 0.22 0.30 1"/>
    </body>
  </worldbody>
</mujoco>
