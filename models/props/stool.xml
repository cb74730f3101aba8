<!-- A static stool: round seat of radius 0.17 m on one post. The body frame is on the floor;
     the seat top is at z = height (set by the world builder, default 0.55 m). -->
<mujoco model="stool">
  <worldbody>
    <body name="stool">
      <inertial pos="0 0 0.3" mass="4" diaginertia="0.1 0.1 0.05"/>
      <geom name="stool_seat" type="cylinder" size="0.17 0.015" pos="0 0 0.535"
            rgba="0.55 0.35 0.2 1" friction="0.8 0.02 0.002"/>
      <geom name="stool_post" type="cylinder" size="0.025 0.26" pos="0 0 0.26"
            rgba="0.3 0.3 0.3 1"/>
      <geom name="stool_foot" type="cylinder" size="0.2 0.01" pos="0 0 0.01"
            rgba="0.3 0.3 0.3 1"/>
    </body>
  </worldbody>
</mujoco>
