<!-- A small, fast test robot for eea: a box that pushes itself with one leg and wags a
     tail, with every supported sensor kind, a position servo and a motor. -->
<mujoco model="crawler">
  <compiler angle="degree"/>
  <option timestep="0.01"/>
  <worldbody>
    <geom name="floor" type="plane" size="10 10 0.1"/>
    <body name="base" pos="0 0 0.06">
      <freejoint name="root"/>
      <geom name="base" type="box" size="0.15 0.08 0.04" mass="1"/>
      <site name="imu"/>
      <body name="leg" pos="0.15 0 0">
        <joint name="swing" type="hinge" axis="0 1 0" range="-60 60" damping="0.05"/>
        <geom name="leg" type="capsule" fromto="0 0 0 0.08 0 -0.06" size="0.02" mass="0.2"/>
        <site name="tip" type="capsule" fromto="0 0 0 0.08 0 -0.06" size="0.025"/>
      </body>
      <body name="tail" pos="-0.15 0 0">
        <joint name="wag" type="hinge" axis="0 0 1" range="-45 45" damping="0.02"/>
        <geom name="tail" type="capsule" fromto="0 0 0 -0.1 0 0" size="0.02" mass="0.1"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position name="swing" joint="swing" kp="4" ctrlrange="-1 1" forcerange="-3 3"/>
    <motor name="wag" joint="wag" gear="0.3" ctrlrange="-1 1"/>
  </actuator>
  <sensor>
    <touch name="tip" site="tip"/>
    <jointpos name="swing" joint="swing"/>
    <jointvel name="wag" joint="wag"/>
    <gyro name="gyro" site="imu"/>
    <accelerometer name="accel" site="imu"/>
    <framepos name="where" objtype="body" objname="base"/>
  </sensor>
</mujoco>
