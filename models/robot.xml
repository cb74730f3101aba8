<!--
  sag robot: HyQReal-class hydraulic quadruped + Kinova Gen3-class 7-DoF arm (vision bracelet)
  + two-finger parallel gripper (2F-85-like, 85 mm stroke) + D435i-like eye-in-hand camera.

  Written for this project from the numbers in shared/robot_facts.md (sections 1-4):
    legs    : HR2-XML kinematics, masses, inertias, ranges; torque limits 150/208/249 N m
    arm     : kortex gen3_macro.xacro joint frames, link masses/inertias (vision bracelet),
              ROS1 URDF limits J2 +-2.24, J4 +-2.57, J6 +-2.09 rad; torque 39 (J1-J4) / 9 (J5-J7) N m
    gripper : two slide fingers, 0..0.0425 m each (0 = closed, 0.0425 = open), 0.9 kg total
    camera  : fovy 42.5 deg, 640x480, 72 g body
  Design choices not in the sources: arm base on the trunk top at (0.35, 0, 0.21) in the trunk
  frame; gripper/camera geometry; trunk mass 87.22 kg (HR2 83.07 kg + 4.15 kg for the arm mount,
  cabling and arm electronics) so that the total mass is 140.0 kg as in the paper.

  Self-contained on purpose: pinocchio.buildModelFromMJCF reads this file alone (no <include>,
  no <frame>, an explicit <inertial> on every body). Names are the contract of
  sag_app/robot/names.py.

  Joint damping/armature: legs 0.6 N m s/rad / 0.01 kg m2 (HR2-XML); arm 0.1 / 0.05 (J1-J4) and
  0.05 / 0.02 (J5-J7); frictionloss 0 everywhere (HR2-XML has 0.2) because pinocchio does not
  model dry friction and the controller's model must match the simulated one.

  Collision filtering: robot geoms have contype=2 conaffinity=1, world geoms keep the default
  contype=conaffinity=1, so robot links never collide with each other but do collide with the
  floor and props (pads included). Visual-only geoms have contype=conaffinity=0. All robot geoms
  are in group 1.

  Keyframe "home" at the end of the file; worlds with extra degrees of freedom should use
  sag_app.robot.model.RobotModel.set_home(data) / home_qpos(), which write by name.
