<!--
  The pouring experiment (ANDP paper, "Physical Robot Experiment", here simulated): the Panda holds a cup with
  small free spheres ("liquid") and pours them into a bowl on a table.

  This file is a TEMPLATE read by andp::sim::build_pouring_xml (src/sim/pouring.hpp), which generates the
  scene actually simulated (MuJoCo 2.2.2 has no mjSpec, so the variable part is written as text):
    1. <include file="panda.xml"/> is replaced by panda.xml's elements (minus its <option>), and the block
       between the "cup:begin" and "cup:end" comments is moved INTO the Panda's hand body, right after the
       `tcp` site: the cup is a rigid child of the hand (no weld to drift, no extra degrees of freedom). Its
       pos/quat below are therefore in the HAND frame. Loaded on its own (mujoco-simulate), this template shows
       the cup at the world origin and no spheres.
    2. the "particles" comment is replaced by N bodies `particle<k>` (free joint + sphere geom), N a
       parameter; their parking positions here do not matter, the code places them in the cup.
  No keyframe (it would have to cover every particle's qpos): the state is set in code.

  Cup (cup frame: z along the cup axis, up while carrying): square, inner half-width 0.028 m, 0.07 m deep,
  base top face at z = 0. It sits 0.075 m along hand +x (in front of the fingers, which slide along hand y),
  so tilting about the hand x axis (world x in the start pose) pours sideways without passing over a finger
  (pouring over a finger bounced every sphere away; pouring about world y ran the wrist into the q6 limit:
  measured while building this scene).
  Bowl: square, inner half-width given by the custom numeric `bowl_inner` (half x, half y, rim height above
  the bowl body origin, m), a 20 mm thick base (thin bases let falling spheres tunnel).

  Physics: dt 2 ms, Euler, CG solver with 20 iterations (tolerance 1e-6), nconmax 400 / njmax 1600. 20, not
  30: the pour phase runs at 8.5x real time instead of 7.8x and the validation sweep pours as well or better
  (results/pouring/recipe_selection.md). Euler, not implicit: MuJoCo
  2.2.2's implicit integrator differentiates every force by every velocity, Coriolis included, a cost that grows
  with the spheres' free joints times the bodies (30 spheres: 2.2x real time for the physics alone, Euler 16x).
  Euler integrates the joint damping implicitly but the actuators' bias damping explicitly (unstable for the
  servos' kv at 2 ms), so the sim moves each servo's kv into its joint's damping and applies the torque limit
  in code (andp::sim::pouring_sim_config, PandaSimConfig::servo_damping_in_joints): the arm tracks the expert as
  closely as with the implicit integrator (0.3 mm/s RMS twist error, measured).

  Contact classes: arm contype 2 / conaffinity 1; world (floor, table, bowl) 1 / 3; cup 4 / 4 (touches only
  spheres); spheres 4 / 7 (touch everything).
-->
<mujoco model="pouring_scene">
  <include file="panda.xml"/>
  <option timestep="0.002" integrator="Euler" solver="CG" iterations="20" tolerance="1e-6"/>
  <size nconmax="400" njmax="1600"/>

  <visual>
    <global offwidth="640" offheight="480"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5" specular="0 0 0"/>
  </visual>

  <custom>
    <numeric name="bowl_inner" data="0.075 0.075 0.08"/>
  </custom>

  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.2 0.3 0.4" rgb2="0.3 0.4 0.5" width="256" height="256"/>
    <material name="floor" texture="grid" texrepeat="8 8" reflectance="0"/>
  </asset>

  <worldbody>
    <light name="sun" directional="true" pos="0 0 4" dir="0.3 0.2 -1" castshadow="false" diffuse="0.6 0.6 0.6"/>
    <geom name="floor" type="plane" size="4 4 0.05" material="floor" contype="1" conaffinity="3"/>
    <geom name="table" type="box" pos="0.6 0.15 0.1" size="0.25 0.35 0.1" rgba="0.55 0.4 0.3 1" contype="1" conaffinity="3"/>

    <body name="bowl" pos="0.57 0.16 0.2">
      <geom name="bowl_base" type="box" pos="0 0 0.01" size="0.085 0.085 0.01" rgba="0.2 0.5 0.8 1" contype="1" conaffinity="3"/>
      <geom name="bowl_wall_px" type="box" pos="0.08 0 0.05" size="0.005 0.085 0.03" rgba="0.2 0.5 0.8 1" contype="1" conaffinity="3"/>
      <geom name="bowl_wall_nx" type="box" pos="-0.08 0 0.05" size="0.005 0.085 0.03" rgba="0.2 0.5 0.8 1" contype="1" conaffinity="3"/>
      <geom name="bowl_wall_py" type="box" pos="0 0.08 0.05" size="0.085 0.005 0.03" rgba="0.2 0.5 0.8 1" contype="1" conaffinity="3"/>
      <geom name="bowl_wall_ny" type="box" pos="0 -0.08 0.05" size="0.085 0.005 0.03" rgba="0.2 0.5 0.8 1" contype="1" conaffinity="3"/>
    </body>

    <!-- cup:begin (moved into the hand body by the scene builder; pos/quat in the hand frame) -->
    <body name="cup" pos="0.075 0 0.095" quat="0 1 0 0">
      <inertial pos="0 0 0.03" mass="0.12" diaginertia="1.2e-4 1.2e-4 8e-5"/>
      <geom name="cup_base" type="box" pos="0 0 -0.005" size="0.032 0.032 0.005" rgba="0.9 0.6 0.1 1" contype="4" conaffinity="4"/>
      <geom name="cup_wall_px" type="box" pos="0.032 0 0.035" size="0.004 0.036 0.035" rgba="0.9 0.6 0.1 1" contype="4" conaffinity="4"/>
      <geom name="cup_wall_nx" type="box" pos="-0.032 0 0.035" size="0.004 0.036 0.035" rgba="0.9 0.6 0.1 1" contype="4" conaffinity="4"/>
      <geom name="cup_wall_py" type="box" pos="0 0.032 0.035" size="0.036 0.004 0.035" rgba="0.9 0.6 0.1 1" contype="4" conaffinity="4"/>
      <geom name="cup_wall_ny" type="box" pos="0 -0.032 0.035" size="0.036 0.004 0.035" rgba="0.9 0.6 0.1 1" contype="4" conaffinity="4"/>
      <site name="cup_mouth" pos="0 0 0.07" size="0.005" rgba="0 1 0 1"/>
    </body>
    <!-- cup:end -->

    <!-- particles -->
  </worldbody>
</mujoco>
