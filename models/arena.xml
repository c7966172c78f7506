<!-- The survival arena: 1 m x 1 m closed by walls, two inner walls, three lamps each in a U of bricks with an
     opening the robot can enter. No robot. Dimensions and positions: models/README.md (A1-A12).
     Obstacles are geom group 0 (the only group the IR and line-of-sight rays see); the floor is group 1. -->
<mujoco model="khepera_arena">
  <compiler angle="degree" autolimits="true"/>
  <!-- 10 ms steps (5 per 50 ms control step); implicitfast keeps the wheel servos stable. -->
  <option timestep="0.01" integrator="implicitfast" cone="pyramidal" jacobian="dense"/>
  <visual>
    <global offwidth="800" offheight="800"/>
  </visual>

  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.85 0.85 0.8" rgb2="0.8 0.8 0.75" width="300"
      height="300"/>
    <material name="floor" texture="grid" texrepeat="10 10"/>
    <material name="wall" rgba="0.55 0.35 0.25 1"/>
    <material name="brick" rgba="0.7 0.3 0.2 1"/>
    <material name="lamp" rgba="1 0.9 0.3 1"/>
  </asset>

  <default>
    <default class="obstacle">
      <geom type="box" group="0" contype="2" conaffinity="2" friction="0.5 0.005 0.0001"/>
      <default class="wall">
        <geom material="wall"/>
      </default>
      <!-- A wall of a lamp's nest: a row of Michel's bricks (20 x 50 mm each, 50 mm tall) as one box, their
           union (the same surfaces, fewer boxes for the ray caster to test). -->
      <default class="nest_wall">
        <geom material="brick"/>
      </default>
      <!-- A lamp: 34 x 34 mm, an obstacle too. -->
      <default class="lamp">
        <geom size="0.017 0.017 0.025" material="lamp"/>
      </default>
    </default>
  </default>

  <worldbody>
    <light name="sun" pos="0 0 1.5" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0.5 0.5 0.01" material="floor" group="1" contype="1" conaffinity="1"/>

    <!-- Outer walls: 20 mm thick, 50 mm tall; inner faces at x, y = +-0.5. -->
    <geom name="wall_north" class="wall" pos="0 0.51 0.025" size="0.52 0.01 0.025"/>
    <geom name="wall_south" class="wall" pos="0 -0.51 0.025" size="0.52 0.01 0.025"/>
    <geom name="wall_east" class="wall" pos="0.51 0 0.025" size="0.01 0.5 0.025"/>
    <geom name="wall_west" class="wall" pos="-0.51 0 0.025" size="0.01 0.5 0.025"/>

    <!-- Inner walls: two spurs from the side walls, leaving a 0.4 m passage in the middle. -->
    <geom name="inner_wall_west" class="wall" pos="-0.4 -0.05 0.025" size="0.1 0.01 0.025"/>
    <geom name="inner_wall_east" class="wall" pos="0.4 -0.05 0.025" size="0.1 0.01 0.025"/>

    <!-- Each lamp sits in a U of bricks whose opening faces the body's +x axis, its back against an outer
         wall, so that a robot following the walls passes the opening. Local layout: the lamp at the origin; a
         back wall of four bricks at x = -0.03 (its back face at x = -0.04, on the outer wall); two side walls
         of two bricks each at y = +-0.09, reaching x = 0.06. The side walls' inner faces are 0.08 from the
         axis: a robot on the axis does not see them (IR range 0.05 from sensors 0.023 off its centre). -->
    <body name="lamp_0_nest" pos="-0.25 0.46 0" euler="0 0 -90">
      <geom name="lamp_0" class="lamp" pos="0 0 0.025"/>
      <geom name="lamp_0_back" class="nest_wall" pos="-0.03 0 0.025" size="0.01 0.1 0.025"/>
      <geom name="lamp_0_left" class="nest_wall" pos="0.01 0.09 0.025" size="0.05 0.01 0.025"/>
      <geom name="lamp_0_right" class="nest_wall" pos="0.01 -0.09 0.025" size="0.05 0.01 0.025"/>
    </body>
    <body name="lamp_1_nest" pos="0.46 0.2 0" euler="0 0 180">
      <geom name="lamp_1" class="lamp" pos="0 0 0.025"/>
      <geom name="lamp_1_back" class="nest_wall" pos="-0.03 0 0.025" size="0.01 0.1 0.025"/>
      <geom name="lamp_1_left" class="nest_wall" pos="0.01 0.09 0.025" size="0.05 0.01 0.025"/>
      <geom name="lamp_1_right" class="nest_wall" pos="0.01 -0.09 0.025" size="0.05 0.01 0.025"/>
    </body>
    <body name="lamp_2_nest" pos="0.15 -0.46 0" euler="0 0 90">
      <geom name="lamp_2" class="lamp" pos="0 0 0.025"/>
      <geom name="lamp_2_back" class="nest_wall" pos="-0.03 0 0.025" size="0.01 0.1 0.025"/>
      <geom name="lamp_2_left" class="nest_wall" pos="0.01 0.09 0.025" size="0.05 0.01 0.025"/>
      <geom name="lamp_2_right" class="nest_wall" pos="0.01 -0.09 0.025" size="0.05 0.01 0.025"/>
    </body>
  </worldbody>
</mujoco>
