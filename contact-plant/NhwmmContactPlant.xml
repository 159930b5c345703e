<mujoco model="NhwmmContactPlant">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="0.0001" gravity="0 0 -9.81" integrator="Euler">
    <flag energy="enable"/>
  </option>
  <size memory="1M"/>
  <worldbody>
    <geom name="ground" type="plane" size="0 0 1" condim="1" friction="0 0 0" solref="0.0002 1" solimp="0.9 0.95 0.001 0.5 2"/>
    <body name="base" pos="0 0 0.0508">
      <freejoint name="base"/>
      <inertial pos="0 0 0" mass="17.25" diaginertia="0.297 0.297 0.2968"/>
      <geom name="caster" type="sphere" size="0.025" pos="0.2 0 -0.025799999999999997" condim="1" friction="0 0 0" solref="0.0002 1" solimp="0.9 0.95 0.001 0.5 2"/>
      <body name="wheel_R" pos="-0.116 -0.182 0">
        <joint name="wheel_R" type="hinge" axis="0 1 0" damping="0"/>
        <inertial pos="0 0 0" mass="0.159" diaginertia="0.0001 0.0002 0.0001"/>
        <geom name="wheel_R" type="sphere" size="0.0508" condim="1" friction="0 0 0" solref="0.0002 1" solimp="0.9 0.95 0.001 0.5 2"/>
      </body>
      <body name="wheel_L" pos="-0.116 0.182 0">
        <joint name="wheel_L" type="hinge" axis="0 1 0" damping="0"/>
        <inertial pos="0 0 0" mass="0.159" diaginertia="0.0001 0.0002 0.0001"/>
        <geom name="wheel_L" type="sphere" size="0.0508" condim="1" friction="0 0 0" solref="0.0002 1" solimp="0.9 0.95 0.001 0.5 2"/>
      </body>
      <body name="link1" pos="0.1 0 0">
        <joint name="q_1" type="hinge" axis="0 0 1" damping="0"/>
        <inertial pos="0.257 0 0" mass="2.56" diaginertia="0.148 0.148 0.148"/>
        <body name="link2" pos="0.514 0 0">
          <joint name="q_2" type="hinge" axis="0 0 1" damping="0"/>
          <inertial pos="0.181 0 0" mass="1.07" diaginertia="0.0228 0.0228 0.0228"/>
          <site name="end_effector" pos="0.362 0 0"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
