<!-- The goal: a visual marker only (contype and conaffinity 0: nothing touches it). -->
<mujoco model="goal">
  <compiler angle="radian"/>
  <worldbody>
    <body name="goal">
      <geom name="marker" type="cylinder" size="0.05 0.0005" contype="0" conaffinity="0"
            group="1" rgba="0.1 0.75 0.2 0.5"/>
    </body>
  </worldbody>
</mujoco>
