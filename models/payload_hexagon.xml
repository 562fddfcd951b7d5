<!--
  Hexagonal-prism payload: a free body whose collision geom is an exact convex mesh.
  The mesh is the unit prism (circumradius 1, height 2); the scene scales it to the
  scenario's circumradius and height, and sets mass and friction.
-->
<mujoco model="hexagon payload">
  <compiler angle="radian"/>
  <asset>
    <mesh name="hexagon"
          vertex=" 1 0 -1   0.5 0.8660254 -1   -0.5 0.8660254 -1   -1 0 -1
                  -0.5 -0.8660254 -1   0.5 -0.8660254 -1
                   1 0 1   0.5 0.8660254 1   -0.5 0.8660254 1   -1 0 1
                  -0.5 -0.8660254 1   0.5 -0.8660254 1"/>
  </asset>
  <worldbody>
    <body name="payload">
      <freejoint name="root"/>
      <geom name="collision" type="mesh" mesh="hexagon" mass="0.3" friction="0.3"
            rgba="0.85 0.55 0.2 1"/>
      <site name="centre" size="0.005" group="4"/>
    </body>
  </worldbody>
</mujoco>
