<!--
  A Fetch-class mobile manipulator (Fetch Robotics "Fetch", simplified to primitives).

  Composed with PyMJCF under a prefix (e.g. "fetch/"); the root body `base_link` sits on
  the floor at the attachment frame (z = 0 is the ground). The file has no free joint:
  the composer adds one to the attachment frame for a driving base, or leaves the base
  fixed when it is parked (macmujoco/sim/fetch.py decides).

  Kinematics follow the Fetch URDF (link offsets in metres, joint limits in rad / m,
  velocity limits in rad/s, effort limits in N m / N); masses in kg are the URDF link
  masses, put on one primitive geom per link so the inertia is that of the shape.

  Published dimensions this model is checked against (Fetch Robotics data sheet and
  URDF; heights above the floor, torso down .. torso up):
    * base: 0.56 m diameter (here a 0.28 m radius cylinder, top at 0.365 m);
    * torso lift: 0 .. 0.386 m (the data sheet rounds to 0.4 m); torso_lift_link at
      (-0.0869, 0, 0.3774) m from the base, so its frame is at 0.377 .. 0.763 m;
    * shoulder (shoulder_pan_joint, 0.3486 m above torso_lift_link): 0.726 .. 1.112 m
      (data sheet: shoulder height 0.73 .. 1.11 m);
    * head pan joint 0.603 m above torso_lift_link (0.980 .. 1.366 m), head tilt joint
      a further 0.058 m (1.038 .. 1.424 m); top of the head 1.108 .. 1.494 m here
      (data sheet: robot height 1.096 .. 1.491 m).
  The real torso_lift_link is a column from the base's shroud up to the head; here its
  collision box (10.8 kg) ends at 0.43 m above the link frame, and the column's upper
  part and the telescoping part below it are drawn only (visual geoms `torso_upper`,
  `torso_column`), with a fixed shroud on the base (`torso_shroud`), so the head sits on
  the torso at every lift.

  Collision filtering: every geom of the robot has contype=2 conaffinity=1, so it
  touches the default (1/1) world (floor, tables, tools, other robots) but never itself:
  (2 & 1) == 0 both ways. Visual-only geoms (group 1) have contype=conaffinity=0.

  Gravity compensation: the torso, head and arm bodies carry gravcomp="1" (the passive
  force cancelling their own weight, as the real arm's controller does in firmware), so
  the position servos only fight inertia and payload; a held tool (~0.1-0.3 kg, not
  compensated) costs at most ~2.5 N m at full reach, i.e. < 0.01 rad of servo error.
-->
<mujoco model="fetch">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="fetch">
      <geom contype="2" conaffinity="1" condim="3" friction="0.8 0.02 0.001" rgba="0.85 0.85 0.85 1"/>
      <joint damping="1" armature="0.05"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="1" mass="0" density="0"/>
      </default>
      <default class="blue">
        <geom rgba="0.12 0.32 0.62 1"/>
      </default>
      <default class="wheel">
        <!-- rubber on the floor; the collision shape is a sphere of the wheel radius
             (one contact point instead of a cylinder's two to four: cheaper, and it
             rolls the same on a flat floor) -->
        <geom condim="3" friction="1.0 0.01 0.001" priority="1" rgba="0.1 0.1 0.1 1"/>
        <joint damping="0.2" armature="0.01"/>
      </default>
      <default class="caster">
        <!-- frictionless ball casters: they only carry load (priority: their condim 1
             wins over the floor's) -->
        <geom condim="1" friction="0 0 0" priority="1" rgba="0.2 0.2 0.2 1"/>
      </default>
      <default class="finger">
        <!-- rubber finger pads: condim 6 (sliding, torsional and rolling friction) holds
             a tool against slip and against twisting about the pad normal; priority
             makes the pad's contact parameters win over the tool's -->
        <geom condim="6" priority="1" friction="1.2 0.02 0.002" solref="0.01 1" solimp="0.95 0.99 0.001"
              rgba="0.15 0.15 0.15 1"/>
        <!-- light damping only: the closing speed is limited by the controller's ramped
             command (heavy joint damping, integrated implicitly, would weaken the
             pad contacts so that the fingers sink into the object) -->
        <!-- armature 1 kg: the reflected inertia of the geared finger drive, so a finger
             that loses contact for a step cannot jump across the object -->
        <joint damping="20" armature="1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <!-- base: 0.56 m diameter disc, 70.1 kg; wheels r = 0.0613 m, track 0.3748 m -->
    <body name="base_link" childclass="fetch">
      <geom name="base" class="blue" type="cylinder" size="0.28 0.15" pos="0 0 0.21" mass="70.1"/>
      <geom name="base_top" class="visual" type="cylinder" size="0.27 0.005" pos="0 0 0.365"
            rgba="0.85 0.85 0.85 1"/>
      <!-- two ball casters, front and back; r = 0.03 m -->
      <geom name="caster_front" class="caster" type="sphere" size="0.03" pos="0.19 0 0.03" mass="0.2"/>
      <geom name="caster_back" class="caster" type="sphere" size="0.03" pos="-0.19 0 0.03" mass="0.2"/>
      <site name="base_center" pos="0 0 0" size="0.01"/>
      <!-- the fixed shroud the torso rises from (drawn only): 0.365 .. 0.5 m, around
           the torso column (its axis at x = -0.097 m) -->
      <geom name="torso_shroud" class="visual" type="box" size="0.105 0.165 0.0675"
            pos="-0.097 0 0.4325" rgba="0.85 0.85 0.85 1"/>

      <!-- wheels: 4.35 kg each; continuous; effort 8.85 N m, max 17 rad/s (~1 m/s) -->
      <body name="l_wheel_link" pos="0.0012 0.18738 0.0613">
        <joint name="l_wheel_joint" class="wheel" type="hinge" axis="0 1 0"/>
        <geom name="l_wheel" class="wheel" type="sphere" size="0.0613" mass="4.35" rgba="0 0 0 0"/>
        <geom name="l_tyre" class="visual" type="cylinder" size="0.0613 0.0175" zaxis="0 1 0"
              rgba="0.1 0.1 0.1 1"/>
      </body>
      <body name="r_wheel_link" pos="0.0012 -0.18738 0.0613">
        <joint name="r_wheel_joint" class="wheel" type="hinge" axis="0 1 0"/>
        <geom name="r_wheel" class="wheel" type="sphere" size="0.0613" mass="4.35" rgba="0 0 0 0"/>
        <geom name="r_tyre" class="visual" type="cylinder" size="0.0613 0.0175" zaxis="0 1 0"
              rgba="0.1 0.1 0.1 1"/>
      </body>

      <!-- torso lift: prismatic, 0 .. 0.386 m, 0.1 m/s, 450 N; torso link 10.8 kg -->
      <body name="torso_lift_link" pos="-0.086875 0 0.37743" gravcomp="1">
        <joint name="torso_lift_joint" type="slide" axis="0 0 1" range="0 0.386"
               damping="500" armature="5"/>
        <geom name="torso" type="box" size="0.09 0.15 0.2" pos="-0.01 0 0.23" mass="10.8"/>
        <!-- drawn only: the torso's upper part up to the head pan joint (0.43 .. 0.603 m
             above the link frame) and the telescoping column below the collision box
             (-0.36 .. 0.03 m: inside the base at lift 0, inside the shroud at full lift) -->
        <geom name="torso_upper" class="visual" type="box" size="0.09 0.15 0.0865"
              pos="-0.01 0 0.5165" rgba="0.85 0.85 0.85 1"/>
        <geom name="torso_column" class="visual" type="box" size="0.07 0.12 0.195"
              pos="-0.01 0 -0.165" rgba="0.7 0.7 0.72 1"/>

        <!-- head: pan +-1.57 rad, tilt -0.76 .. 1.45 rad, 1.57 rad/s; 2.26 / 0.91 kg -->
        <body name="head_pan_link" pos="0.053125 0 0.603" gravcomp="1">
          <joint name="head_pan_joint" type="hinge" axis="0 0 1" range="-1.57 1.57"/>
          <geom name="head_pan" type="cylinder" size="0.09 0.03" pos="0.03 0 0.03" mass="2.26"/>
          <body name="head_tilt_link" pos="0.14253 0 0.058" gravcomp="1">
            <joint name="head_tilt_joint" type="hinge" axis="0 1 0" range="-0.76 1.45"/>
            <geom name="head_tilt" class="blue" type="box" size="0.05 0.12 0.05" pos="-0.02 0 0.02" mass="0.91"/>
            <!-- RGB-D head camera, looking along the link's +x axis -->
            <camera name="head_camera" pos="0.04 0 0.02" xyaxes="0 -1 0 0 0 1" fovy="50"/>
          </body>
        </body>

        <!-- arm. shoulder pan: +-1.6056 rad (92 deg), 1.256 rad/s, 33.8 N m; 2.56 kg -->
        <body name="shoulder_pan_link" pos="0.119525 0 0.34858" gravcomp="1">
          <joint name="shoulder_pan_joint" type="hinge" axis="0 0 1" range="-1.6056 1.6056"
                 armature="0.2" damping="2"/>
          <geom name="shoulder_pan" type="cylinder" size="0.06 0.05" pos="0.03 0 0.02" mass="2.56"/>
          <!-- shoulder lift: -1.221 (70 deg up) .. 1.518 rad (87 deg down), 1.454 rad/s, 131.8 N m; 2.66 kg -->
          <body name="shoulder_lift_link" pos="0.117 0 0.06" gravcomp="1">
            <joint name="shoulder_lift_joint" type="hinge" axis="0 1 0" range="-1.221 1.518"
                   armature="0.2" damping="2"/>
            <geom name="shoulder_lift" class="blue" type="capsule" size="0.055" fromto="0 0 0 0.15 0 0" mass="2.66"/>
            <!-- upper-arm roll: continuous (modelled +-2 pi), 1.571 rad/s, 76.9 N m; 2.33 kg -->
            <body name="upperarm_roll_link" pos="0.219 0 0" gravcomp="1">
              <joint name="upperarm_roll_joint" type="hinge" axis="1 0 0" range="-6.2832 6.2832"
                     armature="0.1"/>
              <geom name="upperarm_roll" type="capsule" size="0.05" fromto="0 0 0 0.1 0 0" mass="2.33"/>
              <!-- elbow flex: +-2.251 rad (129 deg), 1.521 rad/s, 66.2 N m; 2.13 kg -->
              <body name="elbow_flex_link" pos="0.133 0 0" gravcomp="1">
                <joint name="elbow_flex_joint" type="hinge" axis="0 1 0" range="-2.251 2.251"
                       armature="0.1" damping="2"/>
                <geom name="elbow_flex" class="blue" type="capsule" size="0.05" fromto="0 0 0 0.15 0 0" mass="2.13"/>
                <!-- forearm roll: continuous (modelled +-2 pi), 1.571 rad/s, 29.4 N m; 1.66 kg -->
                <body name="forearm_roll_link" pos="0.197 0 0" gravcomp="1">
                  <joint name="forearm_roll_joint" type="hinge" axis="1 0 0" range="-6.2832 6.2832"
                         armature="0.05"/>
                  <geom name="forearm_roll" type="capsule" size="0.045" fromto="0 0 0 0.09 0 0" mass="1.66"/>
                  <!-- wrist flex: +-2.16 rad (125 deg), 2.268 rad/s, 25.7 N m; 1.73 kg -->
                  <body name="wrist_flex_link" pos="0.1245 0 0" gravcomp="1">
                    <joint name="wrist_flex_joint" type="hinge" axis="0 1 0" range="-2.16 2.16"
                           armature="0.05"/>
                    <geom name="wrist_flex" class="blue" type="capsule" size="0.045" fromto="0 0 0 0.1 0 0" mass="1.73"/>
                    <!-- wrist roll: continuous (modelled +-2 pi), 2.268 rad/s, 7.36 N m; 0.135 kg -->
                    <body name="wrist_roll_link" pos="0.1385 0 0" gravcomp="1">
                      <joint name="wrist_roll_joint" type="hinge" axis="1 0 0" range="-6.2832 6.2832"
                             armature="0.02"/>
                      <geom name="wrist_roll" type="cylinder" size="0.045 0.02" zaxis="1 0 0" pos="0.02 0 0" mass="0.135"/>
                      <!-- gripper: palm 1.52 kg; its +x is the approach direction, fingers open along +-y -->
                      <body name="gripper_link" pos="0.16645 0 0" gravcomp="1">
                        <geom name="palm" type="box" size="0.03 0.065 0.03" pos="-0.05 0 0" mass="1.52"/>
                        <!-- grasp frame: centre between the finger pads -->
                        <site name="grip" pos="0.015 0 0" size="0.008" rgba="1 0.3 0.3 0.6" group="2"/>
                        <!-- fingers: 0 (closed) .. 0.05 m each (0.1 m max opening), 0.08 kg;
                             the pads' inner surface sits at y = +-q -->
                        <body name="l_gripper_finger_link" pos="0 0 0" gravcomp="1">
                          <joint name="l_gripper_finger_joint" class="finger" type="slide" axis="0 1 0" range="0 0.05"/>
                          <!-- two vertical rubber rods per finger (capsules r = 5 mm): four contact
                             points on a flat handle; capsule-box contacts are stable
                             where box-box contacts between parallel faces flicker -->
                          <geom name="l_finger_pad" class="finger" type="capsule" size="0.005"
                                fromto="0.0 0.005 0.009 0.036 0.005 0.009" mass="0.04"/>
                          <geom name="l_finger_pad2" class="finger" type="capsule" size="0.005"
                                fromto="0.0 0.005 -0.009 0.036 0.005 -0.009" mass="0.04"/>
                          <geom name="l_finger_plate" class="visual" type="box" size="0.02 0.002 0.014"
                                pos="0.018 0.011 0" rgba="0.3 0.3 0.3 1"/>
                        </body>
                        <body name="r_gripper_finger_link" pos="0 0 0" gravcomp="1">
                          <joint name="r_gripper_finger_joint" class="finger" type="slide" axis="0 -1 0" range="0 0.05"/>
                          <!-- two vertical rubber rods per finger (capsules r = 5 mm): four contact
                             points on a flat handle; capsule-box contacts are stable
                             where box-box contacts between parallel faces flicker -->
                          <geom name="r_finger_pad" class="finger" type="capsule" size="0.005"
                                fromto="0.0 -0.005 0.009 0.036 -0.005 0.009" mass="0.04"/>
                          <geom name="r_finger_pad2" class="finger" type="capsule" size="0.005"
                                fromto="0.0 -0.005 -0.009 0.036 -0.005 -0.009" mass="0.04"/>
                          <geom name="r_finger_plate" class="visual" type="box" size="0.02 0.002 0.014"
                                pos="0.018 -0.011 0" rgba="0.3 0.3 0.3 1"/>
                        </body>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <equality>
    <!-- parking brake: holds the base where it stands (the real base's wheel motors
         hold position when parked). Active by default; macmujoco.sim.fetch.Fetch turns
         it off to drive and moves its anchor with the robot's pose. -->
    <weld name="parking_brake" body1="base_link"/>
    <!-- the two fingers are driven by one mechanism in the real gripper: they always
         open and close symmetrically, so a clamped object stays centred and the pair
         cannot float sideways under the arm's accelerations -->
    <joint name="finger_coupling" joint1="l_gripper_finger_joint" joint2="r_gripper_finger_joint"
           polycoef="0 1 0 0 0" solref="0.005 1"/>
  </equality>

  <actuator>
    <!-- wheels: velocity servos, rad/s; 8.85 N m -->
    <velocity name="l_wheel" joint="l_wheel_joint" kv="4" ctrlrange="-17 17" forcerange="-8.85 8.85"/>
    <velocity name="r_wheel" joint="r_wheel_joint" kv="4" ctrlrange="-17 17" forcerange="-8.85 8.85"/>
    <!-- torso: position servo, m; 450 N -->
    <position name="torso_lift" joint="torso_lift_joint" kp="20000" ctrlrange="0 0.386" forcerange="-450 450"/>
    <!-- head: position servos, rad -->
    <position name="head_pan" joint="head_pan_joint" kp="20" dampratio="1" ctrlrange="-1.57 1.57" forcerange="-10 10"/>
    <position name="head_tilt" joint="head_tilt_joint" kp="20" dampratio="1" ctrlrange="-0.76 1.45" forcerange="-10 10"/>
    <!-- arm: position servos (rad) with the URDF effort limits (N m); dampratio 1 puts
         the servo damping at critical for the inertia at the reference pose; timeconst
         0.05 s low-pass filters the command (the drive's trajectory interpolation), so
         targets updated at the control rate do not jerk the arm -->
    <position name="shoulder_pan" joint="shoulder_pan_joint" kp="400" dampratio="1" timeconst="0.05" ctrlrange="-1.6056 1.6056" forcerange="-33.82 33.82"/>
    <position name="shoulder_lift" joint="shoulder_lift_joint" kp="600" dampratio="1" timeconst="0.05" ctrlrange="-1.221 1.518" forcerange="-131.76 131.76"/>
    <position name="upperarm_roll" joint="upperarm_roll_joint" kp="300" dampratio="1" timeconst="0.05" ctrlrange="-6.2832 6.2832" forcerange="-76.94 76.94"/>
    <position name="elbow_flex" joint="elbow_flex_joint" kp="300" dampratio="1" timeconst="0.05" ctrlrange="-2.251 2.251" forcerange="-66.18 66.18"/>
    <position name="forearm_roll" joint="forearm_roll_joint" kp="150" dampratio="1" timeconst="0.05" ctrlrange="-6.2832 6.2832" forcerange="-29.35 29.35"/>
    <position name="wrist_flex" joint="wrist_flex_joint" kp="150" dampratio="1" timeconst="0.05" ctrlrange="-2.16 2.16" forcerange="-25.7 25.7"/>
    <position name="wrist_roll" joint="wrist_roll_joint" kp="50" dampratio="1" timeconst="0.05" ctrlrange="-6.2832 6.2832" forcerange="-7.36 7.36"/>
    <!-- fingers: position servos (m); commanding 0 on an object squeezes it with the
         force limit, 15 N per finger: a gentle grasp (the real gripper is rated 60 N);
         with friction 1.2 it holds ~35 N of load, ten times a tool's weight plus its
         inertial load, while the soft pad contacts stay shallow (< 1 mm) -->
    <position name="l_gripper_finger" joint="l_gripper_finger_joint" kp="4000" ctrlrange="0 0.05" forcerange="-15 15"/>
    <position name="r_gripper_finger" joint="r_gripper_finger_joint" kp="4000" ctrlrange="0 0.05" forcerange="-15 15"/>
  </actuator>

</mujoco>
