<!--
  The simulated multi-task experiment (ANDP paper, section "Multi-task"): the Panda, a floor, a light and a
  0.2 x 2 x 2 m sign 3.5 m in front of the robot (centre x = 3.5 m, z = 1 m), seen by the hand camera
  `hand_cam` in the start pose. The sign's face shows one of three textures (materials sign_sine, sign_line,
  sign_curve); andp::sim::SignBoard swaps the material at run time (geom_matid of geom `sign`).
  A 2-D texture on a box is projected on the geom's local x-y plane, so the box's thin axis is its local z,
  pointing at the robot (world -x); local y = world up, so the picture stands upright.
  Texture paths are relative to this file's folder (MuJoCo resolves included files' paths against the main XML).
-->
<mujoco model="multitask_scene">
  <include file="panda.xml"/>

  <visual>
    <global offwidth="640" offheight="480"/>
    <!-- No multisampling: at 64x64 it tripled the hand camera's cost (4.0 vs 1.35 ms per frame) and kept the
         camera loop below 15x real time. Images for training and for closed-loop runs both come from here. -->
    <quality offsamples="0"/>
    <headlight ambient="0.3 0.3 0.3" diffuse="0.5 0.5 0.5" specular="0 0 0"/>
  </visual>

  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.2 0.3 0.4" rgb2="0.3 0.4 0.5" width="256" height="256"/>
    <material name="floor" texture="grid" texrepeat="8 8" reflectance="0"/>
    <texture name="sign_sine" type="2d" file="textures/sign_sine.png"/>
    <texture name="sign_line" type="2d" file="textures/sign_line.png"/>
    <texture name="sign_curve" type="2d" file="textures/sign_curve.png"/>
    <material name="sign_sine" texture="sign_sine" texuniform="false" texrepeat="1 1" specular="0" shininess="0"/>
    <material name="sign_line" texture="sign_line" texuniform="false" texrepeat="1 1" specular="0" shininess="0"/>
    <material name="sign_curve" texture="sign_curve" texuniform="false" texrepeat="1 1" specular="0" shininess="0"/>
  </asset>

  <worldbody>
    <!-- Shadows cost ~10x in offscreen rendering: no light casts one. -->
    <light name="sun" directional="true" pos="0 0 4" dir="0.3 0 -1" castshadow="false" diffuse="0.6 0.6 0.6"/>
    <geom name="floor" type="plane" size="6 6 0.05" material="floor" contype="1" conaffinity="3"/>
    <body name="sign_board" pos="3.5 0 1.0" xyaxes="0 -1 0 0 0 1">
      <geom name="sign" type="box" size="1 1 0.1" material="sign_line" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
</mujoco>
