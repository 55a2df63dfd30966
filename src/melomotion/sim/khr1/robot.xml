<!-- Kondo KHR-1 as used in the thesis (Sunardi 2010, 5.4.2): 17 DOF plus head tilt and two elbow
     rolls. Fixed at the torso (melomotion does not make it walk). Sources: README.md beside this
     file. Joint names, limits and the arm/body geometry match robots/data/khr1.yaml (x left,
     y forward, z up, origin between the hip joints); angles are 0 at home (arms hanging). -->
<mujoco model="khr1">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast"/>
  <default>
    <joint damping="0.02" armature="0.0005"/>
    <geom rgba="0.8 0.8 0.82 1"/>
    <default class="arm">
      <geom type="capsule" size="0.012" contype="1" conaffinity="1" rgba="0.85 0.2 0.2 1"/>
    </default>
    <default class="leg">
      <geom type="capsule" size="0.015" contype="2" conaffinity="2" rgba="0.7 0.7 0.72 1"/>
    </default>
    <default class="krs786">
      <position kp="20" kv="0.3" forcerange="-0.98 0.98"/>
    </default>
  </default>
  <worldbody>
    <body name="torso" pos="0 0 0.22">
      <geom name="torso" type="box" size="0.045 0.035 0.05" pos="0 0 0.05" mass="0.35" contype="1" conaffinity="1" rgba="0.25 0.25 0.3 1"/>
      <geom name="hips" type="box" size="0.04 0.03 0.015" pos="0 0 -0.015" mass="0.1" contype="1" conaffinity="1" rgba="0.25 0.25 0.3 1"/>
      <body name="head" pos="0 0 0.1">
        <joint name="head_pan" axis="0 0 1" range="-1.39626 1.39626"/>
        <joint name="head_tilt" axis="1 0 0" range="-0.52360 0.52360"/>
        <geom name="head" type="box" size="0.022 0.02 0.02" pos="0 0 0.025" mass="0.05" contype="0" conaffinity="0" rgba="0.9 0.9 0.92 1"/>
        <geom name="visor" type="box" size="0.016 0.004 0.008" pos="0 0.02 0.03" mass="0.001" contype="0" conaffinity="0" rgba="0.1 0.3 0.8 1"/>
      </body>
      <body name="l_shoulder" pos="0.060 0 0.09">
        <joint name="l_shoulder_pitch" axis="1 0 0" range="0.00000 2.96706"/>
        <geom name="l_shoulder_servo" type="sphere" size="0.008" mass="0.02" contype="0" conaffinity="0" rgba="0.15 0.15 0.17 1"/>
        <body name="l_upper_arm">
          <joint name="l_shoulder_roll" axis="0 -1 0" range="-0.08727 1.74533"/>
          <geom name="l_upper_arm" class="arm" fromto="0 0 0 0 0 -0.06" mass="0.06"/>
          <body name="l_forearm" pos="0 0 -0.06">
            <joint name="l_elbow_roll" axis="0 0 1" range="-1.39626 1.39626"/>
            <joint name="l_elbow" axis="1 0 0" range="-0.17453 2.09440"/>
            <geom name="l_forearm" class="arm" fromto="0 0 0 0 0 -0.065" mass="0.05"/>
          </body>
        </body>
      </body>
      <body name="r_shoulder" pos="-0.060 0 0.09">
        <joint name="r_shoulder_pitch" axis="1 0 0" range="0.00000 2.96706"/>
        <geom name="r_shoulder_servo" type="sphere" size="0.008" mass="0.02" contype="0" conaffinity="0" rgba="0.15 0.15 0.17 1"/>
        <body name="r_upper_arm">
          <joint name="r_shoulder_roll" axis="0 1 0" range="-0.08727 1.74533"/>
          <geom name="r_upper_arm" class="arm" fromto="0 0 0 0 0 -0.06" mass="0.06"/>
          <body name="r_forearm" pos="0 0 -0.06">
            <joint name="r_elbow_roll" axis="0 0 -1" range="-1.39626 1.39626"/>
            <joint name="r_elbow" axis="1 0 0" range="-0.17453 2.09440"/>
            <geom name="r_forearm" class="arm" fromto="0 0 0 0 0 -0.065" mass="0.05"/>
          </body>
        </body>
      </body>
      <body name="l_hip" pos="0.025 0 -0.03">
        <joint name="l_hip_roll" axis="0 1 0" range="-0.52360 0.52360"/>
        <joint name="l_hip_pitch" axis="-1 0 0" range="-1.57080 0.52360"/>
        <geom name="l_thigh" class="leg" fromto="0 0 -0.01 0 0 -0.062" mass="0.08"/>
        <body name="l_shin" pos="0 0 -0.062">
          <joint name="l_knee" axis="-1 0 0" range="0.00000 2.26893"/>
          <geom name="l_shin" class="leg" fromto="0 0 -0.005 0 0 -0.062" mass="0.08"/>
          <body name="l_foot" pos="0 0 -0.062">
            <joint name="l_ankle_pitch" axis="1 0 0" range="-1.04720 1.04720"/>
            <joint name="l_ankle_roll" axis="0 1 0" range="-0.52360 0.52360"/>
            <geom name="l_foot" type="box" size="0.018 0.045 0.006" pos="0 0.01 -0.01" mass="0.05" contype="2" conaffinity="2"/>
          </body>
        </body>
      </body>
      <body name="r_hip" pos="-0.025 0 -0.03">
        <joint name="r_hip_roll" axis="0 1 0" range="-0.52360 0.52360"/>
        <joint name="r_hip_pitch" axis="-1 0 0" range="-1.57080 0.52360"/>
        <geom name="r_thigh" class="leg" fromto="0 0 -0.01 0 0 -0.062" mass="0.08"/>
        <body name="r_shin" pos="0 0 -0.062">
          <joint name="r_knee" axis="-1 0 0" range="0.00000 2.26893"/>
          <geom name="r_shin" class="leg" fromto="0 0 -0.005 0 0 -0.062" mass="0.08"/>
          <body name="r_foot" pos="0 0 -0.062">
            <joint name="r_ankle_pitch" axis="1 0 0" range="-1.04720 1.04720"/>
            <joint name="r_ankle_roll" axis="0 1 0" range="-0.52360 0.52360"/>
            <geom name="r_foot" type="box" size="0.018 0.045 0.006" pos="0 0.01 -0.01" mass="0.05" contype="2" conaffinity="2"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position name="head_tilt" joint="head_tilt" class="krs786" ctrlrange="-0.52360 0.52360"/>
    <position name="head_pan" joint="head_pan" class="krs786" ctrlrange="-1.39626 1.39626"/>
    <position name="l_shoulder_pitch" joint="l_shoulder_pitch" class="krs786" ctrlrange="0.00000 2.96706"/>
    <position name="l_shoulder_roll" joint="l_shoulder_roll" class="krs786" ctrlrange="-0.08727 1.74533"/>
    <position name="l_elbow_roll" joint="l_elbow_roll" class="krs786" ctrlrange="-1.39626 1.39626"/>
    <position name="l_elbow" joint="l_elbow" class="krs786" ctrlrange="-0.17453 2.09440"/>
    <position name="r_shoulder_pitch" joint="r_shoulder_pitch" class="krs786" ctrlrange="0.00000 2.96706"/>
    <position name="r_shoulder_roll" joint="r_shoulder_roll" class="krs786" ctrlrange="-0.08727 1.74533"/>
    <position name="r_elbow_roll" joint="r_elbow_roll" class="krs786" ctrlrange="-1.39626 1.39626"/>
    <position name="r_elbow" joint="r_elbow" class="krs786" ctrlrange="-0.17453 2.09440"/>
    <position name="l_hip_roll" joint="l_hip_roll" class="krs786" ctrlrange="-0.52360 0.52360"/>
    <position name="l_hip_pitch" joint="l_hip_pitch" class="krs786" ctrlrange="-1.57080 0.52360"/>
    <position name="l_knee" joint="l_knee" class="krs786" ctrlrange="0.00000 2.26893"/>
    <position name="l_ankle_pitch" joint="l_ankle_pitch" class="krs786" ctrlrange="-1.04720 1.04720"/>
    <position name="l_ankle_roll" joint="l_ankle_roll" class="krs786" ctrlrange="-0.52360 0.52360"/>
    <position name="r_hip_roll" joint="r_hip_roll" class="krs786" ctrlrange="-0.52360 0.52360"/>
    <position name="r_hip_pitch" joint="r_hip_pitch" class="krs786" ctrlrange="-1.57080 0.52360"/>
    <position name="r_knee" joint="r_knee" class="krs786" ctrlrange="0.00000 2.26893"/>
    <position name="r_ankle_pitch" joint="r_ankle_pitch" class="krs786" ctrlrange="-1.04720 1.04720"/>
    <position name="r_ankle_roll" joint="r_ankle_roll" class="krs786" ctrlrange="-0.52360 0.52360"/>
  </actuator>
</mujoco>
