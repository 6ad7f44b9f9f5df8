<!--
  gaitgap generated house house_2 (seed 7, index 2): 5 rooms, 4 doorways, 18 landmarks.
  Written by gaitgap::scenegen; labels.json beside it names rooms, doorways and landmarks. World only: robots are
  attached by python_bridge/gaitgap_sim/scene.py. The origin is the centre of room living_room_1, a free spot.
-->
<mujoco model="house_2">
  <compiler angle="radian"/>

  <statistic center="-0.515 -2.52 1" extent="9.2942"/>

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
    <light name="sun" pos="-0.515 -2.52 6" dir="0 0 -1" directional="true"/>
    <light name="fill" pos="1.485 -4.52 3" dir="-0.5 0.5 -1" diffuse="0.3 0.3 0.3" castshadow="false"/>
    <camera name="overhead" pos="-0.515 -2.52 20.1828" xyaxes="1 0 0 0 1 0"/>
    <!-- drawn as a 100 m square with a 2 m grid (an infinite plane costs software GL twice the frame time); collisions treat every plane as infinite. friction 1.0 (sliding). -->
    <geom name="floor" type="plane" size="50 50 2" material="floor" friction="1.0 0.005 0.0001"/>
    <!-- walls: 0.1 m thick, 2.5 m high, doorways cut out -->
    <geom name="wall_1" type="box" pos="-0.515 -7.82 1.25" size="7.6 0.05 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_2" type="box" pos="-0.515 2.78 1.25" size="7.6 0.05 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_3" type="box" pos="-8.065 -2.52 1.25" size="0.05 5.35 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_4" type="box" pos="7.035 -2.52 1.25" size="0.05 5.35 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_5" type="box" pos="-3.015 -6.4485 1.25" size="0.05 1.4215 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_6" type="box" pos="-3.015 -0.4105 1.25" size="0.05 3.2405 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_7" type="box" pos="-2.6225 -2.78 1.25" size="0.4425 0.05 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_8" type="box" pos="3.0045 -2.78 1.25" size="4.0805 0.05 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_9" type="box" pos="3.015 -0.9407 1.25" size="0.05 1.8893 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_10" type="box" pos="3.015 2.5748 1.25" size="0.05 0.2553 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_11" type="box" pos="-7.3728 -3.32 1.25" size="0.7423 0.05 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_12" type="box" pos="-4.1223 -3.32 1.25" size="1.1573 0.05 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <!-- doorway markers (no collision) -->
    <site name="door_bedroom_1_kitchen_1" pos="-3.015 -4.339 0.05" size="0.05" rgba="0.2 0.8 0.2 0.5" group="5"/>
    <site name="door_bedroom_1_bedroom_2" pos="-5.955 -3.32 0.05" size="0.05" rgba="0.2 0.8 0.2 0.5" group="5"/>
    <site name="door_living_room_1_bathroom_1" pos="3.015 1.634 0.05" size="0.05" rgba="0.2 0.8 0.2 0.5" group="5"/>
    <site name="door_kitchen_1_living_room_1" pos="-1.628 -2.78 0.05" size="0.05" rgba="0.2 0.8 0.2 0.5" group="5"/>
    <!-- landmarks -->
    <geom name="lm_bed_1" type="box" pos="-4.875 -6.75 0.275" size="0.8 1 0.275" material="lm_bed"/>
    <geom name="lm_wardrobe_1" type="box" pos="-3.385 -6.976 1" size="0.3 0.6 1" material="lm_wardrobe"/>
    <geom name="lm_nightstand_1" type="box" pos="-6.439 -7.55 0.275" size="0.225 0.2 0.275" material="lm_nightstand"/>
    <geom name="lm_counter_1" type="box" pos="6.665 -4.515 0.45" size="0.3 0.9 0.45" material="lm_counter"/>
    <geom name="lm_counter_2" type="box" pos="3.553 -7.45 0.45" size="0.9 0.3 0.45" material="lm_counter"/>
    <geom name="lm_fridge_1" type="box" pos="6.562 -3.2 0.9" size="0.375 0.35 0.9" material="lm_fridge"/>
    <geom name="lm_kitchen_table_1" type="box" pos="1.503 -5.177 0.375" size="0.6 0.4 0.375" material="lm_kitchen_table"/>
    <geom name="lm_sofa_1" type="box" pos="-0.86 2.26 0.4" size="1 0.45 0.4" material="lm_sofa"/>
    <geom name="lm_tv_stand_1" type="box" pos="2.72 -0.378 0.25" size="0.225 0.8 0.25" material="lm_tv_stand"/>
    <geom name="lm_bookshelf_1" type="box" pos="0.182 -2.535 0.9" size="0.5 0.175 0.9" material="lm_bookshelf"/>
    <geom name="lm_armchair_1" type="box" pos="-2.52 -0.689 0.4" size="0.425 0.425 0.4" material="lm_armchair"/>
    <geom name="lm_plant_1" type="cylinder" pos="1.801 -2.46 0.55" size="0.25 0.55" material="lm_plant"/>
    <geom name="lm_bathtub_1" type="box" pos="3.46 -0.998 0.275" size="0.375 0.8 0.275" material="lm_bathtub"/>
    <geom name="lm_sink_1" type="box" pos="3.31 -2.17 0.425" size="0.225 0.3 0.425" material="lm_sink"/>
    <geom name="lm_toilet_1" type="box" pos="4.713 -2.385 0.2" size="0.2 0.325 0.2" material="lm_toilet"/>
    <geom name="lm_bed_2" type="box" pos="-4.085 0.202 0.275" size="1 0.8 0.275" material="lm_bed"/>
    <geom name="lm_wardrobe_2" type="box" pos="-6.603 2.41 1" size="0.6 0.3 1" material="lm_wardrobe"/>
    <geom name="lm_nightstand_2" type="box" pos="-4.526 2.51 0.275" size="0.225 0.2 0.275" material="lm_nightstand"/>
  </worldbody>
</mujoco>