-->
<mujoco model="sag_robot">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="robot">
      <geom contype="2" conaffinity="1" group="1" rgba="0.3 0.3 0.3 1"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="1"/>
      </default>
      <default class="leg">
        <joint type="hinge" axis="0 0 1" damping="0.6" armature="0.01" frictionloss="0"/>
        <geom group="1" rgba="0.85 0.55 0.1 1"/>
      </default>
      <default class="foot">
        <geom type="sphere" size="0.032" friction="1.0 0.005 0.0001" condim="3" group="1"
              rgba="0.1 0.1 0.1 1"/>
      </default>
      <default class="arm_large">
        <joint type="hinge" axis="0 0 1" damping="0.1" armature="0.05" frictionloss="0"/>
      </default>
      <default class="arm_small">
        <joint type="hinge" axis="0 0 1" damping="0.05" armature="0.02" frictionloss="0"/>
      </default>
      <default class="arm_link">
        <geom rgba="0.75 0.75 0.78 1"/>
      </default>
      <default class="finger">
        <joint type="slide" range="0 0.0425" damping="2" armature="0.01" frictionloss="0"/>
        <geom group="1" rgba="0.15 0.15 0.15 1"/>
      </default>
      <default class="pad">
        <geom type="box" size="0.011 0.004 0.019" friction="1.2 0.01 0.0001" condim="4"
              solref="0.005 1" group="1" rgba="0.9 0.2 0.2 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="trunk" pos="0 0 0.5" childclass="robot">
      <freejoint name="root"/>
      <!-- HR2-XML inertia (principal axes quat), mass 87.22 kg, diag scaled by 87.22/83.07 -->
      <inertial pos="0.0015 0.0019 -0.0014" quat="-0.0153338 0.706671 -0.0152992 0.70721"
                mass="87.22" diaginertia="9.9326 9.8276 2.5409"/>
      <geom name="trunk" type="box" size="0.58 0.12 0.21" rgba="0.3 0.3 0.3 1" group="1"/>

      <!-- ============ legs: hip (HAA) -> thigh (HFE) -> shank (KFE) -> foot ============
           hip frame: left legs quat (0 .707107 0 -.707107) -> HAA axis = trunk -x,
                      right legs quat (.707107 0 .707107 0) -> HAA axis = trunk +x;
           thigh frame (90 deg about hip x, sign per side): x = trunk -z (along the thigh),
           y = trunk -x, z = trunk +y (HFE and KFE axes = trunk +y for every leg). -->
      <body name="FL_hip" pos="0.4042 0.1005 0" quat="0 0.707107 0 -0.707107">
        <inertial pos="-0.0291805 -0.0025707 0.0009034" quat="0.633323 0.721694 0.0652678 0.271663"
                  mass="5.07" diaginertia="0.00531613 0.00492843 0.0047808"/>
        <joint name="FL_HAA" class="leg" range="-0.733038 0.401426"/>
        <geom class="visual" type="capsule" size="0.06 0.04" pos="0 -0.1 0" quat="0.707107 0.707107 0 0" rgba="0.3 0.3 0.3 1"/>
        <body name="FL_thigh" pos="0 -0.1636 0" quat="0.707107 0.707107 0 0">
          <inertial pos="0.0659 0.0099 -0.0426" quat="0.332192 0.679861 0.348926 0.55289"
                    mass="4.627" diaginertia="0.0841688 0.0797647 0.0139666"/>
          <joint name="FL_HFE" class="leg" range="0.261799 2.181662"/>
          <geom class="leg" type="capsule" size="0.045" fromto="0.03 0 0 0.33 0 0"/>
          <body name="FL_shank" pos="0.363 0 0">
            <inertial pos="0.273618 -0.00998183 2.57963e-05" quat="0.00662124 0.707 -0.00655672 0.707152"
                      mass="1.2089" diaginertia="0.0483041 0.047405 0.00115536"/>
            <joint name="FL_KFE" class="leg" range="-2.770012 -0.669857"/>
            <geom class="leg" type="capsule" size="0.02" fromto="0.03 0 0 0.32 0 0" rgba="0.3 0.3 0.3 1"/>
            <geom name="FL_foot" class="foot" pos="0.38 0 0"/>
            <site name="FL_foot" pos="0.38 0 0" size="0.01"/>
          </body>
        </body>
      </body>
      <body name="FR_hip" pos="0.4042 -0.1005 0" quat="0.707107 0 0.707107 0">
        <inertial pos="-0.0291805 -0.0025707 0.0009034" quat="0.633323 0.721694 0.0652678 0.271663"
                  mass="5.07" diaginertia="0.00531613 0.00492843 0.0047808"/>
        <joint name="FR_HAA" class="leg" range="-0.733038 0.401426"/>
        <geom class="visual" type="capsule" size="0.06 0.04" pos="0 -0.1 0" quat="0.707107 0.707107 0 0" rgba="0.3 0.3 0.3 1"/>
        <body name="FR_thigh" pos="0 -0.1636 0" quat="0.707107 -0.707107 0 0">
          <inertial pos="0.0659 0.0099 0.0426" quat="0.679861 0.332192 0.55289 0.348926"
                    mass="4.627" diaginertia="0.0841688 0.0797647 0.0139666"/>
          <joint name="FR_HFE" class="leg" range="0.261799 2.181662"/>
          <geom class="leg" type="capsule" size="0.045" fromto="0.03 0 0 0.33 0 0"/>
          <body name="FR_shank" pos="0.363 0 0">
            <inertial pos="0.273618 -0.00998183 2.57963e-05" quat="0.00662124 0.707 -0.00655672 0.707152"
                      mass="1.2089" diaginertia="0.0483041 0.047405 0.00115536"/>
            <joint name="FR_KFE" class="leg" range="-2.770012 -0.669857"/>
            <geom class="leg" type="capsule" size="0.02" fromto="0.03 0 0 0.32 0 0" rgba="0.3 0.3 0.3 1"/>
            <geom name="FR_foot" class="foot" pos="0.38 0 0"/>
            <site name="FR_foot" pos="0.38 0 0" size="0.01"/>
          </body>
        </body>
      </body>
      <body name="RL_hip" pos="-0.4042 0.1005 0" quat="0 0.707107 0 -0.707107">
        <inertial pos="-0.0291805 -0.0025707 0.0009034" quat="0.633323 0.721694 0.0652678 0.271663"
                  mass="5.07" diaginertia="0.00531613 0.00492843 0.0047808"/>
        <joint name="RL_HAA" class="leg" range="-0.733038 0.401426"/>
        <geom class="visual" type="capsule" size="0.06 0.04" pos="0 -0.1 0" quat="0.707107 0.707107 0 0" rgba="0.3 0.3 0.3 1"/>
        <body name="RL_thigh" pos="0 -0.1636 0" quat="0.707107 0.707107 0 0">
          <inertial pos="0.0659 0.0099 -0.0426" quat="0.332192 0.679861 0.348926 0.55289"
                    mass="4.627" diaginertia="0.0841688 0.0797647 0.0139666"/>
          <joint name="RL_HFE" class="leg" range="0.261799 2.181662"/>
          <geom class="leg" type="capsule" size="0.045" fromto="0.03 0 0 0.33 0 0"/>
          <body name="RL_shank" pos="0.363 0 0">
            <inertial pos="0.273618 -0.00998183 2.57963e-05" quat="0.00662124 0.707 -0.00655672 0.707152"
                      mass="1.2089" diaginertia="0.0483041 0.047405 0.00115536"/>
            <joint name="RL_KFE" class="leg" range="-2.770012 -0.669857"/>
            <geom class="leg" type="capsule" size="0.02" fromto="0.03 0 0 0.32 0 0" rgba="0.3 0.3 0.3 1"/>
            <geom name="RL_foot" class="foot" pos="0.38 0 0"/>
            <site name="RL_foot" pos="0.38 0 0" size="0.01"/>
          </body>
        </body>
      </body>
      <body name="RR_hip" pos="-0.4042 -0.1005 0" quat="0.707107 0 0.707107 0">
        <inertial pos="-0.0291805 -0.0025707 0.0009034" quat="0.633323 0.721694 0.0652678 0.271663"
                  mass="5.07" diaginertia="0.00531613 0.00492843 0.0047808"/>
        <joint name="RR_HAA" class="leg" range="-0.733038 0.401426"/>
        <geom class="visual" type="capsule" size="0.06 0.04" pos="0 -0.1 0" quat="0.707107 0.707107 0 0" rgba="0.3 0.3 0.3 1"/>
        <body name="RR_thigh" pos="0 -0.1636 0" quat="0.707107 -0.707107 0 0">
          <inertial pos="0.0659 0.0099 0.0426" quat="0.679861 0.332192 0.55289 0.348926"
                    mass="4.627" diaginertia="0.0841688 0.0797647 0.0139666"/>
          <joint name="RR_HFE" class="leg" range="0.261799 2.181662"/>
          <geom class="leg" type="capsule" size="0.045" fromto="0.03 0 0 0.33 0 0"/>
          <body name="RR_shank" pos="0.363 0 0">
            <inertial pos="0.273618 -0.00998183 2.57963e-05" quat="0.00662124 0.707 -0.00655672 0.707152"
                      mass="1.2089" diaginertia="0.0483041 0.047405 0.00115536"/>
            <joint name="RR_KFE" class="leg" range="-2.770012 -0.669857"/>
            <geom class="leg" type="capsule" size="0.02" fromto="0.03 0 0 0.32 0 0" rgba="0.3 0.3 0.3 1"/>
            <geom name="RR_foot" class="foot" pos="0.38 0 0"/>
            <site name="RR_foot" pos="0.38 0 0" size="0.01"/>
          </body>
        </body>
      </body>

      <!-- ============ arm: Kinova Gen3 7-DoF, base on the front top of the trunk ============
           Link frames = URDF joint origins (every joint about its local z). -->
      <body name="arm_base" pos="0.35 0 0.21">
        <inertial pos="-0.000648 -0.000166 0.084487" mass="1.697"
                  fullinertia="0.004622 0.004495 0.002079 9e-06 6e-05 9e-06"/>
        <geom class="arm_link" type="cylinder" size="0.045" fromto="0 0 0 0 0 0.15"/>
        <body name="arm_shoulder" pos="0 0 0.15643" quat="0 1 0 0">
          <inertial pos="-2.3e-05 -0.010364 -0.07336" mass="1.3773"
                    fullinertia="0.00457 0.004831 0.001409 1e-06 2e-06 0.000448"/>
          <joint name="arm_j1" class="arm_large" limited="false"/>
          <geom class="arm_link" type="capsule" size="0.045" fromto="0 0 -0.02 0 0.005 -0.128"/>
          <body name="arm_half_arm_1" pos="0 0.005375 -0.12838" quat="0.707107 0.707107 0 0">
            <inertial pos="-4.4e-05 -0.09958 -0.013278" mass="1.1636"
                      fullinertia="0.011088 0.001072 0.011255 5e-06 0 -0.000691"/>
            <joint name="arm_j2" class="arm_large" range="-2.24 2.24"/>
            <site name="shoulder" size="0.01"/>
            <geom class="arm_link" type="capsule" size="0.045" fromto="0 0 0 0 -0.2 -0.006"/>
            <body name="arm_half_arm_2" pos="0 -0.21038 -0.006375" quat="0.707107 -0.707107 0 0">
              <inertial pos="-4.4e-05 -0.006641 -0.117892" mass="1.1636"
                        fullinertia="0.010932 0.011127 0.001043 0 -7e-06 0.000606"/>
              <joint name="arm_j3" class="arm_large" limited="false"/>
              <geom class="arm_link" type="capsule" size="0.045" fromto="0 0 0 0 0.006 -0.2"/>
              <body name="arm_forearm" pos="0 0.006375 -0.21038" quat="0.707107 0.707107 0 0">
                <inertial pos="-1.8e-05 -0.075478 -0.015006" mass="0.9302"
                          fullinertia="0.008147 0.000631 0.008316 -1e-06 0 -0.0005"/>
                <joint name="arm_j4" class="arm_large" range="-2.57 2.57"/>
                <geom class="arm_link" type="capsule" size="0.04" fromto="0 0 0 0 -0.2 -0.006"/>
                <body name="arm_wrist_1" pos="0 -0.20843 -0.006375" quat="0.707107 -0.707107 0 0">
                  <inertial pos="1e-06 -0.009432 -0.063883" mass="0.6781"
                            fullinertia="0.001596 0.001607 0.000399 0 0 0.000256"/>
                  <joint name="arm_j5" class="arm_small" limited="false"/>
                  <geom class="arm_link" type="capsule" size="0.035" fromto="0 0 0 0 0 -0.1"/>
                  <body name="arm_wrist_2" pos="0 0.00017505 -0.10593" quat="0.707107 0.707107 0 0">
                    <inertial pos="1e-06 -0.045483 -0.00965" mass="0.6781"
                              fullinertia="0.001641 0.00041 0.001641 0 0 -0.000278"/>
                    <joint name="arm_j6" class="arm_small" range="-2.09 2.09"/>
                    <site name="wr" size="0.01"/>
                    <geom class="arm_link" type="capsule" size="0.035" fromto="0 0 0 0 -0.1 0"/>
                    <body name="arm_bracelet" pos="0 -0.10593 -0.00017505" quat="0.707107 -0.707107 0 0">
                      <inertial pos="0.000281 0.011402 -0.029798" mass="0.5"
                                fullinertia="0.000587 0.000369 0.000609 3e-06 3e-06 -0.000118"/>
                      <joint name="arm_j7" class="arm_small" limited="false"/>
                      <geom class="arm_link" type="cylinder" size="0.04" fromto="0 0 0 0 0 -0.06"/>

                      <!-- ====== gripper: tool flange frame (z = approach direction) ====== -->
                      <body name="gripper" pos="0 0 -0.061525" quat="0 1 0 0">
                        <inertial pos="0 0 0.045" mass="0.8" diaginertia="0.0011 0.0008 0.0007"/>
                        <geom type="box" size="0.03 0.045 0.04" pos="0 0 0.04" rgba="0.2 0.2 0.2 1" group="1"/>
                        <site name="ee" pos="0 0 0.12" size="0.008" rgba="0 1 0 1"/>
                        <!-- fingers slide along +-y; q = distance of the pad face from the centre -->
                        <body name="gripper_finger_left" pos="0 0 0.08">
                          <inertial pos="0 0.01 0.035" mass="0.05" diaginertia="2.2e-05 2.2e-05 2e-06"/>
                          <joint name="finger_left" class="finger" axis="0 1 0"/>
                          <geom class="finger" type="box" size="0.011 0.005 0.035" pos="0 0.013 0.035"/>
                          <geom name="pad_left" class="pad" pos="0 0.004 0.04"/>
                        </body>
                        <body name="gripper_finger_right" pos="0 0 0.08">
                          <inertial pos="0 -0.01 0.035" mass="0.05" diaginertia="2.2e-05 2.2e-05 2e-06"/>
                          <joint name="finger_right" class="finger" axis="0 -1 0"/>
                          <geom class="finger" type="box" size="0.011 0.005 0.035" pos="0 -0.013 0.035"/>
                          <geom name="pad_right" class="pad" pos="0 -0.004 0.04"/>
                        </body>
                        <!-- ====== D435i-like camera, 5.75 cm off the gripper axis along flange +x.
                             Camera axes in the flange frame: x = flange y, y = flange x,
                             z = -flange z. MuJoCo camera convention: it looks along its local -z
                             (= the approach direction), +y is image up (= flange +x, the camera
                             side), +x is image right. The site "camera" has exactly the camera
                             pose (pinocchio makes frames from sites, not cameras). Camera and site
                             sit in this body, not in camera_d435i: pinocchio 4.1 misplaces sites of
                             a fixed body nested in another fixed body. -->
                        <camera name="eye_in_hand" pos="0.0575 0 0.0435" quat="0 0.707107 0.707107 0"
                                fovy="42.5" resolution="640 480"/>
                        <site name="camera" pos="0.0575 0 0.0435" quat="0 0.707107 0.707107 0" size="0.005"/>
                        <body name="camera_d435i" pos="0.0575 0 0.03" quat="0 0.707107 0.707107 0">
                          <inertial pos="0 0 0" mass="0.072" diaginertia="7.5e-06 5.0e-05 5.0e-05"/>
                          <geom type="box" size="0.045 0.0125 0.0125" rgba="0.1 0.1 0.12 1" group="1"/>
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
    </body>
  </worldbody>

  <!-- A parallel gripper's fingers move together (one motor and a linkage in the real 2F-85):
       without this coupling two force-limited finger servos squeezing an object leave it free
       to drift sideways between them. Pinocchio ignores equalities; the controllers do not
       need it (the fingers are position servos in MuJoCo). -->
  <equality>
    <joint name="fingers_coupled" joint1="finger_left" joint2="finger_right" polycoef="0 1 0 0 0"
           solref="0.005 1"/>
  </equality>

  <actuator>
    <motor name="FL_HAA" joint="FL_HAA" ctrlrange="-150 150"/>
    <motor name="FL_HFE" joint="FL_HFE" ctrlrange="-208 208"/>
    <motor name="FL_KFE" joint="FL_KFE" ctrlrange="-249 249"/>
    <motor name="FR_HAA" joint="FR_HAA" ctrlrange="-150 150"/>
    <motor name="FR_HFE" joint="FR_HFE" ctrlrange="-208 208"/>
    <motor name="FR_KFE" joint="FR_KFE" ctrlrange="-249 249"/>
    <motor name="RL_HAA" joint="RL_HAA" ctrlrange="-150 150"/>
    <motor name="RL_HFE" joint="RL_HFE" ctrlrange="-208 208"/>
    <motor name="RL_KFE" joint="RL_KFE" ctrlrange="-249 249"/>
    <motor name="RR_HAA" joint="RR_HAA" ctrlrange="-150 150"/>
    <motor name="RR_HFE" joint="RR_HFE" ctrlrange="-208 208"/>
    <motor name="RR_KFE" joint="RR_KFE" ctrlrange="-249 249"/>
    <motor name="arm_j1" joint="arm_j1" ctrlrange="-39 39"/>
    <motor name="arm_j2" joint="arm_j2" ctrlrange="-39 39"/>
    <motor name="arm_j3" joint="arm_j3" ctrlrange="-39 39"/>
    <motor name="arm_j4" joint="arm_j4" ctrlrange="-39 39"/>
    <motor name="arm_j5" joint="arm_j5" ctrlrange="-9 9"/>
    <motor name="arm_j6" joint="arm_j6" ctrlrange="-9 9"/>
    <motor name="arm_j7" joint="arm_j7" ctrlrange="-9 9"/>
    <!-- gripper: ctrl = finger slide target [m] (0 closed, 0.0425 open), force limited to 40 N -->
    <position name="finger_left" joint="finger_left" kp="2000" kv="20" ctrlrange="0 0.0425"
              forcerange="-40 40"/>
    <position name="finger_right" joint="finger_right" kp="2000" kv="20" ctrlrange="0 0.0425"
              forcerange="-40 40"/>
  </actuator>
  <!-- home: feet 6 mm above the floor (standing height 0.494 m from FK + margin), legs
       (0, 0.9, -1.8); arm up and folded back over the front of the trunk (J2 -0.7, elbow J4 -2.15,
       J6 -0.82; J3 = pi, J1 = J5 = J7 = 0) so that the camera, 1.26 m above the floor and 0.59 m
       ahead of the base origin, looks forward and 40 deg down with the image upright: a bottle on
       a stool 1.0 to 2.5 m ahead of the base is in view. Gripper open. -->
  <keyframe>
    <key name="home"
         qpos="0 0 0.5 1 0 0 0
               0 0.9 -1.8  0 0.9 -1.8  0 0.9 -1.8  0 0.9 -1.8
               0 -0.7 3.141593 -2.15 0 -0.82 0
               0.0425 0.0425"
         ctrl="0 0 0 0 0 0 0 0 0 0 0 0  0 0 0 0 0 0 0  0.0425 0.0425"/>
    <!-- standing: home settled on the floor at rest, where every run starts (feet 2.8 mm into
         the floor under the robot's weight, trunk 2.7 mm below home). Printed by
         `python -m sag_app.robot.standing` (the `stand` scenario from home for 2 s, the trunk
         moved back over the origin); tests/test_standing.py checks it. -->
    <key name="standing"
         qpos="0 0 0.497351 1 0.000041 0.000188 -0.000003
               0.002578 0.901469 -1.780462  0.002444 0.901386 -1.780612  0.002489 0.900987 -1.77956  0.002328 0.900898 -1.779695
               -0.000006 -0.699994 3.141611 -2.150003 0.000006 -0.819996 0.000004
               0.0425 0.0425"
         ctrl="0 0 0 0 0 0 0 0 0 0 0 0  0 0 0 0 0 0 0  0.0425 0.0425"/>
  </keyframe>
</mujoco>
