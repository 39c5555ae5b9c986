<!--
  Spring pendulum of the paper, Section 3: pivot - spring 1 - junction - spring 2 - bob, all on
  one rod that swings in the x-z plane. Drawn for a static length L_s = 1 with placeholder
  numbers; harness.pendulum_mujoco sets gravity, masses, inertias, positions (L10 + Z1r,
  L20 + Z2r), sizes, stiffness and joint user data through mujoco.MjSpec.

  "phi" (hinge, axis y): swing angle from the downward vertical.
  "z1"  (slide along the rod, outward): z1 L_s, deviation of spring 1 from its static elongation.
  "z2"  (slide along the rod, outward): z2 L_s, deviation of spring 2 from its static elongation.
  qpos = 0 is the static equilibrium. Spring forces come from the harness mjcb_passive callback
  (jnt_user = [TAG, k, k Lambda, Z_ir]) or from MuJoCo's native polynomial joint stiffness.

  MuJoCo needs a positive mass on every moving body: the rod's mass sits on the hinge axis and
  all three bodies get a tiny rotational inertia (the harness accounts for it exactly).
-->
<mujoco model="series_springs_pendulum">
  <!-- Masses are set explicitly; nothing may be derived from the (visual-only) geoms. -->
  <compiler inertiafromgeom="false" angle="radian"/>
  <size nuser_jnt="4"/>
  <!-- Contacts off: geoms are for the viewer only. Gravity is set from g by the harness. -->
  <option gravity="0 0 -9.81" integrator="RK4" timestep="0.001">
    <flag contact="disable"/>
  </option>

  <default>
    <geom contype="0" conaffinity="0"/>
    <joint damping="0" armature="0" frictionloss="0" limited="false"/>
    <site size="0.01" rgba="1 0.8 0 1"/>
    <tendon width="0.006" rgba="0.85 0.75 0.2 1"/>
  </default>

  <visual>
    <global offwidth="1280" offheight="720"/>
  </visual>

  <worldbody>
    <light pos="0 -2 1" dir="0 1 -0.5"/>
    <camera name="side" pos="0 -2.2 -0.55" xyaxes="1 0 0 0 0 1"/>
    <geom name="ceiling" type="box" pos="0 0 0.02" size="0.2 0.2 0.02" rgba="0.5 0.5 0.55 1"/>
    <geom name="pivot" type="sphere" size="0.025" rgba="0.3 0.3 0.3 1"/>
    <body name="rod" pos="0 0 0">
      <inertial pos="0 0 0" mass="1e-4" diaginertia="1e-12 1e-12 1e-12"/>
      <joint name="phi" type="hinge" axis="0 1 0" pos="0 0 0"/>
      <!-- The guide the slides run on: massless, fixed length 1.3 L_s. -->
      <geom name="rod" type="capsule" pos="0 0 -0.65" size="0.004 0.65" rgba="0.6 0.6 0.65 0.5"/>
      <site name="spring1_pivot" pos="0 0 0"/>
      <body name="junction" pos="0 0 -0.5">
        <inertial pos="0 0 0" mass="1e-4" diaginertia="1e-12 1e-12 1e-12"/>
        <joint name="z1" type="slide" axis="0 0 -1"/>
        <geom name="junction" type="sphere" size="0.02" rgba="0.9 0.3 0.2 1"/>
        <site name="spring1_junction" pos="0 0 0"/>
        <site name="spring2_junction" pos="0 0 0"/>
        <body name="bob" pos="0 0 -0.5">
          <inertial pos="0 0 0" mass="1" diaginertia="1e-12 1e-12 1e-12"/>
          <joint name="z2" type="slide" axis="0 0 -1"/>
          <geom name="bob" type="sphere" size="0.06" rgba="0.2 0.4 0.8 1"/>
          <site name="spring2_bob" pos="0 0 0"/>
        </body>
      </body>
    </body>
  </worldbody>

  <!-- Drawn springs: spatial tendons without stiffness, damping or limits (no force). -->
  <tendon>
    <spatial name="spring1">
      <site site="spring1_pivot"/>
      <site site="spring1_junction"/>
    </spatial>
    <spatial name="spring2">
      <site site="spring2_junction"/>
      <site site="spring2_bob"/>
    </spatial>
  </tendon>
</mujoco>
