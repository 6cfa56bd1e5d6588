<mujoco model="ar10">
  <!--
    Active8 Robots AR10 right hand, 10 actuated joints, OptoForce-like domes on the
    thumb, index and middle tips. Palm fixed to the world, mounted palm-down.
    Kinematics, joint names and limits: Active8Robots/AR10 ROS package (ar10.urdf,
    joint_limits.yaml); see README.md for every number and its source.

    Palm frame (body "palm"): z toward the fingertips, y out of the palm (the side the
    fingers flex to), x from the index toward the little finger.
  -->
  <compiler angle="radian" autolimits="true"/>

  <option timestep="0.004" integrator="implicitfast" cone="elliptic" impratio="10"
          noslip_iterations="2"/>

  <default>
    <default class="ar10">
      <joint type="hinge" damping="0.3" armature="0.0005"/>
      <position kp="5" forcerange="-0.6 0.6"/>
      <geom type="capsule" density="1200" friction="0.8 0.005 0.0001" rgba="0.16 0.22 0.45 1"/>
      <site group="4" size="0.002"/>

      <!-- Joint classes: range and ctrlrange are set together. Bodies are drawn at
           the lower (open) limit, which is also each joint's ref, so qpos0 is the
           open hand and lies inside every range. -->
      <default class="finger_mcp">
        <joint axis="-1 0 0" range="0.17 1.57" ref="0.17"/>
        <position ctrlrange="0.17 1.57"/>
      </default>
      <default class="finger_pip">
        <joint axis="-1 0 0" range="0.17 1.57" ref="0.17"/>
        <position ctrlrange="0.17 1.57"/>
      </default>
      <default class="thumb_rot">
        <joint range="0.85 2.15" ref="0.85"/>
        <position ctrlrange="0.85 2.15"/>
      </default>
      <default class="thumb_flex">
        <joint range="0.34 1.5" ref="0.34"/>
        <position ctrlrange="0.34 1.5"/>
      </default>

      <default class="palm">
        <geom type="box" rgba="0.12 0.14 0.2 1"/>
      </default>
      <default class="phalanx">
        <geom size="0.007"/>
      </default>
      <default class="fingertip">
        <geom size="0.0075" rgba="0.08 0.08 0.08 1"/>
      </default>
      <default class="sensor_housing">
        <geom type="cylinder" size="0.0095" mass="0.006" rgba="0.55 0.55 0.58 1"/>
      </default>
      <!-- Silicone dome: soft, ramped impedance (d0 = 0 at first touch, 0.95 at 2 mm)
           so grip force grows smoothly with closure; priority makes its contact
           parameters win against any object. -->
      <default class="dome">
        <geom type="sphere" size="0.01" mass="0.003" condim="6" priority="1"
              solimp="0 0.95 0.002" friction="0.8 0.003 0.0001" rgba="0.85 0.85 0.82 1"/>
      </default>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="0"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="palm" childclass="ar10" xyaxes="0 -1 0 0 0 -1">
      <geom name="wrist_plate" class="visual" type="cylinder" size="0.06 0.001"
            pos="0 -0.0155 -0.048" rgba="0.1 0.1 0.4 1"/>
      <geom name="circuit_support" class="visual" type="box" size="0.025 0.025 0.025"
            pos="0 -0.0155 -0.0225" rgba="0.1 0.1 0.1 1"/>
      <geom name="palm_plate" class="palm" size="0.042 0.003 0.046" pos="-0.014 0.001 0.026"/>
      <geom name="palm_back" class="palm" size="0.042 0.013 0.032" pos="-0.014 -0.015 0.034"/>

      <!-- Thumb: thumb_rot swings the thumb from beside the index (0.85) to opposition
           (2.15) about an axis close to the palm's long axis; thumb_flex closes it toward
           the fingers. Bodies are drawn at thumb_rot = 0.85, thumb_flex = 0.34. -->
      <body name="thumb_proximal" pos="-0.0414 -0.012 0.0206">
        <joint name="thumb_rot" class="thumb_rot" axis="-0.2771 0 -0.9608"/>
        <geom name="thumb_proximal" class="phalanx" size="0.008"
              fromto="0 0 0 -0.027 0.0245 0.0055"/>
        <body name="thumb_distal" pos="-0.027 0.0245 0.0055">
          <joint name="thumb_flex" class="thumb_flex" axis="0.7226 0.6594 -0.2076"/>
          <geom name="thumb_distal" class="phalanx" size="0.008"
                fromto="0 0 0 -0.0135 0.0312 0.0286"/>
          <geom name="thumb_housing" class="sensor_housing"
                fromto="-0.0124 0.0281 0.0224 -0.0147 0.0348 0.0356"/>
          <body name="thumb_tip" pos="-0.0147 0.0348 0.0356" zaxis="-0.1559 0.448 0.8802">
            <site name="thumb_tip_site"/>
            <geom name="thumb_dome" class="dome"/>
          </body>
        </body>
      </body>

      <!-- Fingers: MCP and PIP are actuated; the DIP, coupled to the PIP on the real
           hand (URDF: 0.49 q_pip + 0.16), is frozen at 0.65 rad. Link bodies are turned
           by their joint's ref (0.17) so they are drawn at the open limit. On index and
           middle the sensor faces the pad, tilted 0.9 rad from the distal axis. -->
      <body name="index_proximal" pos="-0.0465 -0.012 0.095" axisangle="-1 0 0 0.17">
        <joint name="index_mcp" class="finger_mcp"/>
        <geom name="index_proximal" class="phalanx" fromto="0 0 0 0 0 0.045"/>
        <body name="index_middle" pos="0 0 0.045" axisangle="-1 0 0 0.17">
          <joint name="index_pip" class="finger_pip"/>
          <geom name="index_middle" class="phalanx" fromto="0 0 0 0 0 0.03"/>
          <body name="index_distal" pos="0 0 0.03" axisangle="-1 0 0 0.65">
            <geom name="index_distal" class="phalanx" fromto="0 0 0 0 0 0.012"/>
            <geom name="index_housing" class="sensor_housing"
                  fromto="0 -0.0064 0.0105 0 0.003 0.018"/>
            <body name="index_tip" pos="0 0.003 0.018" axisangle="-1 0 0 0.9">
              <site name="index_tip_site"/>
              <geom name="index_dome" class="dome"/>
            </body>
          </body>
        </body>
      </body>

      <body name="middle_proximal" pos="-0.0255 -0.012 0.1" axisangle="-1 0 0 0.17">
        <joint name="middle_mcp" class="finger_mcp"/>
        <geom name="middle_proximal" class="phalanx" fromto="0 0 0 0 0 0.045"/>
        <body name="middle_middle" pos="0 0 0.045" axisangle="-1 0 0 0.17">
          <joint name="middle_pip" class="finger_pip"/>
          <geom name="middle_middle" class="phalanx" fromto="0 0 0 0 0 0.03"/>
          <body name="middle_distal" pos="0 0 0.03" axisangle="-1 0 0 0.65">
            <geom name="middle_distal" class="phalanx" fromto="0 0 0 0 0 0.012"/>
            <geom name="middle_housing" class="sensor_housing"
                  fromto="0 -0.0064 0.0105 0 0.003 0.018"/>
            <body name="middle_tip" pos="0 0.003 0.018" axisangle="-1 0 0 0.9">
              <site name="middle_tip_site"/>
              <geom name="middle_dome" class="dome"/>
            </body>
          </body>
        </body>
      </body>

      <body name="ring_proximal" pos="-0.0042 -0.012 0.09" axisangle="-1 0 0 0.17">
        <joint name="ring_mcp" class="finger_mcp"/>
        <geom name="ring_proximal" class="phalanx" fromto="0 0 0 0 0 0.045"/>
        <body name="ring_middle" pos="0 0 0.045" axisangle="-1 0 0 0.17">
          <joint name="ring_pip" class="finger_pip"/>
          <geom name="ring_middle" class="phalanx" fromto="0 0 0 0 0 0.03"/>
          <body name="ring_distal" pos="0 0 0.03" axisangle="-1 0 0 0.65">
            <geom name="ring_distal" class="fingertip" fromto="0 0 0 0 0 0.028"/>
          </body>
        </body>
      </body>

      <body name="pinky_proximal" pos="0.017 -0.012 0.08" axisangle="-1 0 0 0.17">
        <joint name="pinky_mcp" class="finger_mcp"/>
        <geom name="pinky_proximal" class="phalanx" fromto="0 0 0 0 0 0.045"/>
        <body name="pinky_middle" pos="0 0 0.045" axisangle="-1 0 0 0.17">
          <joint name="pinky_pip" class="finger_pip"/>
          <geom name="pinky_middle" class="phalanx" fromto="0 0 0 0 0 0.03"/>
          <body name="pinky_distal" pos="0 0 0.03" axisangle="-1 0 0 0.65">
            <geom name="pinky_distal" class="fingertip" fromto="0 0 0 0 0 0.028"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <!-- A palm welded to the world is not covered by parent-child filtering. -->
    <exclude body1="palm" body2="thumb_proximal"/>
    <exclude body1="palm" body2="index_proximal"/>
    <exclude body1="palm" body2="middle_proximal"/>
    <exclude body1="palm" body2="ring_proximal"/>
    <exclude body1="palm" body2="pinky_proximal"/>
    <exclude body1="thumb_proximal" body2="thumb_distal"/>
    <exclude body1="index_proximal" body2="index_middle"/>
    <exclude body1="middle_proximal" body2="middle_middle"/>
    <exclude body1="ring_proximal" body2="ring_middle"/>
    <exclude body1="pinky_proximal" body2="pinky_middle"/>
  </contact>

  <actuator>
    <position name="thumb_rot_act" class="thumb_rot" joint="thumb_rot"/>
    <position name="thumb_flex_act" class="thumb_flex" joint="thumb_flex"/>
    <position name="index_mcp_act" class="finger_mcp" joint="index_mcp"/>
    <position name="index_pip_act" class="finger_pip" joint="index_pip"/>
    <position name="middle_mcp_act" class="finger_mcp" joint="middle_mcp"/>
    <position name="middle_pip_act" class="finger_pip" joint="middle_pip"/>
    <position name="ring_mcp_act" class="finger_mcp" joint="ring_mcp"/>
    <position name="ring_pip_act" class="finger_pip" joint="ring_pip"/>
    <position name="pinky_mcp_act" class="finger_mcp" joint="pinky_mcp"/>
    <position name="pinky_pip_act" class="finger_pip" joint="pinky_pip"/>
  </actuator>

  <sensor>
    <jointpos name="thumb_rot_pos" joint="thumb_rot"/>
    <jointpos name="thumb_flex_pos" joint="thumb_flex"/>
    <jointpos name="index_mcp_pos" joint="index_mcp"/>
    <jointpos name="index_pip_pos" joint="index_pip"/>
    <jointpos name="middle_mcp_pos" joint="middle_mcp"/>
    <jointpos name="middle_pip_pos" joint="middle_pip"/>
    <jointpos name="ring_mcp_pos" joint="ring_mcp"/>
    <jointpos name="ring_pip_pos" joint="ring_pip"/>
    <jointpos name="pinky_mcp_pos" joint="pinky_mcp"/>
    <jointpos name="pinky_pip_pos" joint="pinky_pip"/>
    <!-- 3-axis fingertip force in the dome frame (z out of the dome), like the OMD-20.
         It reads the contact force minus the dome's weight: tare it. -->
    <force name="thumb_tip_force" site="thumb_tip_site"/>
    <force name="index_tip_force" site="index_tip_site"/>
    <force name="middle_tip_force" site="middle_tip_site"/>
  </sensor>
</mujoco>
