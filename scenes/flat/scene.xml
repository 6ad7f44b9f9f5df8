<!--
  gaitgap flat world: an infinite checker floor and lights. No robot: robots are attached by
  python_bridge/gaitgap_sim/scene.py (MjSpec attach), and physics options come from the robot file.
-->
<mujoco model="flat">
  <compiler angle="radian"/>

  <statistic center="0 0 0.5" extent="2"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <rgba haze="0.15 0.25 0.35 1"/>
    <global azimuth="150" elevation="-20"/>
  </visual>

  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512" height="3072"/>
    <texture name="checker" type="2d" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3"
      markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="floor" texture="checker" texuniform="true" texrepeat="5 5" reflectance="0.2"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0 0 3.5" dir="0 0 -1" directional="true"/>
    <light name="fill" pos="2 -2 3" dir="-0.5 0.5 -1" diffuse="0.3 0.3 0.3" castshadow="false"/>
    <!-- drawn as a 100 m square with a 2 m grid (an infinite plane costs software GL twice the frame time); collisions treat every plane as infinite. friction 1.0 (sliding). -->
    <geom name="floor" type="plane" size="50 50 2" material="floor" friction="1.0 0.005 0.0001"/>
  </worldbody>
</mujoco>
