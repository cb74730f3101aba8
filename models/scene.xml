<!--
  Base scene: floor, lights and the robot. MuJoCo resolves the <include>; pinocchio reads
  robot.xml alone. The "home" keyframe comes from robot.xml and is valid while the scene has no
  other degrees of freedom; worlds with props (free joints) should set the home pose with
  sag_app.robot.model.RobotModel.set_home(data), which writes by name.
-->
<mujoco model="sag_scene">
  <!-- elliptic cone + impratio 10: friction grasps hold without the slow creep of soft contacts
       (a 0.52 kg bottle held by 2 x 40 N slipped ~7 mm/s with impratio 1, < 0.5 mm/s with 10) -->
  <option timestep="0.001" integrator="implicitfast" cone="elliptic" impratio="10"/>
  <visual>
    <global offwidth="1280" offheight="960"/>
    <quality shadowsize="0"/>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.6 0.6 0.6" specular="0.1 0.1 0.1"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.55 0.55 0.55" rgb2="0.45 0.45 0.45"
             width="512" height="512"/>
    <material name="grid" texture="grid" texrepeat="1 1" texuniform="true" reflectance="0"/>
  </asset>
  <worldbody>
    <light name="sun" pos="0 0 5" dir="0 0 -1" directional="true" castshadow="false"
           diffuse="0.6 0.6 0.6"/>
    <light name="fill" pos="3 -3 3" dir="-1 1 -1" castshadow="false" diffuse="0.3 0.3 0.3"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="grid" friction="1.0 0.005 0.0001"
          condim="3"/>
  </worldbody>
  <include file="robot.xml"/>
</mujoco>
