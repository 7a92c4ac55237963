<mujoco model="seed_arm">
  <compiler angle="radian" eulerseq="zyx" autolimits="true"/>
  <default>
    <default class="arm"><joint axis="0 1 0" range="-1 1"/><geom type="capsule" size="0.02"/>
      <default class="finger"><joint type="slide" range="0 0.04"/></default>
    </default>
  </default>
  <asset><mesh file="base.stl"/></asset>
  <worldbody>
    <geom type="plane" size="1 1 0.1"/>
    <body name="base" pos="0 0 0.5" euler="0.1 0.2 0.3" childclass="arm">
      <freejoint name="root"/>
      <geom type="mesh" mesh="base"/>
      <frame pos="0 0 0.1" xyaxes="1 0 0 0 1 0">
        <body name="upper" zaxis="0 0.2 1">
          <joint name="shoulder" pos="0 0 0.05" ref="0.1"/>
          <geom fromto="0 0 0 0 0 0.3"/>
          <site name="elbow" pos="0 0 0.3" quat="1 0 0 0"/>
          <body name="hand" pos="0 0 0.3" axisangle="1 0 0 0.5">
            <joint name="wrist" axis="0 0 1" range="-2 2"/>
            <joint name="finger_a" class="finger"/>
            <joint name="finger_b" class="finger" axis="0 -1 0"/>
            <site name="tcp" fromto="0 0 0 0 0 0.1"/>
          </body>
        </body>
      </frame>
    </body>
  </worldbody>
  <equality><joint joint1="finger_b" joint2="finger_a" polycoef="0 1 0 0 0"/></equality>
</mujoco>
