<!--
  Unitree Go2 quadruped, written for gaitgap from published numbers (see README.md for the source of every value).
  Primitive shapes only: no meshes, so the model needs no asset directory and can be attached from anywhere.
  Root body `base` with free joint `floating_base`. Bodies (and so qpos/qvel) run FL, FR, RL, RR; the actuators are
  declared FR, FL, RR, RL, the Unitree SDK motor order. Map joints and actuators by name, never by index.
-->
<mujoco model="go2">
  <compiler angle="radian" autolimits="true"/>

  <!-- Physics options belong to the robot; the scene composer copies them into every scene. -->
  <option timestep="0.002" integrator="Euler" solver="Newton" cone="elliptic" impratio="100"/>

  <default>
    <default class="go2">
      <joint axis="0 1 0" damping="2" armature="0.01" frictionloss="0.2" limited="true"/>
      <geom friction="0.6" margin="0.001" condim="1"/>
      <motor ctrllimited="true"/>
      <site group="5" rgba="0.9 0.2 0.2 0.4"/>
      <default class="abduction">
        <joint axis="1 0 0" range="-1.0472 1.0472"/>
        <motor ctrlrange="-23.7 23.7"/>
      </default>
      <default class="hip">
        <motor ctrlrange="-23.7 23.7"/>
        <default class="front_hip">
          <joint range="-1.5708 3.4907"/>
        </default>
        <default class="back_hip">
          <joint range="-0.5236 4.5379"/>
        </default>
      </default>
      <default class="knee">
        <joint range="-2.7227 -0.83776"/>
        <motor ctrlrange="-45.43 45.43"/>
      </default>
      <default class="visual">
        <geom group="2" contype="0" conaffinity="0" density="0" material="body"/>
      </default>
      <default class="collision">
        <geom group="3" density="0" rgba="0.3 0.6 0.9 0.5"/>
        <default class="foot">
          <geom type="sphere" size="0.022" priority="1" condim="6" friction="0.5 0.02 0.01"
            solimp="0.015 1 0.031"/>
        </default>
      </default>
    </default>
  </default>

  <asset>
    <material name="body" rgba="0.75 0.76 0.78 1"/>
    <material name="dark" rgba="0.12 0.12 0.13 1"/>
    <material name="sole" rgba="0.2 0.2 0.2 1"/>
  </asset>

  <worldbody>
    <body name="base" pos="0 0 0.445" childclass="go2">
      <inertial pos="0.021112 0 -0.005366" quat="-0.000543471 0.713435 -0.00173769 0.700719" mass="6.921"
        diaginertia="0.107027 0.0980771 0.0244531"/>
      <freejoint name="floating_base"/>
      <geom class="visual" type="box" size="0.1881 0.04675 0.057"/>
      <geom class="visual" type="cylinder" pos="0.285 0 0.01" quat="0.707107 0 0.707107 0" size="0.05 0.045"
        material="dark"/>
      <geom class="visual" type="sphere" pos="0.293 0 -0.06" size="0.047" material="dark"/>
      <geom class="collision" type="box" size="0.1881 0.04675 0.057"/>
      <geom class="collision" type="cylinder" pos="0.285 0 0.01" quat="0.707107 0 0.707107 0" size="0.05 0.045"/>
      <geom class="collision" type="sphere" pos="0.293 0 -0.06" size="0.047"/>
      <site name="imu" pos="-0.02557 0 0.04232" size="0.01"/>
      <!-- Front of the head, just outside the head cylinder. -->
      <site name="camera_mount" pos="0.335 0 0.02" size="0.01"/>
      <!-- Looks along +x of the base, pitched 15 deg down; fovy 60 is a placeholder the camera issue configures. -->
      <camera name="ego" pos="0.335 0 0.02" xyaxes="0 -1 0 0.258819 0 0.965926" fovy="60"/>
      <!-- FL: front left leg -->
      <body name="FL_hip" pos="0.1934 0.0465 0">
        <inertial pos="-0.0054 0.00194 -0.000105" quat="0.497014 0.499245 0.505462 0.498237" mass="0.678"
          diaginertia="0.00088403 0.000596003 0.000479967"/>
        <joint name="FL_hip_joint" class="abduction"/>
        <geom class="visual" type="cylinder" fromto="0 0.06 0 0 0.1 0" size="0.046" material="dark"/>
        <geom class="collision" type="cylinder" fromto="0 0.06 0 0 0.1 0" size="0.046"/>
        <body name="FL_thigh" pos="0 0.0955 0">
          <inertial pos="-0.00374 -0.0223 -0.0327" quat="0.829533 0.0847635 -0.0200632 0.551623" mass="1.152"
            diaginertia="0.00594973 0.00584149 0.000878787"/>
          <joint name="FL_thigh_joint" class="front_hip"/>
          <geom class="visual" type="box" pos="0 0 -0.1065" quat="0.707107 0 0.707107 0" size="0.1065 0.01225 0.017"/>
          <geom class="collision" type="box" pos="0 0 -0.1065" quat="0.707107 0 0.707107 0" size="0.1065 0.01225 0.017"/>
          <body name="FL_calf" pos="0 0 -0.213">
            <inertial pos="0.00629595 -0.000622121 -0.141417" quat="0.710672 0.00154099 -0.00450087 0.703508" mass="0.241352"
              diaginertia="0.0014901 0.00146356 5.31397e-05"/>
            <joint name="FL_calf_joint" class="knee"/>
            <geom class="visual" type="cylinder" fromto="-0.004 0 -0.001 0.02 0 -0.119" size="0.013" material="dark"/>
            <geom class="visual" type="cylinder" fromto="0.021 0 -0.116 0.018 0 -0.18" size="0.011" material="dark"/>
            <geom class="collision" type="cylinder" fromto="-0.004 0 -0.001 0.02 0 -0.119" size="0.012"/>
            <geom class="collision" type="cylinder" fromto="0.021 0 -0.116 0.018 0 -0.18" size="0.011"/>
            <body name="FL_foot" pos="-0.002 0 -0.213">
              <geom class="visual" type="sphere" size="0.022" material="sole"/>
              <geom name="FL_foot" class="foot"/>
              <site name="FL_foot" type="sphere" size="0.03"/>
            </body>
          </body>
        </body>
      </body>
      <!-- FR: front right leg -->
      <body name="FR_hip" pos="0.1934 -0.0465 0">
        <inertial pos="-0.0054 -0.00194 -0.000105" quat="0.497014 -0.499245 0.505462 -0.498237" mass="0.678"
          diaginertia="0.00088403 0.000596003 0.000479967"/>
        <joint name="FR_hip_joint" class="abduction"/>
        <geom class="visual" type="cylinder" fromto="0 -0.06 0 0 -0.1 0" size="0.046" material="dark"/>
        <geom class="collision" type="cylinder" fromto="0 -0.06 0 0 -0.1 0" size="0.046"/>
        <body name="FR_thigh" pos="0 -0.0955 0">
          <inertial pos="-0.00374 0.0223 -0.0327" quat="0.829533 -0.0847635 -0.0200632 -0.551623" mass="1.152"
            diaginertia="0.00594973 0.00584149 0.000878787"/>
          <joint name="FR_thigh_joint" class="front_hip"/>
          <geom class="visual" type="box" pos="0 0 -0.1065" quat="0.707107 0 0.707107 0" size="0.1065 0.01225 0.017"/>
          <geom class="collision" type="box" pos="0 0 -0.1065" quat="0.707107 0 0.707107 0" size="0.1065 0.01225 0.017"/>
          <body name="FR_calf" pos="0 0 -0.213">
            <inertial pos="0.00629595 0.000622121 -0.141417" quat="0.710672 -0.00154099 -0.00450087 -0.703508" mass="0.241352"
              diaginertia="0.0014901 0.00146356 5.31397e-05"/>
            <joint name="FR_calf_joint" class="knee"/>
            <geom class="visual" type="cylinder" fromto="-0.004 0 -0.001 0.02 0 -0.119" size="0.013" material="dark"/>
            <geom class="visual" type="cylinder" fromto="0.021 0 -0.116 0.018 0 -0.18" size="0.011" material="dark"/>
            <geom class="collision" type="cylinder" fromto="-0.004 0 -0.001 0.02 0 -0.119" size="0.012"/>
            <geom class="collision" type="cylinder" fromto="0.021 0 -0.116 0.018 0 -0.18" size="0.011"/>
            <body name="FR_foot" pos="-0.002 0 -0.213">
              <geom class="visual" type="sphere" size="0.022" material="sole"/>
              <geom name="FR_foot" class="foot"/>
              <site name="FR_foot" type="sphere" size="0.03"/>
            </body>
          </body>
        </body>
      </body>
      <!-- RL: rear left leg -->
      <body name="RL_hip" pos="-0.1934 0.0465 0">
        <inertial pos="0.0054 0.00194 -0.000105" quat="0.497014 0.499245 -0.505462 -0.498237" mass="0.678"
          diaginertia="0.00088403 0.000596003 0.000479967"/>
        <joint name="RL_hip_joint" class="abduction"/>
        <geom class="visual" type="cylinder" fromto="0 0.06 0 0 0.1 0" size="0.046" material="dark"/>
        <geom class="collision" type="cylinder" fromto="0 0.06 0 0 0.1 0" size="0.046"/>
        <body name="RL_thigh" pos="0 0.0955 0">
          <inertial pos="-0.00374 -0.0223 -0.0327" quat="0.829533 0.0847635 -0.0200632 0.551623" mass="1.152"
            diaginertia="0.00594973 0.00584149 0.000878787"/>
          <joint name="RL_thigh_joint" class="back_hip"/>
          <geom class="visual" type="box" pos="0 0 -0.1065" quat="0.707107 0 0.707107 0" size="0.1065 0.01225 0.017"/>
          <geom class="collision" type="box" pos="0 0 -0.1065" quat="0.707107 0 0.707107 0" size="0.1065 0.01225 0.017"/>
          <body name="RL_calf" pos="0 0 -0.213">
            <inertial pos="0.00629595 -0.000622121 -0.141417" quat="0.710672 0.00154099 -0.00450087 0.703508" mass="0.241352"
              diaginertia="0.0014901 0.00146356 5.31397e-05"/>
            <joint name="RL_calf_joint" class="knee"/>
            <geom class="visual" type="cylinder" fromto="-0.004 0 -0.001 0.02 0 -0.119" size="0.013" material="dark"/>
            <geom class="visual" type="cylinder" fromto="0.021 0 -0.116 0.018 0 -0.18" size="0.011" material="dark"/>
            <geom class="collision" type="cylinder" fromto="-0.004 0 -0.001 0.02 0 -0.119" size="0.012"/>
            <geom class="collision" type="cylinder" fromto="0.021 0 -0.116 0.018 0 -0.18" size="0.011"/>
            <body name="RL_foot" pos="-0.002 0 -0.213">
              <geom class="visual" type="sphere" size="0.022" material="sole"/>
              <geom name="RL_foot" class="foot"/>
              <site name="RL_foot" type="sphere" size="0.03"/>
            </body>
          </body>
        </body>
      </body>
      <!-- RR: rear right leg -->
      <body name="RR_hip" pos="-0.1934 -0.0465 0">
        <inertial pos="0.0054 -0.00194 -0.000105" quat="0.497014 -0.499245 -0.505462 0.498237" mass="0.678"
          diaginertia="0.00088403 0.000596003 0.000479967"/>
        <joint name="RR_hip_joint" class="abduction"/>
        <geom class="visual" type="cylinder" fromto="0 -0.06 0 0 -0.1 0" size="0.046" material="dark"/>
        <geom class="collision" type="cylinder" fromto="0 -0.06 0 0 -0.1 0" size="0.046"/>
        <body name="RR_thigh" pos="0 -0.0955 0">
          <inertial pos="-0.00374 0.0223 -0.0327" quat="0.829533 -0.0847635 -0.0200632 -0.551623" mass="1.152"
            diaginertia="0.00594973 0.00584149 0.000878787"/>
          <joint name="RR_thigh_joint" class="back_hip"/>
          <geom class="visual" type="box" pos="0 0 -0.1065" quat="0.707107 0 0.707107 0" size="0.1065 0.01225 0.017"/>
          <geom class="collision" type="box" pos="0 0 -0.1065" quat="0.707107 0 0.707107 0" size="0.1065 0.01225 0.017"/>
          <body name="RR_calf" pos="0 0 -0.213">
            <inertial pos="0.00629595 0.000622121 -0.141417" quat="0.710672 -0.00154099 -0.00450087 -0.703508" mass="0.241352"
              diaginertia="0.0014901 0.00146356 5.31397e-05"/>
            <joint name="RR_calf_joint" class="knee"/>
            <geom class="visual" type="cylinder" fromto="-0.004 0 -0.001 0.02 0 -0.119" size="0.013" material="dark"/>
            <geom class="visual" type="cylinder" fromto="0.021 0 -0.116 0.018 0 -0.18" size="0.011" material="dark"/>
            <geom class="collision" type="cylinder" fromto="-0.004 0 -0.001 0.02 0 -0.119" size="0.012"/>
            <geom class="collision" type="cylinder" fromto="0.021 0 -0.116 0.018 0 -0.18" size="0.011"/>
            <body name="RR_foot" pos="-0.002 0 -0.213">
              <geom class="visual" type="sphere" size="0.022" material="sole"/>
              <geom name="RR_foot" class="foot"/>
              <site name="RR_foot" type="sphere" size="0.03"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <!-- Unitree SDK motor order FR, FL, RR, RL (hip, thigh, calf): NOT the joint (qpos) order. -->
  <actuator>
    <motor class="abduction" name="FR_hip" joint="FR_hip_joint"/>
    <motor class="hip" name="FR_thigh" joint="FR_thigh_joint"/>
    <motor class="knee" name="FR_calf" joint="FR_calf_joint"/>
    <motor class="abduction" name="FL_hip" joint="FL_hip_joint"/>
    <motor class="hip" name="FL_thigh" joint="FL_thigh_joint"/>
    <motor class="knee" name="FL_calf" joint="FL_calf_joint"/>
    <motor class="abduction" name="RR_hip" joint="RR_hip_joint"/>
    <motor class="hip" name="RR_thigh" joint="RR_thigh_joint"/>
    <motor class="knee" name="RR_calf" joint="RR_calf_joint"/>
    <motor class="abduction" name="RL_hip" joint="RL_hip_joint"/>
    <motor class="hip" name="RL_thigh" joint="RL_thigh_joint"/>
    <motor class="knee" name="RL_calf" joint="RL_calf_joint"/>
  </actuator>

  <sensor>
    <framequat name="imu_quat" objtype="site" objname="imu"/>
    <gyro name="imu_gyro" site="imu"/>
    <accelerometer name="imu_acc" site="imu"/>
    <subtreecom name="com_pos" body="base"/>
    <subtreelinvel name="com_vel" body="base"/>
    <touch name="FL_foot_touch" site="FL_foot"/>
    <touch name="FR_foot_touch" site="FR_foot"/>
    <touch name="RL_foot_touch" site="RL_foot"/>
    <touch name="RR_foot_touch" site="RR_foot"/>
  </sensor>

  <keyframe>
    <!-- each leg (hip, thigh, calf) = (0, 0.9, -1.8), in qpos order FL, FR, RL, RR. At base z 0.2884 the foot
         spheres just touch z = 0; the soft foot contact (solimp 0.015 1 0.031) settles 2.1 cm into the floor under
         the robot's weight, so the keyframe starts there, at 0.267 (the source model's keyframe uses 0.27). -->
    <key name="home" qpos="
      0 0 0.267 1 0 0 0
      0 0.9 -1.8
      0 0.9 -1.8
      0 0.9 -1.8
      0 0.9 -1.8"/>
  </keyframe>
</mujoco>
