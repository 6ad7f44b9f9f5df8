<!--
  Unitree H1 humanoid, written for gaitgap from published numbers (see README.md for the source of every value).
  Primitive shapes only: no meshes, so the model needs no asset directory and can be attached from anywhere.
  Root body `pelvis` with free joint `floating_base`; 19 torque motors named as Unitree's joints.
-->
<mujoco model="h1">
  <compiler angle="radian" autolimits="true"/>

  <!-- Physics options belong to the robot; the scene composer copies them into every scene. -->
  <option timestep="0.002" integrator="Euler" solver="Newton" cone="pyramidal"/>

  <default>
    <default class="h1">
      <joint damping="1" armature="0.1" frictionloss="0" limited="true"/>
      <motor ctrllimited="true"/>
      <site group="5" rgba="0.9 0.2 0.2 0.4"/>
      <default class="hip">
        <joint range="-0.43 0.43"/>
        <motor ctrlrange="-200 200"/>
      </default>
      <default class="knee">
        <joint axis="0 1 0" range="-0.26 2.05"/>
        <motor ctrlrange="-300 300"/>
      </default>
      <default class="ankle">
        <joint axis="0 1 0" range="-0.87 0.52"/>
        <motor ctrlrange="-40 40"/>
      </default>
      <default class="torso">
        <joint axis="0 0 1" range="-2.35 2.35"/>
        <motor ctrlrange="-200 200"/>
      </default>
      <default class="shoulder">
        <motor ctrlrange="-40 40"/>
        <default class="shoulder_yaw">
          <joint axis="0 0 1"/>
          <motor ctrlrange="-18 18"/>
        </default>
      </default>
      <default class="elbow">
        <joint axis="0 1 0" range="-1.25 2.61"/>
        <motor ctrlrange="-18 18"/>
      </default>
      <default class="visual">
        <geom group="2" contype="0" conaffinity="0" density="0" material="body"/>
      </default>
      <default class="collision">
        <geom group="3" density="0" rgba="0.3 0.6 0.9 0.5"/>
        <default class="foot">
          <geom type="capsule" size="0.014" friction="1.0 0.005 0.0001"/>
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
    <body name="pelvis" pos="0 0 1.06" childclass="h1">
      <inertial pos="-0.0002 4e-05 -0.04522" quat="0.498303 0.499454 -0.500496 0.501741" mass="5.39"
        diaginertia="0.0490211 0.0445821 0.00824619"/>
      <freejoint name="floating_base"/>
      <geom class="visual" type="capsule" fromto="0 -0.1 -0.05 0 0.1 -0.05" size="0.05" material="dark"/>
      <geom class="collision" type="capsule" fromto="0 -0.1 -0.05 0 0.1 -0.05" size="0.05"/>

      <!-- left leg -->
      <body name="left_hip_yaw_link" pos="0 0.0875 -0.1742">
        <inertial pos="-0.04923 0.0001 0.0072" quat="0.69699 0.219193 0.233287 0.641667" mass="2.244"
          diaginertia="0.00304494 0.00296885 0.00189201"/>
        <joint name="left_hip_yaw" class="hip" axis="0 0 1"/>
        <geom class="visual" type="cylinder" fromto="-0.067 -0.035 0 -0.067 0.035 0" size="0.06" material="dark"/>
        <geom class="collision" type="cylinder" fromto="-0.067 -0.035 0 -0.067 0.035 0" size="0.06"/>
        <body name="left_hip_roll_link" pos="0.039468 0 0">
          <inertial pos="-0.0058 -0.00319 -9e-05" quat="0.0438242 0.70721 -0.0729075 0.701867" mass="2.232"
            diaginertia="0.00243264 0.00225325 0.00205492"/>
          <joint name="left_hip_roll" class="hip" axis="1 0 0"/>
          <geom class="visual" type="cylinder" fromto="0 -0.05 0 0 0.01 0" size="0.05" material="dark"/>
          <geom class="collision" type="cylinder" fromto="0 -0.05 0 0 0.01 0" size="0.05"/>
          <body name="left_hip_pitch_link" pos="0 0.11536 0">
            <inertial pos="0.00746 -0.02346 -0.08193" quat="0.979828 0.0513522 -0.0169854 -0.192382" mass="4.152"
              diaginertia="0.0829503 0.0821457 0.00510909"/>
            <joint name="left_hip_pitch" class="hip" axis="0 1 0" range="-1.57 1.57"/>
            <geom class="visual" type="capsule" fromto="0 0 0.02 0 0 -0.4" size="0.05"/>
            <geom class="visual" type="cylinder" fromto="0 -0.09 0 0 -0.05 0" size="0.05" material="dark"/>
            <geom class="collision" type="capsule" fromto="0.02 0 -0.4 0.02 0 0.02" size="0.03"/>
            <geom class="collision" type="capsule" fromto="-0.02 0 -0.4 -0.02 0 0.02" size="0.03"/>
            <geom class="collision" type="cylinder" fromto="0 -0.09 0 0 -0.05 0" size="0.05"/>
            <body name="left_knee_link" pos="0 0 -0.4">
              <inertial pos="-0.00136 -0.00512 -0.1384" quat="0.626132 -0.034227 -0.0416277 0.777852" mass="1.721"
                diaginertia="0.0125237 0.0123104 0.0019428"/>
              <joint name="left_knee" class="knee"/>
              <geom class="visual" type="capsule" fromto="0.02 0 -0.4 0.02 0 0" size="0.025"/>
              <geom class="visual" type="sphere" pos="0 0 -0.115" size="0.05"/>
              <geom class="collision" type="capsule" fromto="0.02 0 -0.4 0.02 0 0" size="0.025"/>
              <geom class="collision" type="sphere" pos="0 0 -0.115" size="0.05"/>
              <body name="left_ankle_link" pos="0 0 -0.4">
                <inertial pos="0.06722 0.00015 -0.04497" quat="0.489101 0.503197 0.565782 0.432972" mass="0.446"
                  diaginertia="0.00220848 0.00218961 0.000214202"/>
                <joint name="left_ankle" class="ankle"/>
                <geom class="visual" type="box" pos="0.0525 0 -0.045" size="0.1 0.035 0.02" material="sole"/>
                <geom name="left_foot1" class="foot" fromto="-0.035 0 -0.056 0.02 0 -0.045"/>
                <geom name="left_foot2" class="foot" fromto="0.02 0 -0.045 0.115 0 -0.056"/>
                <geom name="left_foot3" class="foot" fromto="0.14 -0.03 -0.056 0.14 0.03 -0.056"/>
                <site name="left_foot" type="box" pos="0.0525 0 -0.05" size="0.11 0.05 0.025"/>
              </body>
            </body>
          </body>
        </body>
      </body>

      <!-- right leg: the left leg mirrored in y -->
      <body name="right_hip_yaw_link" pos="0 -0.0875 -0.1742">
        <inertial pos="-0.04923 -0.0001 0.0072" quat="0.69699 -0.219193 0.233287 -0.641667" mass="2.244"
          diaginertia="0.00304494 0.00296885 0.00189201"/>
        <joint name="right_hip_yaw" class="hip" axis="0 0 1"/>
        <geom class="visual" type="cylinder" fromto="-0.067 -0.035 0 -0.067 0.035 0" size="0.06" material="dark"/>
        <geom class="collision" type="cylinder" fromto="-0.067 -0.035 0 -0.067 0.035 0" size="0.06"/>
        <body name="right_hip_roll_link" pos="0.039468 0 0">
          <inertial pos="-0.0058 0.00319 -9e-05" quat="0.0438242 -0.70721 -0.0729075 -0.701867" mass="2.232"
            diaginertia="0.00243264 0.00225325 0.00205492"/>
          <joint name="right_hip_roll" class="hip" axis="1 0 0"/>
          <geom class="visual" type="cylinder" fromto="0 -0.01 0 0 0.05 0" size="0.05" material="dark"/>
          <geom class="collision" type="cylinder" fromto="0 -0.01 0 0 0.05 0" size="0.05"/>
          <body name="right_hip_pitch_link" pos="0 -0.11536 0">
            <inertial pos="0.00746 0.02346 -0.08193" quat="0.979828 -0.0513522 -0.0169854 0.192382" mass="4.152"
              diaginertia="0.0829503 0.0821457 0.00510909"/>
            <joint name="right_hip_pitch" class="hip" axis="0 1 0" range="-1.57 1.57"/>
            <geom class="visual" type="capsule" fromto="0 0 0.02 0 0 -0.4" size="0.05"/>
            <geom class="visual" type="cylinder" fromto="0 0.05 0 0 0.09 0" size="0.05" material="dark"/>
            <geom class="collision" type="capsule" fromto="0.02 0 -0.4 0.02 0 0.02" size="0.03"/>
            <geom class="collision" type="capsule" fromto="-0.02 0 -0.4 -0.02 0 0.02" size="0.03"/>
            <geom class="collision" type="cylinder" fromto="0 0.05 0 0 0.09 0" size="0.05"/>
            <body name="right_knee_link" pos="0 0 -0.4">
              <inertial pos="-0.00136 0.00512 -0.1384" quat="0.626132 0.034227 -0.0416277 -0.777852" mass="1.721"
                diaginertia="0.0125237 0.0123104 0.0019428"/>
              <joint name="right_knee" class="knee"/>
              <geom class="visual" type="capsule" fromto="0.02 0 -0.4 0.02 0 0" size="0.025"/>
              <geom class="visual" type="sphere" pos="0 0 -0.115" size="0.05"/>
              <geom class="collision" type="capsule" fromto="0.02 0 -0.4 0.02 0 0" size="0.025"/>
              <geom class="collision" type="sphere" pos="0 0 -0.115" size="0.05"/>
              <body name="right_ankle_link" pos="0 0 -0.4">
                <inertial pos="0.06722 -0.00015 -0.04497" quat="0.489101 -0.503197 0.565782 -0.432972" mass="0.446"
                  diaginertia="0.00220848 0.00218961 0.000214202"/>
                <joint name="right_ankle" class="ankle"/>
                <geom class="visual" type="box" pos="0.0525 0 -0.045" size="0.1 0.035 0.02" material="sole"/>
                <geom name="right_foot1" class="foot" fromto="-0.035 0 -0.056 0.02 0 -0.045"/>
                <geom name="right_foot2" class="foot" fromto="0.02 0 -0.045 0.115 0 -0.056"/>
                <geom name="right_foot3" class="foot" fromto="0.14 -0.03 -0.056 0.14 0.03 -0.056"/>
                <site name="right_foot" type="box" pos="0.0525 0 -0.05" size="0.11 0.05 0.025"/>
              </body>
            </body>
          </body>
        </body>
      </body>

      <!-- upper body -->
      <body name="torso_link">
        <inertial pos="0.000489 0.002797 0.20484" quat="0.999989 -0.00130808 -0.00282289 -0.00349105" mass="17.789"
          diaginertia="0.487315 0.409628 0.127837"/>
        <joint name="torso" class="torso"/>
        <geom class="visual" type="box" pos="0 0 0.25" size="0.07 0.1 0.22"/>
        <geom class="visual" type="capsule" fromto="0.05 0 0.6 0.05 0 0.68" size="0.06" material="dark"/>
        <geom class="visual" type="sphere" pos="0.045 0 0.68" size="0.073" material="dark"/>
        <geom class="collision" type="box" pos="0 0 0.25" size="0.07 0.1 0.22"/>
        <geom class="collision" type="capsule" fromto="0.05 0 0.6 0.05 0 0.68" size="0.06"/>
        <geom class="collision" type="sphere" pos="0.045 0 0.68" size="0.073"/>
        <site name="imu" pos="-0.04452 -0.01891 0.27756" size="0.01"/>
        <!-- Forward-looking camera on the chest front, 1.25 m above the floor in the home pose (VLN-PE's H1 camera). -->
        <site name="camera_mount" pos="0.08 0 0.275" size="0.01"/>
        <!-- Looks along +x of the torso, pitched 30 deg down; fovy 63.4 = the vertical field of a 640x480 HFOV-79 camera. -->
        <camera name="ego" pos="0.08 0 0.275" xyaxes="0 -1 0 0.5 0 0.866025" fovy="63.4"/>

        <!-- left arm -->
        <body name="left_shoulder_pitch_link" pos="0.0055 0.15535 0.42999" quat="0.976296 0.216438 0 0">
          <inertial pos="0.005045 0.053657 -0.015715" quat="0.814858 0.579236 -0.0201072 -0.00936488" mass="1.033"
            diaginertia="0.00129936 0.000987113 0.000858198"/>
          <joint name="left_shoulder_pitch" class="shoulder" axis="0 1 0" range="-2.87 2.87"/>
          <geom class="visual" type="cylinder" fromto="0 0.03 0 0 0.07 0" size="0.04" material="dark"/>
          <body name="left_shoulder_roll_link" pos="-0.0055 0.0565 -0.0165" quat="0.976296 -0.216438 0 0">
            <inertial pos="0.000679 0.00115 -0.094076" quat="0.732491 0.00917179 0.0766656 0.676384" mass="0.793"
              diaginertia="0.00170388 0.00158256 0.00100336"/>
            <joint name="left_shoulder_roll" class="shoulder" axis="1 0 0" range="-0.34 3.11"/>
            <body name="left_shoulder_yaw_link" pos="0 0 -0.1343">
              <inertial pos="0.01365 0.002767 -0.16266" quat="0.703042 -0.0331229 -0.0473362 0.708798" mass="0.839"
                diaginertia="0.00408038 0.00370367 0.000622687"/>
              <joint name="left_shoulder_yaw" class="shoulder_yaw" range="-1.3 4.45"/>
              <geom class="visual" type="capsule" fromto="0 0 0.15 0 0 -0.2" size="0.03"/>
              <geom class="collision" type="capsule" fromto="0 0 0.15 0 0 -0.2" size="0.03"/>
              <body name="left_elbow_link" pos="0.0185 0 -0.198">
                <inertial pos="0.15908 -0.000144 -0.015776" quat="0.0765232 0.720327 0.0853116 0.684102" mass="0.669"
                  diaginertia="0.00601829 0.00600579 0.000408305"/>
                <joint name="left_elbow" class="elbow"/>
                <geom class="visual" type="capsule" fromto="0 0 0 0.28 0 -0.015" size="0.025"/>
                <geom class="visual" type="sphere" pos="0.28 0 -0.015" size="0.033" material="dark"/>
                <geom class="collision" type="capsule" fromto="0 0 0 0.28 0 -0.015" size="0.025"/>
                <geom class="collision" type="sphere" pos="0.28 0 -0.015" size="0.033"/>
              </body>
            </body>
          </body>
        </body>

        <!-- right arm: the left arm mirrored in y (roll and yaw ranges mirrored too) -->
        <body name="right_shoulder_pitch_link" pos="0.0055 -0.15535 0.42999" quat="0.976296 -0.216438 0 0">
          <inertial pos="0.005045 -0.053657 -0.015715" quat="0.814858 -0.579236 -0.0201072 0.00936488" mass="1.033"
            diaginertia="0.00129936 0.000987113 0.000858198"/>
          <joint name="right_shoulder_pitch" class="shoulder" axis="0 1 0" range="-2.87 2.87"/>
          <geom class="visual" type="cylinder" fromto="0 -0.07 0 0 -0.03 0" size="0.04" material="dark"/>
          <body name="right_shoulder_roll_link" pos="-0.0055 -0.0565 -0.0165" quat="0.976296 0.216438 0 0">
            <inertial pos="0.000679 -0.00115 -0.094076" quat="0.732491 -0.00917179 0.0766656 -0.676384" mass="0.793"
              diaginertia="0.00170388 0.00158256 0.00100336"/>
            <joint name="right_shoulder_roll" class="shoulder" axis="1 0 0" range="-3.11 0.34"/>
            <body name="right_shoulder_yaw_link" pos="0 0 -0.1343">
              <inertial pos="0.01365 -0.002767 -0.16266" quat="0.703042 0.0331229 -0.0473362 -0.708798" mass="0.839"
                diaginertia="0.00408038 0.00370367 0.000622687"/>
              <joint name="right_shoulder_yaw" class="shoulder_yaw" range="-4.45 1.3"/>
              <geom class="visual" type="capsule" fromto="0 0 0.15 0 0 -0.2" size="0.03"/>
              <geom class="collision" type="capsule" fromto="0 0 0.15 0 0 -0.2" size="0.03"/>
              <body name="right_elbow_link" pos="0.0185 0 -0.198">
                <inertial pos="0.15908 0.000144 -0.015776" quat="0.0765232 -0.720327 0.0853116 -0.684102" mass="0.669"
                  diaginertia="0.00601829 0.00600579 0.000408305"/>
                <joint name="right_elbow" class="elbow"/>
                <geom class="visual" type="capsule" fromto="0 0 0 0.28 0 -0.015" size="0.025"/>
                <geom class="visual" type="sphere" pos="0.28 0 -0.015" size="0.033" material="dark"/>
                <geom class="collision" type="capsule" fromto="0 0 0 0.28 0 -0.015" size="0.025"/>
                <geom class="collision" type="sphere" pos="0.28 0 -0.015" size="0.033"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <!-- Parent-child pairs are excluded by MuJoCo. Also excluded: torso against the shoulder roll links (as in the
       source model), and hip yaw against hip pitch links, whose motor cylinders overlap by 3.5 mm by construction. -->
  <contact>
    <exclude body1="torso_link" body2="left_shoulder_roll_link"/>
    <exclude body1="torso_link" body2="right_shoulder_roll_link"/>
    <exclude body1="left_hip_yaw_link" body2="left_hip_pitch_link"/>
    <exclude body1="right_hip_yaw_link" body2="right_hip_pitch_link"/>
  </contact>

  <!-- Unitree's joint names; torque limits as ctrlrange (per class). Declared in qpos order. -->
  <actuator>
    <motor class="hip" name="left_hip_yaw" joint="left_hip_yaw"/>
    <motor class="hip" name="left_hip_roll" joint="left_hip_roll"/>
    <motor class="hip" name="left_hip_pitch" joint="left_hip_pitch"/>
    <motor class="knee" name="left_knee" joint="left_knee"/>
    <motor class="ankle" name="left_ankle" joint="left_ankle"/>
    <motor class="hip" name="right_hip_yaw" joint="right_hip_yaw"/>
    <motor class="hip" name="right_hip_roll" joint="right_hip_roll"/>
    <motor class="hip" name="right_hip_pitch" joint="right_hip_pitch"/>
    <motor class="knee" name="right_knee" joint="right_knee"/>
    <motor class="ankle" name="right_ankle" joint="right_ankle"/>
    <motor class="torso" name="torso" joint="torso"/>
    <motor class="shoulder" name="left_shoulder_pitch" joint="left_shoulder_pitch"/>
    <motor class="shoulder" name="left_shoulder_roll" joint="left_shoulder_roll"/>
    <motor class="shoulder_yaw" name="left_shoulder_yaw" joint="left_shoulder_yaw"/>
    <motor class="elbow" name="left_elbow" joint="left_elbow"/>
    <motor class="shoulder" name="right_shoulder_pitch" joint="right_shoulder_pitch"/>
    <motor class="shoulder" name="right_shoulder_roll" joint="right_shoulder_roll"/>
    <motor class="shoulder_yaw" name="right_shoulder_yaw" joint="right_shoulder_yaw"/>
    <motor class="elbow" name="right_elbow" joint="right_elbow"/>
  </actuator>

  <sensor>
    <framequat name="imu_quat" objtype="site" objname="imu"/>
    <gyro name="imu_gyro" site="imu"/>
    <accelerometer name="imu_acc" site="imu"/>
    <subtreecom name="com_pos" body="pelvis"/>
    <subtreelinvel name="com_vel" body="pelvis"/>
    <touch name="left_foot_touch" site="left_foot"/>
    <touch name="right_foot_touch" site="right_foot"/>
  </sensor>

  <keyframe>
    <!-- legs (yaw, roll, pitch, knee, ankle) = (0, 0, -0.267, 0.8, -0.543), torso 0, arms (0, +-0.2, 0, 1.14);
         pelvis height puts the lowest sole point on z = 0. -->
    <key name="home" qpos="
      0 0 0.97488 1 0 0 0
      0 0 -0.267 0.8 -0.543
      0 0 -0.267 0.8 -0.543
      0
      0 0.2 0 1.14
      0 -0.2 0 1.14"/>
  </keyframe>
</mujoco>
