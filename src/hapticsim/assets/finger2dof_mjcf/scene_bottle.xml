<!-- Finger2dof scene: Glass bottle lying along the sliding direction.
     Generated from the object table in README.md; edit both together. -->
<mujoco model="finger2dof_bottle">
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
        <geom name="object_geom" type="cylinder" size="0.035 0.04" pos="-0.04 0 -0.035" euler="0 1.5707963 0" friction="0.3 0.005 0.0001"/>
        <geom name="object_shoulder" type="ellipsoid" size="0.03 0.035 0.035" pos="0 0 -0.035" friction="0.3 0.005 0.0001"/>
        <geom name="object_neck" type="cylinder" size="0.012 0.02" pos="0.04 0 -0.035" euler="0 1.5707963 0" friction="0.3 0.005 0.0001"/>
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
