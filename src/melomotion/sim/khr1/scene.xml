<mujoco model="khr1 scene">
  <include file="robot.xml"/>
  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global offwidth="1280" offheight="960"/>
  </visual>
  <asset>
    <texture type="2d" name="grid" builtin="checker" rgb1="0.32 0.34 0.38" rgb2="0.26 0.28 0.32" width="256" height="256"/>
    <material name="floor" texture="grid" texrepeat="8 8" reflectance="0"/>
  </asset>
  <worldbody>
    <light pos="0.3 -0.3 0.8" dir="-0.3 0.3 -0.8" directional="true" castshadow="false"/>
    <geom name="floor" type="plane" size="0.6 0.6 0.01" material="floor" contype="0" conaffinity="0"/>
  </worldbody>
</mujoco>
