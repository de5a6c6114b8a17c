<!--
  Ant of Ant-Direction, as MJCF so that MuJoCo and mpdt (rapier3d-mjcf) load the same model.
  Written for mpdt from the facts of the Prompt-DT / MACAW ant.xml (gym's ant) as compiled by
  MuJoCo (reference/env_facts.md §2.3-2.4): a free sphere torso (r 0.25) at z 0.75, four legs of
  three capsules (r 0.08), density 5, hinge armature 1 and damping 1, gear 150, friction 1, only
  body-floor contacts. Angles in degrees. Legs 1-4 are front-left (+x+y), front-right (-x+y),
  back (-x-y) and right-back (+x-y). The actuator order is the reference's (leg 4 first), not the
  joint order.
  Deviation: the reference hangs each leg's first capsule on its own joint-less body welded to the
  torso; here those capsules belong to the torso. Geometry, masses and dynamics are the same, and
  the multibody has four links fewer. The reference integrates with RK4; rapier has its own
  integrator.
-->
<mujoco model="ant">
  <compiler angle="degree" coordinate="local" inertiafromgeom="true"/>
  <option gravity="0 0 -9.81" timestep="0.01" integrator="RK4"/>
  <default>
    <joint armature="1" damping="1" limited="true"/>
    <geom contype="1" conaffinity="0" condim="3" density="5" friction="1 0.5 0.5" margin="0.01"/>
    <motor ctrllimited="true" ctrlrange="-1 1"/>
  </default>
  <worldbody>
    <geom name="floor" type="plane" pos="0 0 0" size="40 40 40" conaffinity="1" condim="3"/>
    <body name="torso" pos="0 0 0.75">
      <freejoint name="root"/>
      <geom name="torso_geom" type="sphere" pos="0 0 0" size="0.25"/>
      <geom name="aux_1_geom" type="capsule" fromto="0 0 0 0.2 0.2 0" size="0.08"/>
      <geom name="aux_2_geom" type="capsule" fromto="0 0 0 -0.2 0.2 0" size="0.08"/>
      <geom name="aux_3_geom" type="capsule" fromto="0 0 0 -0.2 -0.2 0" size="0.08"/>
      <geom name="aux_4_geom" type="capsule" fromto="0 0 0 0.2 -0.2 0" size="0.08"/>
      <body name="aux_1" pos="0.2 0.2 0">
        <joint name="hip_1" type="hinge" axis="0 0 1" pos="0 0 0" range="-30 30"/>
        <geom name="leg_1_geom" type="capsule" fromto="0 0 0 0.2 0.2 0" size="0.08"/>
        <body name="foot_1" pos="0.2 0.2 0">
          <joint name="ankle_1" type="hinge" axis="-1 1 0" pos="0 0 0" range="30 70"/>
          <geom name="ankle_1_geom" type="capsule" fromto="0 0 0 0.4 0.4 0" size="0.08"/>
        </body>
      </body>
      <body name="aux_2" pos="-0.2 0.2 0">
        <joint name="hip_2" type="hinge" axis="0 0 1" pos="0 0 0" range="-30 30"/>
        <geom name="leg_2_geom" type="capsule" fromto="0 0 0 -0.2 0.2 0" size="0.08"/>
        <body name="foot_2" pos="-0.2 0.2 0">
          <joint name="ankle_2" type="hinge" axis="1 1 0" pos="0 0 0" range="-70 -30"/>
          <geom name="ankle_2_geom" type="capsule" fromto="0 0 0 -0.4 0.4 0" size="0.08"/>
        </body>
      </body>
      <body name="aux_3" pos="-0.2 -0.2 0">
        <joint name="hip_3" type="hinge" axis="0 0 1" pos="0 0 0" range="-30 30"/>
        <geom name="leg_3_geom" type="capsule" fromto="0 0 0 -0.2 -0.2 0" size="0.08"/>
        <body name="foot_3" pos="-0.2 -0.2 0">
          <joint name="ankle_3" type="hinge" axis="-1 1 0" pos="0 0 0" range="-70 -30"/>
          <geom name="ankle_3_geom" type="capsule" fromto="0 0 0 -0.4 -0.4 0" size="0.08"/>
        </body>
      </body>
      <body name="aux_4" pos="0.2 -0.2 0">
        <joint name="hip_4" type="hinge" axis="0 0 1" pos="0 0 0" range="-30 30"/>
        <geom name="leg_4_geom" type="capsule" fromto="0 0 0 0.2 -0.2 0" size="0.08"/>
        <body name="foot_4" pos="0.2 -0.2 0">
          <joint name="ankle_4" type="hinge" axis="1 1 0" pos="0 0 0" range="30 70"/>
          <geom name="ankle_4_geom" type="capsule" fromto="0 0 0 0.4 -0.4 0" size="0.08"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="hip_4" joint="hip_4" gear="150"/>
    <motor name="ankle_4" joint="ankle_4" gear="150"/>
    <motor name="hip_1" joint="hip_1" gear="150"/>
    <motor name="ankle_1" joint="ankle_1" gear="150"/>
    <motor name="hip_2" joint="hip_2" gear="150"/>
    <motor name="ankle_2" joint="ankle_2" gear="150"/>
    <motor name="hip_3" joint="hip_3" gear="150"/>
    <motor name="ankle_3" joint="ankle_3" gear="150"/>
  </actuator>
</mujoco>
