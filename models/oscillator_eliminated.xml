<!--
  The oscillator of the paper, Section 2, with its massless junction eliminated: wall - chain of
  two springs - body, along x, one slide joint. harness.solvers.mujoco.eliminated sets the mass,
  position, sizes and the joint user data through mujoco.MjSpec; the numbers here are
  placeholders for a unit-length chain.

  q ("x") = total elongation of the chain = body displacement from its rest position.
  The chain force comes from the harness mjcb_passive callback (jnt_user = [CHAIN_TAG, k1,
  k1 Lambda1, k2, k2 Lambda2, z_offset, slot]), which balances the junction at every call and
  keeps its last solution in mjData.userdata[slot:slot + 2] to start the next one from.
-->
<mujoco model="series_springs_oscillator_eliminated">
  <compiler inertiafromgeom="false" angle="radian"/>
  <size nuser_jnt="7" nuserdata="2"/>
  <option gravity="0 0 0" integrator="RK4" timestep="0.01">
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
    <site name="chain_wall" pos="0 0 0"/>
    <body name="body" pos="1 0 0">
      <inertial pos="0 0 0" mass="1" diaginertia="1e-2 1e-2 1e-2"/>
      <joint name="x"/>
      <geom name="body" type="box" pos="0.08 0 0" size="0.08 0.08 0.08" rgba="0.2 0.4 0.8 1"/>
      <site name="chain_body" pos="0 0 0"/>
    </body>
  </worldbody>
</mujoco>
