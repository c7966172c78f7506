<!-- Khepera I, the robot only (mujoco_menagerie house style). Dimensions: models/README.md (R1-R17).
     A planar robot, as in Michel's 2-D simulator: the chassis slides in x and y and turns about z (its own
     joints; the world attaches the robot without adding one). Each wheel is a velocity servo that pushes the
     chassis along its heading at the wheel's contact point, so the robot rolls without touching the floor;
     a lateral grip keeps it from sliding sideways. Only the chassis collides, and only with obstacles. -->
<mujoco model="khepera">
  <compiler angle="degree" autolimits="true"/>
  <!-- The grip servo is stiff for the robot's mass: it needs implicit integration. -->
  <option integrator="implicitfast"/>

  <default>
    <default class="khepera">
      <joint damping="0" armature="0"/>
      <default class="visual">
        <geom group="2" contype="0" conaffinity="0" density="0"/>
      </default>
      <default class="collision">
        <geom group="3"/>
        <!-- The chassis touches obstacles (contype 2) and nothing else; frictionless (R14). -->
        <default class="chassis">
          <geom type="cylinder" size="0.0275 0.0125" pos="0 0 0.0175" contype="2" conaffinity="2" condim="1" priority="1" solref="0.02 0.5" mass="0.078"
            rgba="0.2 0.5 0.8 1"/>
        </default>
      </default>
      <default class="ir">
        <site type="box" size="0.002 0.003 0.002" group="4" rgba="0.9 0.2 0.2 1"/>
      </default>
      <default class="drive">
        <site type="sphere" size="0.002" group="5" rgba="0.2 0.9 0.2 1"/>
      </default>
      <!-- A wheel: a velocity servo on the speed of its contact point along the heading, m/s; the world sets
           ctrl = command * v_max. -->
      <default class="wheel_motor">
        <velocity kv="0.47"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="chassis" childclass="khepera">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="y" type="slide" axis="0 1 0"/>
      <joint name="yaw" type="hinge" axis="0 0 1"/>
      <geom name="chassis" class="chassis"/>
      <geom name="chassis_top" class="visual" type="cylinder" size="0.026 0.0005" pos="0 0 0.0305"
        rgba="0.9 0.9 0.9 1"/>
      <geom name="front_marker" class="visual" type="box" size="0.006 0.003 0.0006" pos="0.018 0 0.031"
        rgba="0.9 0.3 0.1 1"/>
      <geom name="left_wheel" class="visual" type="cylinder" size="0.0065 0.0015" pos="0 0.025 0.0065"
        euler="90 0 0" rgba="0.1 0.1 0.1 1"/>
      <geom name="right_wheel" class="visual" type="cylinder" size="0.0065 0.0015" pos="0 -0.025 0.0065"
        euler="90 0 0" rgba="0.1 0.1 0.1 1"/>
      <site name="ir0" class="ir" pos="0.0095 0.023 0.02" euler="0 0 90"/>
      <site name="ir1" class="ir" pos="0.018 0.0175 0.02" euler="0 0 45"/>
      <site name="ir2" class="ir" pos="0.0245 0.0055 0.02" euler="0 0 0"/>
      <site name="ir3" class="ir" pos="0.0245 -0.0055 0.02" euler="0 0 0"/>
      <site name="ir4" class="ir" pos="0.018 -0.0175 0.02" euler="0 0 -45"/>
      <site name="ir5" class="ir" pos="0.0095 -0.023 0.02" euler="0 0 -90"/>
      <site name="ir6" class="ir" pos="-0.023 -0.0095 0.02" euler="0 0 180"/>
      <site name="ir7" class="ir" pos="-0.023 0.0095 0.02" euler="0 0 180"/>
      <!-- Where the wheels touch the floor (x along the heading), and the centre, where the grip acts. -->
      <site name="left_wheel_contact" class="drive" pos="0 0.025 0"/>
      <site name="right_wheel_contact" class="drive" pos="0 -0.025 0"/>
      <site name="centre" class="drive" pos="0 0 0"/>
    </body>
  </worldbody>

  <actuator>
    <velocity name="left_wheel" class="wheel_motor" site="left_wheel_contact" gear="1 0 0 0 0 0"/>
    <velocity name="right_wheel" class="wheel_motor" site="right_wheel_contact" gear="1 0 0 0 0 0"/>
    <!-- The tyres' grip across the heading: a servo to no sideways speed, as strong as their friction
         (mu m g = 1 x 0.078 kg x 9.81 m/s^2). Its ctrl stays 0. -->
    <velocity name="grip" site="centre" gear="0 1 0 0 0 0" kv="20" forcerange="-0.77 0.77" ctrlrange="0 0"/>
  </actuator>

  <sensor>
    <!-- Pain (SPEC §3): the number of contacts between the chassis and anything it can touch (obstacles). -->
    <!-- nsample 5 keeps one value per physics substep of a 50 ms control step, so a contact on any substep
         is seen (SPEC §3: pain on any substep). -->
    <contact name="bump" geom1="chassis" data="found" nsample="5"/>
  </sensor>

  <keyframe>
    <key name="home" qpos="0 0 0"/>
  </keyframe>
</mujoco>
