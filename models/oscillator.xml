<!--
  1-DoF oscillator of the paper, Section 2: wall - spring 1 - junction - spring 2 - body,
  all along x. The numbers here are placeholders for a unit-length chain; harness.mujoco_sim
  sets masses, inertias, positions, sizes, stiffness and joint user data through mujoco.MjSpec.

  q1 ("z1") = elongation of spring 1 = junction displacement from its rest position.
  q2 ("z2") = elongation of spring 2 = body displacement relative to the junction.
  Spring forces come from the harness mjcb_passive callback (jnt_user = [TAG, k, k Lambda,
  z_offset]) or, for the cross-check, from MuJoCo's native polynomial joint stiffness.
-->
<mujoco model="series_springs_oscillator">
  <!-- Masses are set explicitly; nothing may be derived from the (visual-only) geoms. -->
  <compiler inertiafromgeom="false" angle="radian"/>
  <size nuser_jnt="4"/>
  <!-- Horizontal oscillator: no gravity. Contacts off: geoms are for the viewer only. -->
  <option gravity="0 0 0" integrator="RK4" timestep="0.001">
    <flag contact="disable"/>
  </option>

  <default>
    <geom contype="0" conaffinity="0"/>
    <joint type="slide" axis="1 0 0" damping="0" armature="0" frictionloss="0" limited="false"/>
    <site size="0.01" rgba="1 0.8 0 1"/>
  </default>

  <visual>
    <global offwidth="1280" offheight="720"/>
  </visual>

  <worldbody>
    <light pos="0.5 -1 1.5" dir="0 0.5 -1"/>
    <camera name="side" pos="0.5 -2 0.3" xyaxes="1 0 0 0 0.15 1"/>
    <geom name="wall" type="box" pos="-0.02 0 0" size="0.02 0.2 0.2" rgba="0.5 0.5 0.55 1"/>
    <site name="spring1_wall" pos="0 0 0"/>
    <body name="junction" pos="0.5 0 0">
      <inertial pos="0 0 0" mass="1e-4" diaginertia="1e-8 1e-8 1e-8"/>
      <joint name="z1"/>
      <geom name="junction" type="sphere" size="0.02" rgba="0.9 0.3 0.2 1"/>
      <site name="spring1_junction" pos="0 0 0"/>
      <site name="spring2_junction" pos="0 0 0"/>
      <body name="body" pos="0.5 0 0">
        <inertial pos="0 0 0" mass="1" diaginertia="1e-2 1e-2 1e-2"/>
        <joint name="z2"/>
        <!-- Spring 2 ends at the body's wall-side face, so the box sits beyond the joint. -->
        <geom name="body" type="box" pos="0.08 0 0" size="0.08 0.08 0.08" rgba="0.2 0.4 0.8 1"/>
        <site name="spring2_body" pos="0 0 0"/>
      </body>
    </body>
  </worldbody>
</mujoco>
