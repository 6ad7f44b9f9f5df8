<!--
  gaitgap generated house house_1 (seed 7, index 1): 6 rooms, 6 doorways, 21 landmarks.
  Written by gaitgap::scenegen; labels.json beside it names rooms, doorways and landmarks. World only: robots are
  attached by python_bridge/gaitgap_sim/scene.py. The origin is the centre of room living_room_1, a free spot.
-->
<mujoco model="house_1">
  <compiler angle="radian"/>

  <statistic center="2.13 -5.055 1" extent="9.2358"/>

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
    <light name="sun" pos="2.13 -5.055 6" dir="0 0 -1" directional="true"/>
    <light name="fill" pos="4.13 -7.055 3" dir="-0.5 0.5 -1" diffuse="0.3 0.3 0.3" castshadow="false"/>
    <camera name="overhead" pos="2.13 -5.055 20.4484" xyaxes="1 0 0 0 1 0"/>
    <!-- drawn as a 100 m square with a 2 m grid (an infinite plane costs software GL twice the frame time); collisions treat every plane as infinite. friction 1.0 (sliding). -->
    <geom name="floor" type="plane" size="50 50 2" material="floor" friction="1.0 0.005 0.0001"/>
    <!-- walls: 0.1 m thick, 2.5 m high, doorways cut out -->
    <geom name="wall_1" type="box" pos="2.13 -12.705 1.25" size="5.1 0.05 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_2" type="box" pos="2.13 2.595 1.25" size="5.1 0.05 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_3" type="box" pos="-2.92 -5.055 1.25" size="0.05 7.7 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_4" type="box" pos="7.18 -5.055 1.25" size="0.05 7.7 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_5" type="box" pos="-2.1632 -2.595 1.25" size="0.8068 0.05 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_6" type="box" pos="0.5418 -2.595 1.25" size="0.4573 0.05 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_7" type="box" pos="4.7045 -2.595 1.25" size="2.5255 0.05 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_8" type="box" pos="0.52 -12.621 1.25" size="0.05 0.134 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_9" type="box" pos="0.52 -9.8425 1.25" size="0.05 1.5165 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_10" type="box" pos="0.52 -4.8405 1.25" size="0.05 2.2955 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_11" type="box" pos="3.85 -9.195 1.25" size="3.38 0.05 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_12" type="box" pos="2.92 -2.376 1.25" size="0.05 0.269 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_13" type="box" pos="2.92 0.82 1.25" size="0.05 1.825 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_14" type="box" pos="0.752 -6.215 1.25" size="0.282 0.05 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_15" type="box" pos="4.788 -6.215 1.25" size="2.442 0.05 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <!-- doorway markers (no collision) -->
    <site name="door_living_room_1_office_1" pos="1.589 -2.595 0.05" size="0.05" rgba="0.2 0.8 0.2 0.5" group="5"/>
    <site name="door_living_room_1_bathroom_1" pos="2.92 -1.556 0.05" size="0.05" rgba="0.2 0.8 0.2 0.5" group="5"/>
    <site name="door_kitchen_1_hallway_1" pos="0.52 -7.731 0.05" size="0.05" rgba="0.2 0.8 0.2 0.5" group="5"/>
    <site name="door_hallway_1_office_1" pos="1.69 -6.215 0.05" size="0.05" rgba="0.2 0.8 0.2 0.5" group="5"/>
    <site name="door_kitchen_1_bedroom_1" pos="0.52 -11.923 0.05" size="0.05" rgba="0.2 0.8 0.2 0.5" group="5"/>
    <site name="door_kitchen_1_living_room_1" pos="-0.636 -2.595 0.05" size="0.05" rgba="0.2 0.8 0.2 0.5" group="5"/>
    <!-- landmarks -->
    <geom name="lm_counter_1" type="box" pos="-2.55 -11.65 0.45" size="0.3 0.9 0.45" material="lm_counter"/>
    <geom name="lm_fridge_1" type="box" pos="0.1 -9.663 0.9" size="0.35 0.375 0.9" material="lm_fridge"/>
    <geom name="lm_kitchen_table_1" type="box" pos="-1.553 -7.349 0.375" size="0.6 0.4 0.375" material="lm_kitchen_table"/>
    <geom name="lm_sofa_1" type="box" pos="-2.4 -0.159 0.4" size="0.45 1 0.4" material="lm_sofa"/>
    <geom name="lm_tv_stand_1" type="box" pos="-0.653 2.3 0.25" size="0.8 0.225 0.25" material="lm_tv_stand"/>
    <geom name="lm_bookshelf_1" type="box" pos="2.675 1.281 0.9" size="0.175 0.5 0.9" material="lm_bookshelf"/>
    <geom name="lm_armchair_1" type="box" pos="-2.425 -1.968 0.4" size="0.425 0.425 0.4" material="lm_armchair"/>
    <geom name="lm_plant_1" type="cylinder" pos="-2.6 1.485 0.55" size="0.25 0.55" material="lm_plant"/>
    <geom name="lm_bed_1" type="box" pos="6.11 -10.966 0.275" size="1 0.8 0.275" material="lm_bed"/>
    <geom name="lm_wardrobe_1" type="box" pos="0.89 -9.956 1" size="0.3 0.6 1" material="lm_wardrobe"/>
    <geom name="lm_nightstand_1" type="box" pos="1.627 -9.465 0.275" size="0.225 0.2 0.275" material="lm_nightstand"/>
    <geom name="lm_nightstand_2" type="box" pos="2.898 -12.435 0.275" size="0.225 0.2 0.275" material="lm_nightstand"/>
    <geom name="lm_cabinet_1" type="box" pos="5.944 -8.925 0.45" size="0.4 0.2 0.45" material="lm_cabinet"/>
    <geom name="lm_plant_2" type="cylinder" pos="1.355 -8.9 0.5" size="0.225 0.5" material="lm_plant"/>
    <geom name="lm_bathtub_1" type="box" pos="6.735 -0.17 0.275" size="0.375 0.8 0.275" material="lm_bathtub"/>
    <geom name="lm_sink_1" type="box" pos="3.647 2.3 0.425" size="0.3 0.225 0.425" material="lm_sink"/>
    <geom name="lm_toilet_1" type="box" pos="6.392 -2.2 0.2" size="0.2 0.325 0.2" material="lm_toilet"/>
    <geom name="lm_desk_1" type="box" pos="3.862 -5.795 0.375" size="0.7 0.35 0.375" material="lm_desk"/>
    <geom name="lm_office_chair_1" type="cylinder" pos="2.812 -5.835 0.45" size="0.25 0.45" material="lm_office_chair"/>
    <geom name="lm_bookshelf_2" type="box" pos="6.935 -5.662 0.9" size="0.175 0.5 0.9" material="lm_bookshelf"/>
    <geom name="lm_cabinet_2" type="box" pos="4.285 -2.89 0.45" size="0.4 0.225 0.45" material="lm_cabinet"/>
  </worldbody>
</mujoco>
