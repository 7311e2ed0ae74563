<!--
  Franka Emika Panda built from published numbers only (no meshes): body offsets are Franka's modified DH
  parameters (identical to mujoco_menagerie's body offsets), inertials are franka_description's, geometry is
  capsules and boxes sized from the collision meshes' bounding boxes. Opens in `mujoco-simulate` on its own and
  is included by the scenes in this folder. No keyframe here: a keyframe must cover every qpos, which breaks as
  soon as a scene adds free bodies; the start pose is set in code (andp::sim::kStartPose).

  Units: metres, radians, kg, N, Nm. Every joint is a hinge about its body's local z.

  Actuation: one position servo per joint, force = kp (ctrl - q) - kv qdot (general, affine bias), with the
  menagerie gains kp = 4500 4500 3500 3500 2000 2000 2000, kv = kp / 10, clamped to the Panda torque limits
  (forcerange 87 / 12 Nm). The task-space controller sends ctrl = q_ref + ((kv + damping) / kp) qdot_ref, i.e.
  a velocity feed-forward that removes the kv/kp = 0.1 s servo lag (16 mm at 0.16 m/s). The integrator is
  `implicit` because it integrates the servo's -kv qdot term implicitly: explicit Euler on the same servos
  gave 11-25 mm tracking error at dt 1-2 ms, implicit gives sub-millimetre tracking (measured when
  this model was written; tests/sim/controller_test.cpp checks the tracking that results). ctrlrange is the joint range widened by 0.3 rad to leave room for the
  feed-forward term. Gravity and Coriolis are compensated in code (qfrc_applied = qfrc_bias).

  Panda joint velocity limits (rad/s), not enforced by MuJoCo, enforced by the controller; recorded in the
  custom numeric `panda_velocity_limits`: 2.175 2.175 2.175 2.175 2.61 2.61 2.61.
  Cartesian limits (controller): 1.7 m/s, 2.5 rad/s.

  Collision: arm geoms have contype 2 / conaffinity 1, so the arm never collides with itself (capsules overlap
  at the joints) but does collide with world geoms of contype 1 (floor, objects).
-->
<mujoco model="panda">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="implicit"/>

  <custom>
    <numeric name="panda_velocity_limits" data="2.175 2.175 2.175 2.175 2.61 2.61 2.61"/>
    <numeric name="panda_cartesian_limits" data="1.7 2.5"/>
  </custom>

  <default>
    <default class="panda">
      <joint armature="0.1" damping="1"/>
      <geom type="capsule" contype="2" conaffinity="1" rgba="0.95 0.95 0.95 1" group="0"/>
      <general dyntype="none" biastype="affine"/>
      <default class="panda_dark">
        <geom rgba="0.25 0.25 0.25 1"/>
      </default>
      <default class="finger">
        <geom type="box" rgba="0.25 0.25 0.25 1" friction="1 0.005 0.0001"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="link0" childclass="panda">
      <inertial pos="-0.041018 -0.00014 0.049974" mass="0.629769"
                fullinertia="0.00315 0.00388 0.004285 8.2904e-7 0.00015 8.2299e-6"/>
      <geom name="link0_c" fromto="-0.06 0 0.03 -0.06 0 0.14" size="0.1" class="panda_dark"/>
      <body name="link1" pos="0 0 0.333">
        <inertial pos="0.003875 0.002081 -0.04762" mass="4.970684"
                  fullinertia="0.70337 0.70661 0.009117 -0.000139 0.006772 0.019169"/>
        <joint name="joint1" range="-2.8973 2.8973"/>
        <geom name="link1_c" fromto="0 0 -0.19 0 0 -0.06" size="0.06"/>
        <body name="link2" quat="0.70710678118654757 -0.70710678118654757 0 0">
          <inertial pos="-0.003141 -0.02872 0.003495" mass="0.646926"
                    fullinertia="0.007962 0.02811 0.025995 -0.003925 0.010254 0.000704"/>
          <joint name="joint2" range="-1.7628 1.7628"/>
          <geom name="link2_c" fromto="0 0 -0.06 0 0 0.06" size="0.06"/>
          <geom name="link2_arm" fromto="0 -0.06 0 0 -0.2 0" size="0.06"/>
          <body name="link3" pos="0 -0.316 0" quat="0.70710678118654757 0.70710678118654757 0 0">
            <inertial pos="0.027518 0.039252 -0.066502" mass="3.228604"
                      fullinertia="0.037242 0.036155 0.01083 -0.004761 -0.011396 -0.012805"/>
            <joint name="joint3" range="-2.8973 2.8973"/>
            <geom name="link3_c" fromto="0 0 -0.1 0 0 -0.03" size="0.06"/>
            <geom name="link3_elbow" fromto="0.0825 0 -0.06 0.0825 0 0.02" size="0.055"/>
            <body name="link4" pos="0.0825 0 0" quat="0.70710678118654757 0.70710678118654757 0 0">
              <inertial pos="-0.05317 0.104419 0.027454" mass="3.587895"
                        fullinertia="0.025853 0.019552 0.028323 0.007796 -0.001332 0.008641"/>
              <joint name="joint4" range="-3.0718 -0.0698"/>
              <geom name="link4_c" fromto="-0.0825 0.06 0 -0.0825 0.13 0" size="0.055"/>
              <body name="link5" pos="-0.0825 0.384 0" quat="0.70710678118654757 -0.70710678118654757 0 0">
                <inertial pos="-0.011953 0.041065 -0.038437" mass="1.225946"
                          fullinertia="0.035549 0.029474 0.008627 -0.002117 -0.004037 0.000229"/>
                <joint name="joint5" range="-2.8973 2.8973"/>
                <geom name="link5_c" fromto="0 0 -0.22 0 0 -0.05" size="0.05"/>
                <geom name="link5_wrist" fromto="0 0.08 -0.13 0 0.08 -0.05" size="0.035"/>
                <body name="link6" quat="0.70710678118654757 0.70710678118654757 0 0">
                  <inertial pos="0.060149 -0.014117 -0.010517" mass="1.666555"
                            fullinertia="0.001964 0.004354 0.005433 0.000109 -0.001158 0.000341"/>
                  <joint name="joint6" range="-0.0175 3.7525"/>
                  <geom name="link6_c" fromto="0 0 -0.03 0 0 0.01" size="0.05"/>
                  <geom name="link6_arm" fromto="0.02 0 0 0.088 0 0" size="0.045"/>
                  <body name="link7" pos="0.088 0 0" quat="0.70710678118654757 0.70710678118654757 0 0">
                    <inertial pos="0.010517 -0.004252 0.061597" mass="0.735522"
                              fullinertia="0.012516 0.010027 0.004815 -0.000428 -0.001196 -0.000741"/>
                    <joint name="joint7" range="-2.8973 2.8973"/>
                    <geom name="link7_c" fromto="0 0 -0.01 0 0 0.07" size="0.045" class="panda_dark"/>
                    <body name="hand" pos="0 0 0.107" quat="0.92387953251128674 0 0 -0.38268343236508978">
                      <inertial pos="-0.01 0 0.03" mass="0.73" diaginertia="0.001 0.0025 0.0017"/>
                      <geom name="hand_c" type="box" pos="0 0 0.03" size="0.025 0.1 0.025"/>
                      <geom name="hand_flange" type="capsule" fromto="0 0 0 0 0 0.01" size="0.04"/>
                      <site name="tcp" pos="0 0 0.1034" size="0.01" rgba="1 0 0 1"/>
                      <!-- Looks along the hand's +x axis (world +x in the start pose, where the hand points
                           down), image up = hand -z (world up). MuJoCo cameras look along local -z. -->
                      <camera name="hand_cam" pos="0.045 0 0.03" xyaxes="0 1 0 0 0 -1" fovy="55"/>
                      <!-- Fingers fixed fully open (0.04 m each): no task here grasps. -->
                      <body name="left_finger" pos="0 0.04 0.0584">
                        <inertial pos="0 0 0" mass="0.015" diaginertia="2.375e-6 2.375e-6 7.5e-7"/>
                        <geom name="left_finger_c" class="finger" pos="0 0.009 0.027" size="0.0105 0.009 0.0225"/>
                      </body>
                      <body name="right_finger" pos="0 -0.04 0.0584" quat="0 0 0 1">
                        <inertial pos="0 0 0" mass="0.015" diaginertia="2.375e-6 2.375e-6 7.5e-7"/>
                        <geom name="right_finger_c" class="finger" pos="0 0.009 0.027" size="0.0105 0.009 0.0225"/>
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

  <actuator>
    <general class="panda" name="actuator1" joint="joint1" gainprm="4500" biasprm="0 -4500 -450"
             ctrlrange="-3.1973 3.1973" forcerange="-87 87"/>
    <general class="panda" name="actuator2" joint="joint2" gainprm="4500" biasprm="0 -4500 -450"
             ctrlrange="-2.0628 2.0628" forcerange="-87 87"/>
    <general class="panda" name="actuator3" joint="joint3" gainprm="3500" biasprm="0 -3500 -350"
             ctrlrange="-3.1973 3.1973" forcerange="-87 87"/>
    <general class="panda" name="actuator4" joint="joint4" gainprm="3500" biasprm="0 -3500 -350"
             ctrlrange="-3.3718 0.2302" forcerange="-87 87"/>
    <general class="panda" name="actuator5" joint="joint5" gainprm="2000" biasprm="0 -2000 -200"
             ctrlrange="-3.1973 3.1973" forcerange="-12 12"/>
    <general class="panda" name="actuator6" joint="joint6" gainprm="2000" biasprm="0 -2000 -200"
             ctrlrange="-0.3175 4.0525" forcerange="-12 12"/>
    <general class="panda" name="actuator7" joint="joint7" gainprm="2000" biasprm="0 -2000 -200"
             ctrlrange="-3.1973 3.1973" forcerange="-12 12"/>
  </actuator>
</mujoco>
