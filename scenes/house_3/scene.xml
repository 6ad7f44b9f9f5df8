<!--
  gaitgap generated house house_3 (seed 7, index 3): 6 rooms, 6 doorways, 25 landmarks.
  Written by gaitgap::scenegen; labels.json beside it names rooms, doorways and landmarks. World only: robots are
  attached by python_bridge/gaitgap_sim/scene.py. The origin is the centre of room living_room_1, a free spot.
-->
<mujoco model="house_3">
  <compiler angle="radian"/>

  <statistic center="3.585 4.3 1" extent="9.902"/>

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
    <light name="sun" pos="3.585 4.3 6" dir="0 0 -1" directional="true"/>
    <light name="fill" pos="5.585 2.3 3" dir="-0.5 0.5 -1" diffuse="0.3 0.3 0.3" castshadow="false"/>
    <camera name="overhead" pos="3.585 4.3 20.714" xyaxes="1 0 0 0 1 0"/>
    <!-- drawn as a 100 m square with a 2 m grid (an infinite plane costs software GL twice the frame time); collisions treat every plane as infinite. friction 1.0 (sliding). -->
    <geom name="floor" type="plane" size="50 50 2" material="floor" friction="1.0 0.005 0.0001"/>
    <!-- walls: 0.1 m thick, 2.5 m high, doorways cut out -->
    <geom name="wall_1" type="box" pos="3.585 -3.45 1.25" size="6.1 0.05 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_2" type="box" pos="3.585 12.05 1.25" size="6.1 0.05 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_3" type="box" pos="-2.465 4.3 1.25" size="0.05 7.8 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_4" type="box" pos="9.635 4.3 1.25" size="0.05 7.8 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_5" type="box" pos="2.465 2.4405 1.25" size="0.05 5.9405 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_6" type="box" pos="2.465 10.8775 1.25" size="0.05 1.2225 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_7" type="box" pos="2.8438 4.82 1.25" size="0.4288 0.05 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_8" type="box" pos="5.5055 4.82 1.25" size="1.114 0.05 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_9" type="box" pos="8.8598 4.82 1.25" size="0.8253 0.05 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_10" type="box" pos="-1.8248 3.45 1.25" size="0.6902 0.05 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_11" type="box" pos="1.4337 3.45 1.25" size="1.0812 0.05 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_12" type="box" pos="6.135 -3.1085 1.25" size="0.05 0.3915 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_13" type="box" pos="6.135 1.7935 1.25" size="0.05 3.0765 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_14" type="box" pos="5.225 6.8385 1.25" size="0.05 2.0685 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <geom name="wall_15" type="box" pos="5.225 11.1505 1.25" size="0.05 0.9495 1.25" material="wall" friction="1.0 0.005 0.0001"/>
    <!-- doorway markers (no collision) -->
    <site name="door_bedroom_1_hallway_1" pos="3.832 4.82 0.05" size="0.05" rgba="0.2 0.8 0.2 0.5" group="5"/>
    <site name="door_living_room_1_office_1" pos="-0.391 3.45 0.05" size="0.05" rgba="0.2 0.8 0.2 0.5" group="5"/>
    <site name="door_hallway_1_office_1" pos="2.465 9.018 0.05" size="0.05" rgba="0.2 0.8 0.2 0.5" group="5"/>
    <site name="door_bedroom_1_bathroom_1" pos="6.135 -2 0.05" size="0.05" rgba="0.2 0.8 0.2 0.5" group="5"/>
    <site name="door_bathroom_1_dining_room_1" pos="7.327 4.82 0.05" size="0.05" rgba="0.2 0.8 0.2 0.5" group="5"/>
    <site name="door_hallway_1_dining_room_1" pos="5.225 9.554 0.05" size="0.05" rgba="0.2 0.8 0.2 0.5" group="5"/>
    <!-- landmarks -->
    <geom name="lm_sofa_1" type="box" pos="1.207 -2.93 0.4" size="1 0.45 0.4" material="lm_sofa"/>
    <geom name="lm_tv_stand_1" type="box" pos="-2.17 2.529 0.25" size="0.225 0.8 0.25" material="lm_tv_stand"/>
    <geom name="lm_bookshelf_1" type="box" pos="-0.541 -3.205 0.9" size="0.5 0.175 0.9" material="lm_bookshelf"/>
    <geom name="lm_armchair_1" type="box" pos="1.829 2.955 0.4" size="0.425 0.425 0.4" material="lm_armchair"/>
    <geom name="lm_armchair_2" type="box" pos="-1.97 -1.73 0.4" size="0.425 0.425 0.4" material="lm_armchair"/>
    <geom name="lm_plant_1" type="cylinder" pos="2.145 -1.775 0.55" size="0.25 0.55" material="lm_plant"/>
    <geom name="lm_bed_1" type="box" pos="3.386 -2.38 0.275" size="0.8 1 0.275" material="lm_bed"/>
    <geom name="lm_wardrobe_1" type="box" pos="5.765 2.727 1" size="0.3 0.6 1" material="lm_wardrobe"/>
    <geom name="lm_nightstand_1" type="box" pos="2.735 2.623 0.275" size="0.2 0.225 0.275" material="lm_nightstand"/>
    <geom name="lm_nightstand_2" type="box" pos="5.78 4.55 0.275" size="0.225 0.2 0.275" material="lm_nightstand"/>
    <geom name="lm_cabinet_1" type="box" pos="3.603 11.78 0.45" size="0.4 0.2 0.45" material="lm_cabinet"/>
    <geom name="lm_plant_2" type="cylinder" pos="2.76 5.552 0.5" size="0.225 0.5" material="lm_plant"/>
    <geom name="lm_plant_3" type="cylinder" pos="2.76 7.772 0.5" size="0.225 0.5" material="lm_plant"/>
    <geom name="lm_desk_1" type="box" pos="0.08 11.63 0.375" size="0.7 0.35 0.375" material="lm_desk"/>
    <geom name="lm_office_chair_1" type="cylinder" pos="1.13 11.707 0.45" size="0.25 0.45" material="lm_office_chair"/>
    <geom name="lm_bookshelf_2" type="box" pos="2.22 7.749 0.9" size="0.175 0.5 0.9" material="lm_bookshelf"/>
    <geom name="lm_bathtub_1" type="box" pos="9.19 3.859 0.275" size="0.375 0.8 0.275" material="lm_bathtub"/>
    <geom name="lm_sink_1" type="box" pos="9.34 0.377 0.425" size="0.225 0.3 0.425" material="lm_sink"/>
    <geom name="lm_toilet_1" type="box" pos="8.484 4.425 0.2" size="0.2 0.325 0.2" material="lm_toilet"/>
    <geom name="lm_dining_table_1" type="box" pos="7.909 9.014 0.375" size="0.45 0.8 0.375" material="lm_dining_table"/>
    <geom name="lm_dining_chair_1" type="box" pos="8.684 9.165 0.45" size="0.225 0.225 0.45" material="lm_dining_chair"/>
    <geom name="lm_dining_chair_2" type="box" pos="7.765 10.139 0.45" size="0.225 0.225 0.45" material="lm_dining_chair"/>
    <geom name="lm_dining_chair_3" type="box" pos="7.134 9.272 0.45" size="0.225 0.225 0.45" material="lm_dining_chair"/>
    <geom name="lm_cabinet_2" type="box" pos="5.52 8.179 0.45" size="0.225 0.6 0.45" material="lm_cabinet"/>
    <geom name="lm_plant_4" type="cylinder" pos="5.52 10.718 0.5" size="0.225 0.5" material="lm_plant"/>
  </worldbody>
</mujoco>
