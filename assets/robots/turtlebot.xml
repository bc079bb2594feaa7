<!--
TurtleBot2-class differential-drive base (Kobuki-like), for macmujoco.

Frame: the robot's origin is on the ground between the two wheel contact points,
x forward, y left, z up. The scene composer attaches this model under a prefix
("tb0/", "tb1/", ...) with a free joint on the attachment frame, so the free joint's
position is this origin and its yaw is the robot's heading.

Figures (Kobuki / TurtleBot 2 data sheets, rounded):
  * body: 0.352 m diameter, ~0.11 m tall base; 4.2 kg in all (Kobuki base with
    battery 3.2 kg, deck 0.5 kg, basket 0.3 kg, wheels 0.2 kg; no laptop or camera);
  * wheels: radius 0.035 m, separation 0.230 m;
  * top speed of the real Kobuki ~0.7 m/s; we allow 30 rad/s at the wheel = 1.05 m/s
    because the Warehouse runs at 0.8 m/s and controllers need headroom to correct;
  * casters: two passive balls front and back, modelled frictionless (condim 1,
    priority 1 so the floor's friction is not mixed in): they only carry weight.

Actuation: one velocity servo per wheel (MuJoCo `velocity` actuator: torque =
kv * (ctrl - wheel speed)), i.e. the motor's inner P-velocity loop, with the torque
clamped by `forcerange` to a realistic motor limit. ctrl is the wheel angular velocity
command in rad/s. The model must be simulated with the implicit or implicitfast
integrator (macmujoco.sim sets implicitfast), which treats the servo's damping
implicitly so that a stiff velocity loop is stable at a 5 ms physics timestep.

Collision uses primitives only: a cylinder body, sphere wheels (a sphere touching the
plane gives one steady contact point, unlike a cylinder rim that flickers between
contact points and jitters), sphere casters, box plates for deck and basket.
-->
<mujoco model="turtlebot">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <!-- Visual budget: every visible geom costs a draw call, which matters with
         software OpenGL, so the body is drawn with 20 primitives; sites are in the
         hidden group 4.
         Looks (TurtleBot 2): a dark Kobuki shell, two plates on standoffs (the top
         one, the deck, in the robot's accent colour: blue, purple, ... per robot, set
         by the scene composer on the `accent` material), a dark wire basket with a
         white arrow on its floor pointing forward, a lidar turret at the front of
         the deck and the tyres showing at the sides. No colour is shared with the
         domains' boxes (orange / brown-red) or targets.
         Visual geoms stay out of the rangefinders' plane (z = 0.09 m) unless they
         lie inside the shell, so the rays of the other robot hit what they hit
         before. -->
    <default class="tb">
      <!-- visual-only geoms: no contacts, no mass (the dynamics do not see them) -->
      <default class="tb_visual">
        <geom contype="0" conaffinity="0" group="1" density="0"/>
      </default>
      <!-- collision geoms: group 3 is hidden in renders by default -->
      <default class="tb_collision">
        <geom group="3" condim="3" friction="0.8 0.005 0.0001"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="shell" rgba="0.15 0.15 0.17 1"/>
    <!-- the robot's colour; WorldBuilder.add_robot sets it per robot -->
    <material name="accent" rgba="0.2 0.45 0.9 1"/>
    <material name="plate" rgba="0.28 0.28 0.3 1"/>
    <material name="basket" rgba="0.22 0.22 0.24 1"/>
    <material name="arrow" rgba="0.97 0.97 0.95 1"/>
    <material name="tyre" rgba="0.05 0.05 0.05 1"/>
    <material name="hub" rgba="0.6 0.6 0.62 1"/>
    <material name="standoff" rgba="0.75 0.75 0.75 1"/>
    <material name="sensor" rgba="0.35 0.35 0.38 1"/>
  </asset>

  <worldbody>
    <body name="base" childclass="tb">
      <!-- Kobuki base: 0.176 m radius cylinder, 15 mm ground clearance, 2.4 kg
           (the real Kobuki is 2.35 kg). Its mass sits low, so the robot cannot tip
           under the wheel torque limits below. Friction 0.3: a hard plastic bumper
           slides along walls and boxes instead of gripping them. -->
      <geom name="base_shell" class="tb_collision" type="cylinder" size="0.176 0.045"
            pos="0 0 0.06" mass="2.4" material="shell" group="1" friction="0.3 0.005 0.0001"/>
      <!-- battery pack and motors inside the shell: 0.8 kg near the floor -->
      <geom name="battery" class="tb_visual" type="box" size="0.06 0.08 0.015"
            pos="-0.04 0 0.035" mass="0.8" group="3"/>

      <!-- passive casters: frictionless balls (condim 1, priority 1 wins the contact
           parameters against the floor), 15 mm radius, front and back on the axis -->
      <geom name="caster_front" class="tb_collision" type="sphere" size="0.015"
            pos="0.13 0 0.015" condim="1" priority="1" friction="0 0 0" mass="0.02"/>
      <geom name="caster_back" class="tb_collision" type="sphere" size="0.015"
            pos="-0.13 0 0.015" condim="1" priority="1" friction="0 0 0" mass="0.02"/>

      <!-- TurtleBot 2 deck: standoffs and two plates (0.5 kg together, on the deck);
           the lower plate (z = 0.14 m) is drawn only -->
      <geom name="post_fl" class="tb_visual" type="cylinder" size="0.006 0.05" pos="0.09 0.09 0.155" material="standoff"/>
      <geom name="post_fr" class="tb_visual" type="cylinder" size="0.006 0.05" pos="0.09 -0.09 0.155" material="standoff"/>
      <geom name="post_bl" class="tb_visual" type="cylinder" size="0.006 0.05" pos="-0.09 0.09 0.155" material="standoff"/>
      <geom name="post_br" class="tb_visual" type="cylinder" size="0.006 0.05" pos="-0.09 -0.09 0.155" material="standoff"/>
      <geom name="plate" class="tb_visual" type="cylinder" size="0.16 0.004" pos="0 0 0.14"
            material="plate"/>
      <geom name="deck" class="tb_collision" type="cylinder" size="0.16 0.005" pos="0 0 0.21"
            mass="0.5" material="accent" group="1"/>

      <!-- basket on the deck: 0.18 x 0.18 m floor, 0.05 m walls, 0.3 kg; holds a
           ~0.1 m tool. Walls have a little friction so a carried tool does not slide
           out when the robot brakes. -->
      <geom name="basket_floor" class="tb_collision" type="box" size="0.1 0.1 0.004"
            pos="0 0 0.219" mass="0.12" material="basket" group="1"/>
      <geom name="basket_wall_f" class="tb_collision" type="box" size="0.004 0.1 0.025"
            pos="0.096 0 0.248" mass="0.045" material="basket" group="1"/>
      <geom name="basket_wall_b" class="tb_collision" type="box" size="0.004 0.1 0.025"
            pos="-0.096 0 0.248" mass="0.045" material="basket" group="1"/>
      <geom name="basket_wall_l" class="tb_collision" type="box" size="0.092 0.004 0.025"
            pos="0 0.096 0.248" mass="0.045" material="basket" group="1"/>
      <geom name="basket_wall_r" class="tb_collision" type="box" size="0.092 0.004 0.025"
            pos="0 -0.096 0.248" mass="0.045" material="basket" group="1"/>
      <site name="basket" pos="0 0 0.235" size="0.01" group="4"/>
      <!-- heading marker: a white arrow on the basket floor (shaft and a chevron head,
           0.15 m long, pointing along +x), 1 mm thick, flush with the floor's top -->
      <geom name="arrow_shaft" class="tb_visual" type="box" size="0.045 0.011 0.0006"
            pos="-0.02 0 0.2236" material="arrow"/>
      <geom name="arrow_head_l" class="tb_visual" type="box" size="0.04 0.011 0.0006"
            pos="0.045 0.024 0.2236" euler="0 0 -0.7854" material="arrow"/>
      <geom name="arrow_head_r" class="tb_visual" type="box" size="0.04 0.011 0.0006"
            pos="0.045 -0.024 0.2236" euler="0 0 0.7854" material="arrow"/>
      <!-- lidar turret at the front of the deck (drawn only): heading from the side -->
      <geom name="lidar" class="tb_visual" type="cylinder" size="0.026 0.02" pos="0.128 0 0.235"
            material="sensor"/>

      <!-- forward rangefinder fan (like a low-cost sonar/IR array): three rays at
           -25, 0, +25 degrees, 6 cm above the floor, from the front of the shell.
           A rangefinder measures along its site's +z axis, set with zaxis. -->
      <geom name="ranger" class="tb_visual" type="box" size="0.01 0.03 0.008"
            pos="0.17 0 0.09" rgba="0.1 0.5 0.9 1"/>
      <site name="range_left" pos="0.179 0.02 0.09" zaxis="0.9063 0.4226 0" size="0.005"
            group="4"/>
      <site name="range_center" pos="0.179 0 0.09" zaxis="1 0 0" size="0.005"
            group="4"/>
      <site name="range_right" pos="0.179 -0.02 0.09" zaxis="0.9063 -0.4226 0" size="0.005"
            group="4"/>
      <site name="center" pos="0 0 0.06" size="0.01" group="4"/>

      <!-- driven wheels: radius 0.035 m, separation 0.23 m (axis at y = +-0.115),
           0.1 kg each. The hinge axis is the body's y axis; positive rotation of
           both wheels drives the robot forward. Small joint damping models gearbox
           losses. Armature 0.004 kg m^2 is the rotor inertia reflected through the
           ~65:1 gearbox (about 1e-6 kg m^2 x 65^2); it makes the wheel-speed loop a
           few milliseconds slow, as on the real motor, and stops the wheels from
           rebounding against the soft tyre contact when braking at a 10 ms step. -->
      <body name="wheel_left" pos="0 0.115 0.035">
        <joint name="wheel_left" type="hinge" axis="0 1 0" damping="0.001" armature="0.004"/>
        <geom name="wheel_left" class="tb_collision" type="sphere" size="0.035" mass="0.1"
              friction="1.0 0.005 0.0001"/>
        <!-- drawn tyre: outboard of the collision sphere so that it shows under and
             beside the shell (below the rangefinders' plane: top at z = 0.07 m) -->
        <geom name="tyre_left" class="tb_visual" type="cylinder" size="0.035 0.012"
              pos="0 0.052 0" zaxis="0 1 0" material="tyre"/>
      </body>
      <body name="wheel_right" pos="0 -0.115 0.035">
        <joint name="wheel_right" type="hinge" axis="0 1 0" damping="0.001" armature="0.004"/>
        <geom name="wheel_right" class="tb_collision" type="sphere" size="0.035" mass="0.1"
              friction="1.0 0.005 0.0001"/>
        <geom name="tyre_right" class="tb_visual" type="cylinder" size="0.035 0.012"
              pos="0 -0.052 0" zaxis="0 1 0" material="tyre"/>
      </body>
    </body>
  </worldbody>

  <!-- The wheel spheres touch the shell cylinder's volume at the axle; exclude
       wheel/base self-collision explicitly. -->
  <contact>
    <exclude body1="base" body2="wheel_left"/>
    <exclude body1="base" body2="wheel_right"/>
  </contact>

  <actuator>
    <!-- Velocity servos. kv = 1 N m s/rad: a 1 rad/s wheel-speed error gives 1 N m.
         forcerange +-0.6 N m per wheel (Kobuki motors with 6545:100 gearbox are rated
         ~1.5 N m at the wheel at stall; we stay well below): 2 x 0.6 / 0.035 = 34 N,
         ~8 m/s^2 for 4.2 kg, more than the tyre friction (mu = 1) transmits, so the
         commanded accelerations of the controllers (1 m/s^2) are always met, the robot
         reaches 0.6 m/s in ~0.3 s under a step command and pushes a light box easily.
         ctrlrange +-30 rad/s = +-1.05 m/s at the tyre. -->
    <velocity name="wheel_left" joint="wheel_left" kv="1.0" ctrlrange="-30 30"
              forcerange="-0.6 0.6"/>
    <velocity name="wheel_right" joint="wheel_right" kv="1.0" ctrlrange="-30 30"
              forcerange="-0.6 0.6"/>
  </actuator>

  <sensor>
    <!-- odometry: wheel encoders (rad) and wheel speeds (rad/s) -->
    <jointpos name="wheel_left_pos" joint="wheel_left"/>
    <jointpos name="wheel_right_pos" joint="wheel_right"/>
    <jointvel name="wheel_left_vel" joint="wheel_left"/>
    <jointvel name="wheel_right_vel" joint="wheel_right"/>
    <!-- rangefinders (m; -1 when nothing is hit within the scene) -->
    <rangefinder name="range_left" site="range_left"/>
    <rangefinder name="range_center" site="range_center"/>
    <rangefinder name="range_right" site="range_right"/>
    <!-- a gyro for heading rate (rad/s), as on the Kobuki -->
    <gyro name="gyro" site="center"/>
  </sensor>
</mujoco>
