<!-- Orientation forms and conventions: radians, an extrinsic euler sequence,
     xyaxes, zaxis, an inertial rotated by quat with diaginertia, joints at
     offset anchors, a childclass, a slide between two hinges. -->
<mujoco model="frames">
  <compiler angle="radian" eulerseq="ZYX"/>
  <option timestep="0.001" gravity="0.5 -1 -9.0"/>
  <default>
    <default class="arm">
      <joint damping="0.02" armature="0.005"/>
      <geom type="capsule" size="0.03 0.12" rgba="0.2 0.4 0.8 1"/>
    </default>
  </default>
  <worldbody>
    <body name="base" pos="0.1 0.2 0.5" xyaxes="0 1 0 -1 0 0.3">
      <joint name="yaw" axis="0 0 1" pos="0.05 0 0" range="-3 3"/>
      <inertial pos="0.02 0 0.01" quat="0.7 0.7 0.1 0" mass="2" diaginertia="0.02 0.03 0.04"/>
      <body name="upper" childclass="arm" pos="0 0 0.1" euler="0.3 0.2 -0.4">
        <joint name="pitch" axis="0 1 0" pos="0 0 0.02" stiffness="1.5" springref="0.3" ref="0.1"/>
        <geom name="upper" pos="0 0 0.12"/>
        <body name="slider" pos="0 0 0.24" zaxis="0.2 0.1 1">
          <joint name="extend" type="slide" axis="0 0 1" damping="1" armature="0.2"/>
          <geom name="slider" type="box" size="0.02 0.02 0.05" density="2000"/>
          <body name="fore" pos="0 0 0.05">
            <joint name="elbow" axis="1 0 0" pos="0 0.01 0"/>
            <geom name="fore" fromto="0 0 0 0 0.1 0.2" size="0.025"/>
            <site name="hand" pos="0 0.1 0.2"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="yaw" joint="yaw" gear="1" ctrlrange="-0.3 0.3"/>
    <motor name="pitch" joint="pitch" gear="2" forcerange="-0.5 0.5"/>
    <motor name="extend" joint="extend" gear="5" ctrllimited="false"/>
    <motor name="elbow" joint="elbow" gear="0.3"/>
  </actuator>
</mujoco>
