<!--
  The spring pendulum of the paper, Section 3, with its massless junction eliminated: pivot -
  chain of two springs - bob, on one rod that swings in the x-z plane. Drawn for a static length
  L_s = 1 with placeholder numbers; harness.solvers.mujoco.eliminated sets gravity, masses,
  inertias, the bob's position (L10 + Z1r + L20 + Z2r), sizes and the joint user data through
  mujoco.MjSpec.

  "phi" (hinge, axis y): swing angle from the downward vertical.
  "z"   (slide along the rod, outward): z L_s, deviation of the chain from its static elongation.
  qpos = 0 is the static equilibrium. The chain force comes from the harness mjcb_passive
  callback (jnt_user = [CHAIN_TAG, k1, k1 Lambda1, k2, k2 Lambda2, Z1r + Z2r, slot]), which
  balances the junction at every call and keeps its last solution in mjData.userdata.

  MuJoCo needs a positive mass on every moving body: the rod's mass sits on the hinge axis and
  both bodies get a tiny rotational inertia (the harness accounts for it exactly).
-->
<mujoco model="series_springs_pendulum_eliminated">
  <compiler inertiafromgeom="false" angle="radian"/>
  <size nuser_jnt="7" nuserdata="2"/>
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
      <geom name="rod" type="capsule" pos="0 0 -0.65" size="0.004 0.65" rgba="0.6 0.6 0.65 0.5"/>
      <site name="chain_pivot" pos="0 0 0"/>
      <body name="bob" pos="0 0 -1">
        <inertial pos="0 0 0" mass="1" diaginertia="1e-12 1e-12 1e-12"/>
        <joint name="z" type="slide" axis="0 0 -1"/>
        <geom name="bob" type="sphere" size="0.06" rgba="0.2 0.4 0.8 1"/>
        <site name="chain_bob" pos="0 0 0"/>
      </body>
    </body>
  </worldbody>

  <!-- The drawn chain: a spatial tendon without stiffness, damping or limits (no force). -->
  <tendon>
    <spatial name="chain">
      <site site="chain_pivot"/>
      <site site="chain_bob"/>
    </spatial>
  </tendon>
</mujoco>
