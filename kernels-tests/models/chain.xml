<!-- A three-link chain exercising the loader and the dynamics: default classes,
     euler/quat/axisangle bodies, geom-derived inertia (all four shapes, fromto,
     geom mass and density), an explicit fullinertia, two joints in one body
     (slide then hinge), damping, springs with springref, armature, ref, and
     motors whose controls and forces get clamped; a group-6 geom adds no mass. -->
<mujoco model="chain">
  <compiler angle="degree"/>
  <option timestep="0.002" gravity="0 0 -9.81"/>
  <default>
    <joint damping="0.05" armature="0.01"/>
    <geom density="800"/>
    <motor ctrlrange="-1 1" ctrllimited="true"/>
    <default class="stiff">
      <joint stiffness="2" springref="10"/>
    </default>
  </default>
  <worldbody>
    <geom name="floor_box" type="box" size="1 1 0.05" pos="0 0 -1"/>
    <body name="link1" pos="0 0 1" euler="10 -20 30">
      <joint name="j1" type="hinge" axis="0 1 0.2" ref="5"/>
      <geom name="g1" type="capsule" fromto="0 0 0 0.3 0 -0.1" size="0.04"/>
      <geom name="g1b" type="sphere" pos="0.3 0 -0.1" size="0.06" mass="0.3"/>
      <geom name="decor" type="sphere" size="0.2" group="6" contype="0" conaffinity="0"/>
      <site name="tip1" pos="0.3 0 -0.1"/>
      <body name="link2" pos="0.3 0 -0.1" quat="0.9 0.1 -0.3 0.2">
        <joint name="s2" type="slide" axis="1 0 0" stiffness="20" springref="0.05" damping="0.5"/>
        <joint name="j2" class="stiff" pos="0.02 0 0" axis="1 1 0"/>
        <geom name="g2" type="box" size="0.1 0.03 0.02" pos="0.1 0 0" euler="0 0 15"/>
        <geom name="g2b" type="cylinder" size="0.03 0.05" pos="0.2 0 0" axisangle="0 1 0 90"/>
        <body name="link3" pos="0.25 0 0" axisangle="1 0 0 -30">
          <joint name="j3" axis="0 0 1" damping="0"/>
          <inertial pos="0.1 0.01 0" mass="0.4" fullinertia="0.002 0.003 0.004 0.0002 -0.0001 0.0003"/>
          <geom name="g3" type="capsule" size="0.02 0.1" pos="0.1 0 0" zaxis="1 0 0"/>
          <site name="tip3" pos="0.2 0 0"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="m1" joint="j1" gear="3"/>
    <motor name="m2" joint="s2" gear="10" forcerange="-0.4 0.4"/>
    <motor name="m3" joint="j3" gear="0.5" ctrlrange="-0.5 0.5"/>
  </actuator>
</mujoco>
