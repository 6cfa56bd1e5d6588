<!-- Finger2dof scene: Metal spring lying along the sliding direction.
     Generated from the object table in README.md; edit both together. -->
<mujoco model="finger2dof_spring">
  <include file="finger2dof.xml"/>

  <statistic center="0.05 0 0.06" extent="0.15"/>

  <visual>
    <global azimuth="90" elevation="-10"/>
  </visual>

  <default>
    <default class="stage">
      <joint type="slide" damping="0"/>
      <position kp="20000" dampratio="1" forcerange="-50 50"/>
      <default class="stage_guide">
        <joint range="-0.05 0.05"/>
        <position ctrlrange="-0.05 0.05"/>
      </default>
      <default class="stage_tremor">
        <joint range="-0.005 0.005"/>
        <position ctrlrange="-0.005 0.005"/>
      </default>
    </default>
    <!-- objects: priority 2 over the tip (friction and, for soft objects, solref/solimp are the
         object's); rigid objects carry the tip's soft-start impedance -->
    <default class="object">
      <geom contype="0" conaffinity="2" condim="3" priority="2" solimp="0 0.95 0.002" rgba="0.55 0.6 0.7 1"/>
    </default>
  </default>

  <worldbody>
    <light pos="0.05 -0.3 0.4" dir="0 1 -1" directional="true"/>
    <geom name="floor" type="plane" size="0.3 0.3 0.01" pos="0 0 -0.02" contype="0" conaffinity="2" rgba="0.9 0.9 0.9 1"/>
    <!-- Fig. 10 linear guide: stage_x moves along X_O; stage_y/stage_z add hand-held tremor -->
    <body name="stage" gravcomp="1" childclass="stage">
      <joint name="stage_x" class="stage_guide" axis="1 0 0"/>
      <joint name="stage_y" class="stage_tremor" axis="0 1 0"/>
      <joint name="stage_z" class="stage_tremor" axis="0 0 1"/>
      <geom name="stage_carriage" type="box" size="0.08 0.03 0.004" pos="0.05 0 -0.012" mass="0.3" contype="0" conaffinity="0" rgba="0.3 0.3 0.3 1"/>
      <body name="object" pos="0.06 0 0.065" gravcomp="1" childclass="object">
        <geom name="object_geom" type="capsule" size="0.001" fromto="-0.06 -0.012 -0.001 -0.06 0.012 -0.001" friction="0.3 0.005 0.0001"/>
        <geom name="object_coil1" type="capsule" size="0.001" fromto="-0.055 -0.012 -0.001 -0.055 0.012 -0.001" friction="0.3 0.005 0.0001"/>
        <geom name="object_coil2" type="capsule" size="0.001" fromto="-0.05 -0.012 -0.001 -0.05 0.012 -0.001" friction="0.3 0.005 0.0001"/>
        <geom name="object_coil3" type="capsule" size="0.001" fromto="-0.045 -0.012 -0.001 -0.045 0.012 -0.001" friction="0.3 0.005 0.0001"/>
        <geom name="object_coil4" type="capsule" size="0.001" fromto="-0.04 -0.012 -0.001 -0.04 0.012 -0.001" friction="0.3 0.005 0.0001"/>
        <geom name="object_coil5" type="capsule" size="0.001" fromto="-0.035 -0.012 -0.001 -0.035 0.012 -0.001" friction="0.3 0.005 0.0001"/>
        <geom name="object_coil6" type="capsule" size="0.001" fromto="-0.03 -0.012 -0.001 -0.03 0.012 -0.001" friction="0.3 0.005 0.0001"/>
        <geom name="object_coil7" type="capsule" size="0.001" fromto="-0.025 -0.012 -0.001 -0.025 0.012 -0.001" friction="0.3 0.005 0.0001"/>
        <geom name="object_coil8" type="capsule" size="0.001" fromto="-0.02 -0.012 -0.001 -0.02 0.012 -0.001" friction="0.3 0.005 0.0001"/>
        <geom name="object_coil9" type="capsule" size="0.001" fromto="-0.015 -0.012 -0.001 -0.015 0.012 -0.001" friction="0.3 0.005 0.0001"/>
        <geom name="object_coil10" type="capsule" size="0.001" fromto="-0.01 -0.012 -0.001 -0.01 0.012 -0.001" friction="0.3 0.005 0.0001"/>
        <geom name="object_coil11" type="capsule" size="0.001" fromto="-0.005 -0.012 -0.001 -0.005 0.012 -0.001" friction="0.3 0.005 0.0001"/>
        <geom name="object_coil12" type="capsule" size="0.001" fromto="-2.77556e-17 -0.012 -0.001 -2.77556e-17 0.012 -0.001" friction="0.3 0.005 0.0001"/>
        <geom name="object_coil13" type="capsule" size="0.001" fromto="0.005 -0.012 -0.001 0.005 0.012 -0.001" friction="0.3 0.005 0.0001"/>
        <geom name="object_coil14" type="capsule" size="0.001" fromto="0.01 -0.012 -0.001 0.01 0.012 -0.001" friction="0.3 0.005 0.0001"/>
        <geom name="object_coil15" type="capsule" size="0.001" fromto="0.015 -0.012 -0.001 0.015 0.012 -0.001" friction="0.3 0.005 0.0001"/>
        <geom name="object_coil16" type="capsule" size="0.001" fromto="0.02 -0.012 -0.001 0.02 0.012 -0.001" friction="0.3 0.005 0.0001"/>
        <geom name="object_coil17" type="capsule" size="0.001" fromto="0.025 -0.012 -0.001 0.025 0.012 -0.001" friction="0.3 0.005 0.0001"/>
        <geom name="object_coil18" type="capsule" size="0.001" fromto="0.03 -0.012 -0.001 0.03 0.012 -0.001" friction="0.3 0.005 0.0001"/>
        <geom name="object_coil19" type="capsule" size="0.001" fromto="0.035 -0.012 -0.001 0.035 0.012 -0.001" friction="0.3 0.005 0.0001"/>
        <geom name="object_coil20" type="capsule" size="0.001" fromto="0.04 -0.012 -0.001 0.04 0.012 -0.001" friction="0.3 0.005 0.0001"/>
        <geom name="object_coil21" type="capsule" size="0.001" fromto="0.045 -0.012 -0.001 0.045 0.012 -0.001" friction="0.3 0.005 0.0001"/>
        <geom name="object_floor" type="box" size="0.06 0.012 0.002" pos="-0.01 0 -0.02" friction="0.3 0.005 0.0001"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="stage_x_act" joint="stage_x" class="stage_guide"/>
    <position name="stage_y_act" joint="stage_y" class="stage_tremor"/>
    <position name="stage_z_act" joint="stage_z" class="stage_tremor"/>
  </actuator>

  <sensor>
    <jointpos name="stage_x_pos" joint="stage_x"/>
    <!-- ground truth: net force/torque of all tip-object contacts, world frame -->
    <contact name="finger_tip_contact" geom1="finger_tip_geom" body2="object" reduce="netforce" data="found force torque"/>
  </sensor>

  <keyframe>
    <key name="hover" qpos="0.492736 -1.62311 0 0 0" ctrl="0.492736 -1.62311 0 0 0"/>
    <key name="touch" qpos="0.393967 -1.56061 0 0 0" ctrl="0.393967 -1.56061 0 0 0"/>
  </keyframe>
</mujoco>
