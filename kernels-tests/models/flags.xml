<!-- Option flags and the less common attribute forms: gravity and implicit
     damping switched off, a slide with a ref, a range that limited="false"
     ignores, a six-number gear, forcelimited without ctrllimited. -->
<mujoco model="flags">
  <compiler angle="degree" autolimits="true"/>
  <option timestep="0.004">
    <flag gravity="disable" eulerdamp="disable"/>
  </option>
  <worldbody>
    <body name="cart" pos="0 0 0.3">
      <joint name="rail" type="slide" axis="0 1 0" ref="0.2" stiffness="30" springref="0.1" damping="2" range="-1 1" limited="false"/>
      <geom name="cart" type="box" size="0.1 0.05 0.03" mass="1.5"/>
      <body name="pole" pos="0 0 0.03" euler="0 15 0">
        <joint name="hinge" axis="1 0 0" damping="0.01" stiffness="0.3"/>
        <geom name="pole" type="capsule" fromto="0 0 0 0 0 0.5" size="0.02"/>
        <site name="top" pos="0 0 0.5"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="push" joint="rail" gear="2 0 0 0 0 0" forcerange="-3 3" forcelimited="true"/>
    <motor name="twist" joint="hinge" gear="0.2"/>
  </actuator>
</mujoco>
