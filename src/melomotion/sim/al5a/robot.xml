<!-- Lynxmotion AL5A-style 4-DOF arm of the thesis (Sunardi 2010, 5.3.3, 5.4.3). Sources of every
     number: README.md beside this file. Joint names and limits match robots/data/al5a.yaml; angles
     are 0 at the home pose (upper arm 25 degrees back from vertical, elbow straight). -->
<mujoco model="al5a">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast"/>
  <default>
    <joint damping="0.02" armature="0.0005"/>
    <geom contype="1" conaffinity="1" rgba="0.75 0.75 0.78 1"/>
    <default class="servo422">
      <position kp="20" kv="0.3" forcerange="-0.32 0.32"/>
    </default>
    <default class="servo755">
      <position kp="40" kv="0.8" forcerange="-1.08 1.08"/>
    </default>
  </default>
  <worldbody>
    <body name="base_plate" pos="0 0 0">
      <geom name="plate" type="cylinder" size="0.05 0.01" pos="0 0 0.01" mass="0.15" rgba="0.2 0.2 0.22 1"/>
      <body name="turret" pos="0 0 0.02">
        <joint name="base" axis="0 0 1" range="-0.47572 0.76594"/>
        <geom name="turret" type="cylinder" size="0.03 0.025" pos="0 0 0.025" mass="0.06"/>
        <body name="upper_arm" pos="0 0 0.05" quat="0.97630 0 -0.21644 0">
          <joint name="shoulder" axis="0 -1 0" range="-1.16687 0.07480"/>
          <geom name="upper_arm" type="capsule" fromto="0 0 0 0 0 0.095" size="0.01" mass="0.11"/>
          <body name="forearm" pos="0 0 0.095">
            <joint name="elbow" axis="0 -1 0" range="-1.16687 0.07480"/>
            <geom name="forearm" type="capsule" fromto="0 0 0 0 0 0.09" size="0.009" mass="0.05"/>
            <body name="head" pos="0 0 0.09">
              <joint name="head" axis="0 0 1" range="-0.47572 0.76594"/>
              <geom name="head" type="box" size="0.02 0.012 0.017" pos="0 0 0.017" mass="0.045" rgba="0.9 0.5 0.1 1"/>
              <geom name="eye" type="sphere" size="0.005" pos="0.013 0 0.022" mass="0.001" rgba="0.05 0.05 0.05 1" contype="0" conaffinity="0"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position name="base" joint="base" class="servo422" ctrlrange="-0.47572 0.76594"/>
    <position name="shoulder" joint="shoulder" class="servo755" ctrlrange="-1.16687 0.07480"/>
    <position name="elbow" joint="elbow" class="servo422" ctrlrange="-1.16687 0.07480"/>
    <position name="head" joint="head" class="servo422" ctrlrange="-0.47572 0.76594"/>
  </actuator>
</mujoco>
