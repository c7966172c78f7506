<!-- Khepera I, the robot only (mujoco_menagerie house style). Dimensions: models/README.md (R1-R12).
     No free joint here: the world core and the composer task attach the robot with one. -->
<mujoco model="khepera">
  <compiler angle="degree" autolimits="true"/>
  <!-- The wheel servos are stiff for the wheels' small inertia: they need implicit integration. -->
  <option integrator="implicitfast"/>

  <default>
    <default class="khepera">
      <default class="visual">
        <geom group="2" contype="0" conaffinity="0" density="0"/>
      </default>
      <default class="collision">
        <geom group="3"/>
        <!-- The chassis touches obstacles (contype 2) and never the floor. -->
        <default class="chassis">
          <geom type="cylinder" size="0.0275 0.0125" pos="0 0 0.0175" contype="2" conaffinity="2" condim="1" priority="1" mass="0.07"
            rgba="0.2 0.5 0.8 1"/>
        </default>
        <!-- Wheels and skids touch the floor (contype 1) and never obstacles. -->
        <!-- A wheel touches the floor as a sphere of the wheel's radius: one contact instead of a cylinder's
             several, the same rolling radius, and a cheaper step (the visual wheel is a cylinder). -->
        <default class="wheel">
          <geom type="sphere" size="0.0065" contype="1" conaffinity="1" mass="0.003" friction="1 0.005 0.0001"
            rgba="0.1 0.1 0.1 1"/>
          <joint type="hinge" axis="0 1 0" damping="0"/>
        </default>
        <!-- A frictionless skid: condim 1 and priority 1 (a contact takes the larger condim of the pair). -->
        <default class="skid">
          <geom type="sphere" size="0.003" contype="1" conaffinity="1" condim="1" priority="1" mass="0.001"
            rgba="0.6 0.6 0.6 1"/>
        </default>
      </default>
      <default class="ir">
        <site type="box" size="0.002 0.003 0.002" group="4" rgba="0.9 0.2 0.2 1"/>
      </default>
      <!-- Velocity servos on the wheel joints; the world core sets ctrl = command * v_max / wheel radius. -->
      <default class="wheel_motor">
        <velocity kv="0.00002"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="chassis" childclass="khepera">
      <geom name="chassis" class="chassis"/>
      <geom name="chassis_top" class="visual" type="cylinder" size="0.026 0.0005" pos="0 0 0.0305"
        rgba="0.9 0.9 0.9 1"/>
      <geom name="front_marker" class="visual" type="box" size="0.006 0.003 0.0006" pos="0.018 0 0.031"
        rgba="0.9 0.3 0.1 1"/>
      <geom name="front_skid" class="skid" pos="0.018 0 0.003"/>
      <geom name="rear_skid" class="skid" pos="-0.018 0 0.003"/>
      <site name="ir0" class="ir" pos="0.0095 0.023 0.02" euler="0 0 90"/>
      <site name="ir1" class="ir" pos="0.018 0.0175 0.02" euler="0 0 45"/>
      <site name="ir2" class="ir" pos="0.0245 0.0055 0.02" euler="0 0 0"/>
      <site name="ir3" class="ir" pos="0.0245 -0.0055 0.02" euler="0 0 0"/>
      <site name="ir4" class="ir" pos="0.018 -0.0175 0.02" euler="0 0 -45"/>
      <site name="ir5" class="ir" pos="0.0095 -0.023 0.02" euler="0 0 -90"/>
      <site name="ir6" class="ir" pos="-0.023 -0.0095 0.02" euler="0 0 180"/>
      <site name="ir7" class="ir" pos="-0.023 0.0095 0.02" euler="0 0 180"/>
      <body name="left_wheel" pos="0 0.025 0.0065">
        <joint name="left_wheel_joint" class="wheel"/>
        <geom name="left_wheel" class="wheel"/>
        <geom name="left_wheel_visual" class="visual" type="cylinder" size="0.0065 0.0015" euler="90 0 0"
          rgba="0.1 0.1 0.1 1"/>
      </body>
      <body name="right_wheel" pos="0 -0.025 0.0065">
        <joint name="right_wheel_joint" class="wheel"/>
        <geom name="right_wheel" class="wheel"/>
        <geom name="right_wheel_visual" class="visual" type="cylinder" size="0.0065 0.0015" euler="90 0 0"
          rgba="0.1 0.1 0.1 1"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <velocity name="left_wheel" class="wheel_motor" joint="left_wheel_joint"/>
    <velocity name="right_wheel" class="wheel_motor" joint="right_wheel_joint"/>
  </actuator>

  <sensor>
    <!-- Pain (SPEC §3): the number of contacts between the chassis and anything it can touch (obstacles). -->
    <!-- nsample 5 keeps one value per physics substep of a 50 ms control step, so a contact on any substep
         is seen (SPEC §3: pain on any substep). -->
    <contact name="bump" geom1="chassis" data="found" nsample="5"/>
  </sensor>

  <keyframe>
    <key name="home" qpos="0 0"/>
  </keyframe>
</mujoco>
