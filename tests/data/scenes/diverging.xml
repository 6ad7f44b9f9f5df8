<!--
  A world that blows up: the flat floor plus a 1 g ball on a vertical slide joint whose spring (1e9 N/m) is explicit
  in MuJoCo's integrators, far past the stable limit at the robots' 2 ms step (sqrt(k/m)·dt = 2000 ≫ 2). Its
  start 0.1 m off the spring's rest length makes qpos and qvel grow a million-fold per physics step: past 1e10
  (MuJoCo's "unstable") within the first control tick, deterministically. Used by tests/divergence.rs. The ball is
  behind the start, out of every path.
-->
<mujoco model="diverging">
  <compiler angle="radian"/>
  <worldbody>
    <light name="sun" pos="0 0 3.5" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" friction="1.0 0.005 0.0001"/>
    <body name="stiff_spring" pos="-5 -5 0.5">
      <joint name="stiff_slide" type="slide" axis="0 0 1" stiffness="1e9" springref="0.1"/>
      <geom name="stiff_ball" type="sphere" size="0.05" mass="0.001" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
</mujoco>
