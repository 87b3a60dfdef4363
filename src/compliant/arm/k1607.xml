<!--
  A 7-DOF redundant arm in the layout of the Robotics Research K-1607 (Seraji, Section 6):
  seven revolute joints alternating roll (about the link) and pitch, anthropomorphic
  (shoulder roll-pitch, upper-arm roll, elbow pitch, forearm roll, wrist pitch-roll),
  about 2.0 m (78 in) from the shoulder to the tool tip, 250 kg (552 lb) with its base.
  Written for compliant: the dimensions, masses and drive figures are plausible values for
  an arm of that class, not the manufacturer's data. SI units (m, kg, s, N).

  Drives: motors through gears (gear ratio in the actuator, torque limits as ctrlrange in
  motor newton-metres), rotor inertia reflected through the gear (armature), dry joint
  friction (frictionloss: the stiction of the paper's simulation) and viscous damping, and
  a first-order lag of 1 ms on each motor torque (the transmission's bandwidth).
  The F/T sensor sits at the wrist flange (site "ft"); the tool tip is site "tip", where
  a body "payload" (massless here) may be given a load.
-->
<mujoco model="k1607">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.0005" integrator="implicitfast" gravity="0 0 -9.81"/>
  <visual>
    <global offwidth="1280" offheight="960"/>
  </visual>

  <default>
    <joint damping="5" limited="true"/>
    <geom type="capsule" rgba="0.75 0.75 0.78 1" contype="0" conaffinity="0"/>
    <general dyntype="filter" dynprm="0.001" gaintype="fixed" biastype="none" ctrllimited="true"/>
  </default>

  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.25 0.26 0.28" rgb2="0.32 0.33 0.35"
             width="256" height="256"/>
    <material name="floor" texture="grid" texrepeat="8 8"/>
    <material name="wall" rgba="0.55 0.42 0.30 0.85"/>
    <material name="soft" rgba="0.35 0.55 0.35 0.85"/>
  </asset>

  <worldbody>
    <light pos="0 -1.5 3" dir="0 0.4 -1"/>
    <geom name="floor" type="plane" size="3 3 0.1" material="floor"/>
    <body name="base" pos="0 -1.8 0">
      <geom type="cylinder" size="0.22 0.15" pos="0 0 0.15" mass="80" rgba="0.3 0.3 0.35 1"/>
      <body name="link1" pos="0 0 0.30">
        <joint name="j1" axis="0 0 1" range="-2.96 2.96" armature="3.0" frictionloss="15" damping="20"/>
        <geom type="cylinder" size="0.16 0.1" pos="0 0 0.1" mass="45"/>
        <body name="link2" pos="0 0 0.20">
          <joint name="j2" axis="0 1 0" range="-2.09 2.09" armature="3.0" frictionloss="15" damping="20"/>
          <geom type="sphere" size="0.14" mass="35"/>
          <body name="link3" pos="0 0 0.10">
            <joint name="j3" axis="0 0 1" range="-2.96 2.96" armature="1.5" frictionloss="8" damping="10"/>
            <geom fromto="0 0 0 0 0 0.75" size="0.10" mass="35"/>
            <body name="link4" pos="0 0 0.75">
              <joint name="j4" axis="0 1 0" range="-2.35 2.35" armature="1.5" frictionloss="8" damping="10"/>
              <geom type="sphere" size="0.11" mass="25"/>
              <body name="link5" pos="0 0 0.10">
                <joint name="j5" axis="0 0 1" range="-2.96 2.96" armature="0.5" frictionloss="3" damping="4"/>
                <geom fromto="0 0 0 0 0 0.70" size="0.08" mass="18"/>
                <body name="link6" pos="0 0 0.70">
                  <joint name="j6" axis="0 1 0" range="-2.09 2.09" armature="0.2" frictionloss="2" damping="2"/>
                  <geom type="sphere" size="0.07" mass="8"/>
                  <body name="link7" pos="0 0 0.08">
                    <joint name="j7" axis="0 0 1" range="-2.96 2.96" armature="0.1" frictionloss="1" damping="1"/>
                    <geom type="cylinder" size="0.06 0.04" pos="0 0 0.04" mass="4"/>
                    <body name="tool" pos="0 0 0.10">
                      <site name="ft" pos="0 0 0" size="0.02"/>
                      <geom type="cylinder" size="0.025 0.07" pos="0 0 0.07" mass="0.5" rgba="0.9 0.6 0.1 1"/>
                      <site name="tip" pos="0 0 0.15" size="0.015" rgba="1 0 0 1"/>
                      <!-- a load beyond the tool, massless unless a robot simulator gives it one
                           (Arm.carry): the F/T sensor reads its weight -->
                      <body name="payload" pos="0 0 0.15"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
    <!-- an object of the world model for proximity control (drawn only; its fictitious force
         comes from compliant.models.VirtualSurface), parked out of the way -->
    <body name="object" mocap="true" pos="0 5 0">
      <geom name="object" type="sphere" size="0.1" rgba="0.2 0.5 0.9 0.6" mass="0.1"/>
    </body>
    <!-- the reaction surface of Section 6 (drawn only; its force comes from compliant.models) -->
    <body name="surface" mocap="true" pos="0 0 0">
      <geom name="surface" type="box" size="0.4 0.02 0.4" material="wall" mass="0.1"/>
    </body>
  </worldbody>

  <actuator>
    <general name="m1" joint="j1" gear="160" ctrlrange="-7.5 7.5"/>
    <general name="m2" joint="j2" gear="160" ctrlrange="-12.5 12.5"/>
    <general name="m3" joint="j3" gear="120" ctrlrange="-6 6"/>
    <general name="m4" joint="j4" gear="120" ctrlrange="-8 8"/>
    <general name="m5" joint="j5" gear="100" ctrlrange="-3 3"/>
    <general name="m6" joint="j6" gear="100" ctrlrange="-2 2"/>
    <general name="m7" joint="j7" gear="80" ctrlrange="-1.25 1.25"/>
  </actuator>

  <sensor>
    <force name="ft_force" site="ft"/>
    <torque name="ft_torque" site="ft"/>
  </sensor>
</mujoco>
