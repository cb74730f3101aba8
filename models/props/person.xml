<!-- A person stand-in: a static torso capsule and head, and a mocap "hand" that can hold the
     bottle through a weld equality switched on and off by the scenario (people may hold by weld;
     the robot always grasps by friction). Body frame on the floor, x towards where the person
     faces. The hand is a separate mocap body so the world builder can place it freely. -->
<mujoco model="person">
  <worldbody>
    <body name="person">
      <inertial pos="0 0 1" mass="70" diaginertia="10 10 1"/>
      <geom name="person_torso" type="capsule" fromto="0 0 0.15 0 0 1.45" size="0.17"
            rgba="0.8 0.6 0.5 1"/>
      <geom name="person_head" type="sphere" pos="0 0 1.68" size="0.11" rgba="0.8 0.6 0.5 1"/>
    </body>
    <body name="hand" mocap="true">
      <geom name="hand_palm" type="box" size="0.04 0.05 0.015" rgba="0.8 0.6 0.5 1"
            contype="0" conaffinity="0"/>
    </body>
  </worldbody>
</mujoco>
