<!-- Box payload: a free body. Half sizes, height, mass and friction come from the scenario. -->
<mujoco model="box payload">
  <compiler angle="radian"/>
  <worldbody>
    <body name="payload">
      <freejoint name="root"/>
      <geom name="collision" type="box" size="0.15 0.1 0.04" mass="0.3" friction="0.3"
            rgba="0.85 0.55 0.2 1"/>
      <site name="centre" size="0.005" group="4"/>
    </body>
  </worldbody>
</mujoco>
