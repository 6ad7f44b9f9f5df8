<!--
  gaitgap generated house house_0 (seed 7, index 0): 4 rooms, 4 doorways, 13 landmarks.
  Written by gaitgap::scenegen; labels.json beside it names rooms, doorways and landmarks. World only: robots are
  attached by python_bridge/gaitgap_sim/scene.py. The origin is the centre of room living_room_1, a free spot.
-->
<mujoco model="house_0">
  <compiler angle="radian"/>

  <statistic center="-4.255 1.67 1" extent="8.9029"/>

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
    <material name="wall" rgba="0.75 0.72 0.68 1"/>
    <material name="threshold" rgba="0.45 0.35 0.25 1"/>
    <material name="obstacle" rgba="0.85 0.55 0.1 1"/>
    <material name="lm_bed" rgba="0.55 0.45 0.75 1"/>
    <material name="lm_wardrobe" rgba="0.45 0.3 0.2 1"/>
    <material name="lm_nightstand" rgba="0.6 0.45 0.3 1"/>
    <material name="lm_counter" rgba="0.8 0.8 0.78 1"/>
    <material name="lm_fridge" rgba="0.92 0.94 0.96 1"/>
    <material name="lm_kitchen_table" rgba="0.7 0.55 0.35 1"/>
    <material name="lm_sofa" rgba="0.25 0.4 0.65 1"/>
    <material name="lm_tv_stand" rgba="0.2 0.2 0.22 1"/>
    <material name="lm_bookshelf" rgba="0.5 0.33 0.2 1"/>
    <material name="lm_armchair" rgba="0.65 0.3 0.3 1"/>
    <material name="lm_plant" rgba="0.2 0.6 0.25 1"/>
    <material name="lm_bathtub" rgba="0.95 0.95 0.98 1"/>
    <material name="lm_sink" rgba="0.85 0.88 0.9 1"/>
    <material name="lm_toilet" rgba="0.97 0.97 0.97 1"/>
    <material name="lm_desk" rgba="0.6 0.5 0.35 1"/>
    <material name="lm_office_chair" rgba="0.15 0.15 0.15 1"/>
    <material name="lm_cabinet" rgba="0.55 0.5 0.4 1"/>
    <material name="lm_dining_table" rgba="0.55 0.35 0.2 1"/>
    <material name="lm_dining_chair" rgba="0.6 0.4 0.25 1"/>
    <material name="lm_coat_rack" rgba="0.35 0.25 0.15 1"/>
  </asset>

  <worldbody>
    <light name="sun" pos="-4.255 1.67 6" dir="0 0 -1" directional="true"/>
    <light name="fill" pos="-2.255 -0.33 3" dir="-0.5 0.5 -1" diffuse="0.3 0.3 0.3" castshadow="false"/>
    <camera name="overhead" pos="-4.255 1.67 19.6517" xyaxes="1 0 0 0 1 0"/>
    <!-- drawn as a 100 m square with a 2 m grid (an infinite plane costs software GL twice the frame time); collisions treat every plane as infinite. friction 1.0 (sliding). -->
    <geom name="floor" type="plane" size="50 50 2" material="floor" friction="1.0 0.005 0.0001"/>
    <!-- walls: 0.1 m thick, 2.5 m high, doorways cut out -->
    <geom name="wall_1" type="box" pos="-4.255 -3.23 1.25" size="7.4 0.05 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_2" type="box" pos="-4.255 6.57 1.25" size="7.4 0.05 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_3" type="box" pos="-11.605 1.67 1.25" size="0.05 4.95 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_4" type="box" pos="3.095 1.67 1.25" size="0.05 4.95 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_5" type="box" pos="-3.095 -1.3555 1.25" size="0.05 1.9245 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_6" type="box" pos="-3.095 3.363 1.25" size="0.05 1.336 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_7" type="box" pos="-3.095 6.4055 1.25" size="0.05 0.2145 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_8" type="box" pos="-11.138 2.88 1.25" size="0.517 0.05 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_9" type="box" pos="-6.123 2.88 1.25" size="3.078 0.05 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_10" type="box" pos="-1.014 3.23 1.25" size="2.131 0.05 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_11" type="box" pos="2.772 3.23 1.25" size="0.373 0.05 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <!-- doorway markers (no collision) -->
    <site name="door_kitchen_1_bathroom_1" pos="-3.095 5.445 0.05" size="0.05" rgba="0.2 0.8 0.2 0.5" group="5"/>
    <site name="door_bedroom_1_kitchen_1" pos="-9.911 2.88 0.05" size="0.05" rgba="0.2 0.8 0.2 0.5" group="5"/>
    <site name="door_living_room_1_bathroom_1" pos="1.758 3.23 0.05" size="0.05" rgba="0.2 0.8 0.2 0.5" group="5"/>
    <site name="door_bedroom_1_living_room_1" pos="-3.095 1.298 0.05" size="0.05" rgba="0.2 0.8 0.2 0.5" group="5"/>
    <!-- landmarks -->
    <geom name="lm_bed_1" type="box" pos="-7.647 -2.16 0.275" size="0.8 1 0.275" material="lm_bed"/>
    <geom name="lm_wardrobe_1" type="box" pos="-6.311 2.51 1" size="0.6 0.3 1" material="lm_wardrobe"/>
    <geom name="lm_nightstand_1" type="box" pos="-9.779 -2.96 0.275" size="0.225 0.2 0.275" material="lm_nightstand"/>
    <geom name="lm_sofa_1" type="box" pos="2.575 -1.661 0.4" size="0.45 1 0.4" material="lm_sofa"/>
    <geom name="lm_tv_stand_1" type="box" pos="-1.325 -2.935 0.25" size="0.8 0.225 0.25" material="lm_tv_stand"/>
    <geom name="lm_bookshelf_1" type="box" pos="2.85 1.201 0.9" size="0.175 0.5 0.9" material="lm_bookshelf"/>
    <geom name="lm_armchair_1" type="box" pos="-1.871 2.735 0.4" size="0.425 0.425 0.4" material="lm_armchair"/>
    <geom name="lm_counter_1" type="box" pos="-6.582 3.25 0.45" size="0.9 0.3 0.45" material="lm_counter"/>
    <geom name="lm_fridge_1" type="box" pos="-10.642 6.15 0.9" size="0.375 0.35 0.9" material="lm_fridge"/>
    <geom name="lm_kitchen_table_1" type="box" pos="-7.322 5.236 0.375" size="0.4 0.6 0.375" material="lm_kitchen_table"/>
    <geom name="lm_bathtub_1" type="box" pos="-1.326 3.675 0.275" size="0.8 0.375 0.275" material="lm_bathtub"/>
    <geom name="lm_sink_1" type="box" pos="2.8 4.049 0.425" size="0.225 0.3 0.425" material="lm_sink"/>
    <geom name="lm_toilet_1" type="box" pos="-2.7 3.876 0.2" size="0.325 0.2 0.2" material="lm_toilet"/>
  </worldbody>
</mujoco>
