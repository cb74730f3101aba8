<!-- Blue 0.5 L PET bottle: a free body, 7.0 cm diameter x 23.5 cm tall, 0.52 kg full.
     Body frame at the centre of the bottom face, z up. -->
<mujoco model="bottle">
  <worldbody>
    <body name="bottle">
      <freejoint name="bottle"/>
      <inertial pos="0 0 0.1" mass="0.52" diaginertia="0.00255 0.00255 0.000319"/>
      <geom name="bottle_body" type="cylinder" size="0.035 0.095" pos="0 0 0.095"
            rgba="0.05 0.2 0.9 1" friction="0.9 0.02 0.002" condim="4" mass="0"/>
      <geom name="bottle_neck" type="cylinder" size="0.016 0.0225" pos="0 0 0.2125"
            rgba="0.05 0.2 0.9 1" friction="0.9 0.02 0.002" condim="4" mass="0"/>
      <site name="bottle_centre" pos="0 0 0.1175" size="0.005"/>
    </body>
  </worldbody>
</mujoco>
