<!-- A static cylindrical obstacle (no joint): radius and height come from the scenario. -->
<mujoco model="obstacle">
  <compiler angle="radian"/>
  <worldbody>
    <body name="obstacle">
      <geom name="collision" type="cylinder" size="0.08 0.075" rgba="0.55 0.15 0.15 1"/>
    </body>
  </worldbody>
</mujoco>
