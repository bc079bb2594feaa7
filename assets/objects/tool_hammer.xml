<!--
  Hammer (small, 0.112 m x 0.06 m x 0.024 m; 0.30 kg): a square handle, painted red so
  that it stands out on the wooden table, and a steel head. Frame: origin at the grasp
  point (handle centre), +x along the handle towards the head, z up; the tool rests on
  the table with its bottom face at z = -0.012 m.
  The composer adds the free joint to the attachment frame.
  Graspable by a parallel gripper across the handle (0.024 m wide, along y). Only the
  handle collides.
-->
<mujoco model="hammer">
  <default>
    <default class="tool">
      <geom condim="3" friction="1.0 0.02 0.001" solref="0.01 1"/>
    </default>
  </default>
  <worldbody>
    <body name="tool" childclass="tool">
      <!-- handle 0.09 m long, 0.15 kg -->
      <geom name="handle" type="box" size="0.045 0.012 0.012" pos="-0.01 0 0" mass="0.15"
            rgba="0.8 0.17 0.12 1"/>
      <!-- head 0.024 x 0.06 m, 0.15 kg; drawn and weighed but not collided (the tool
           rests on its handle: the centre of mass, 0.0175 m towards the head, lies over
           the handle), which keeps a resting tool at four contacts -->
      <geom name="head" type="box" size="0.012 0.03 0.012" pos="0.045 0 0" mass="0.15"
            rgba="0.4 0.42 0.45 1" contype="0" conaffinity="0"/>
      <site name="grasp" pos="0 0 0" size="0.005" rgba="0 1 0 0.5" group="2"/>
    </body>
  </worldbody>
</mujoco>
