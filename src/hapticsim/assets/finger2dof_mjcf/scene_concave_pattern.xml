<!-- Finger2dof scene: Concave pattern (plate 15 / no. 25, large deep concave areas).
     Generated from the object table in README.md; edit both together. -->
<mujoco model="finger2dof_concave_pattern">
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
        <geom name="object_geom" type="box" size="0.06 0.02 0.004" pos="-0.01 0 -0.006" friction="0.4 0.005 0.0001"/>
        <geom name="object_land0" type="box" size="0.00626795 0.02 0.003" pos="-0.0637321 0 -0.003" friction="0.4 0.005 0.0001"/>
        <geom name="object_land1" type="box" size="0.0025359 0.02 0.003" pos="-0.048 0 -0.003" friction="0.4 0.005 0.0001"/>
        <geom name="object_land2" type="box" size="0.0025359 0.02 0.003" pos="-0.036 0 -0.003" friction="0.4 0.005 0.0001"/>
        <geom name="object_land3" type="box" size="0.0025359 0.02 0.003" pos="-0.024 0 -0.003" friction="0.4 0.005 0.0001"/>
        <geom name="object_land4" type="box" size="0.0025359 0.02 0.003" pos="-0.012 0 -0.003" friction="0.4 0.005 0.0001"/>
        <geom name="object_land5" type="box" size="0.0025359 0.02 0.003" pos="1.73472e-17 0 -0.003" friction="0.4 0.005 0.0001"/>
        <geom name="object_land6" type="box" size="0.0025359 0.02 0.003" pos="0.012 0 -0.003" friction="0.4 0.005 0.0001"/>
        <geom name="object_land7" type="box" size="0.0025359 0.02 0.003" pos="0.024 0 -0.003" friction="0.4 0.005 0.0001"/>
        <geom name="object_land8" type="box" size="0.0025359 0.02 0.003" pos="0.036 0 -0.003" friction="0.4 0.005 0.0001"/>
        <geom name="object_land9" type="box" size="0.00226795 0.02 0.003" pos="0.0477321 0 -0.003" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove0_0" type="box" size="0.000729322 0.02 0.0005" pos="-0.0574006 0 -0.000853483" euler="0 0.872665 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove0_1" type="box" size="0.000729322 0.02 0.0005" pos="-0.0562196 0 -0.00184449" euler="0 0.523599 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove0_2" type="box" size="0.000729322 0.02 0.0005" pos="-0.0547709 0 -0.00237179" euler="0 0.174533 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove0_3" type="box" size="0.000729322 0.02 0.0005" pos="-0.0532291 0 -0.00237179" euler="0 -0.174533 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove0_4" type="box" size="0.000729322 0.02 0.0005" pos="-0.0517804 0 -0.00184449" euler="0 -0.523599 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove0_5" type="box" size="0.000729322 0.02 0.0005" pos="-0.0505994 0 -0.000853483" euler="0 -0.872665 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove1_0" type="box" size="0.000729322 0.02 0.0005" pos="-0.0454006 0 -0.000853483" euler="0 0.872665 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove1_1" type="box" size="0.000729322 0.02 0.0005" pos="-0.0442196 0 -0.00184449" euler="0 0.523599 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove1_2" type="box" size="0.000729322 0.02 0.0005" pos="-0.0427709 0 -0.00237179" euler="0 0.174533 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove1_3" type="box" size="0.000729322 0.02 0.0005" pos="-0.0412291 0 -0.00237179" euler="0 -0.174533 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove1_4" type="box" size="0.000729322 0.02 0.0005" pos="-0.0397804 0 -0.00184449" euler="0 -0.523599 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove1_5" type="box" size="0.000729322 0.02 0.0005" pos="-0.0385994 0 -0.000853483" euler="0 -0.872665 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove2_0" type="box" size="0.000729322 0.02 0.0005" pos="-0.0334006 0 -0.000853483" euler="0 0.872665 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove2_1" type="box" size="0.000729322 0.02 0.0005" pos="-0.0322196 0 -0.00184449" euler="0 0.523599 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove2_2" type="box" size="0.000729322 0.02 0.0005" pos="-0.0307709 0 -0.00237179" euler="0 0.174533 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove2_3" type="box" size="0.000729322 0.02 0.0005" pos="-0.0292291 0 -0.00237179" euler="0 -0.174533 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove2_4" type="box" size="0.000729322 0.02 0.0005" pos="-0.0277804 0 -0.00184449" euler="0 -0.523599 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove2_5" type="box" size="0.000729322 0.02 0.0005" pos="-0.0265994 0 -0.000853483" euler="0 -0.872665 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove3_0" type="box" size="0.000729322 0.02 0.0005" pos="-0.0214006 0 -0.000853483" euler="0 0.872665 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove3_1" type="box" size="0.000729322 0.02 0.0005" pos="-0.0202196 0 -0.00184449" euler="0 0.523599 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove3_2" type="box" size="0.000729322 0.02 0.0005" pos="-0.0187709 0 -0.00237179" euler="0 0.174533 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove3_3" type="box" size="0.000729322 0.02 0.0005" pos="-0.0172291 0 -0.00237179" euler="0 -0.174533 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove3_4" type="box" size="0.000729322 0.02 0.0005" pos="-0.0157804 0 -0.00184449" euler="0 -0.523599 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove3_5" type="box" size="0.000729322 0.02 0.0005" pos="-0.0145994 0 -0.000853483" euler="0 -0.872665 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove4_0" type="box" size="0.000729322 0.02 0.0005" pos="-0.00940065 0 -0.000853483" euler="0 0.872665 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove4_1" type="box" size="0.000729322 0.02 0.0005" pos="-0.00821962 0 -0.00184449" euler="0 0.523599 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove4_2" type="box" size="0.000729322 0.02 0.0005" pos="-0.00677086 0 -0.00237179" euler="0 0.174533 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove4_3" type="box" size="0.000729322 0.02 0.0005" pos="-0.00522914 0 -0.00237179" euler="0 -0.174533 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove4_4" type="box" size="0.000729322 0.02 0.0005" pos="-0.00378038 0 -0.00184449" euler="0 -0.523599 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove4_5" type="box" size="0.000729322 0.02 0.0005" pos="-0.00259935 0 -0.000853483" euler="0 -0.872665 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove5_0" type="box" size="0.000729322 0.02 0.0005" pos="0.00259935 0 -0.000853483" euler="0 0.872665 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove5_1" type="box" size="0.000729322 0.02 0.0005" pos="0.00378038 0 -0.00184449" euler="0 0.523599 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove5_2" type="box" size="0.000729322 0.02 0.0005" pos="0.00522914 0 -0.00237179" euler="0 0.174533 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove5_3" type="box" size="0.000729322 0.02 0.0005" pos="0.00677086 0 -0.00237179" euler="0 -0.174533 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove5_4" type="box" size="0.000729322 0.02 0.0005" pos="0.00821962 0 -0.00184449" euler="0 -0.523599 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove5_5" type="box" size="0.000729322 0.02 0.0005" pos="0.00940065 0 -0.000853483" euler="0 -0.872665 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove6_0" type="box" size="0.000729322 0.02 0.0005" pos="0.0145994 0 -0.000853483" euler="0 0.872665 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove6_1" type="box" size="0.000729322 0.02 0.0005" pos="0.0157804 0 -0.00184449" euler="0 0.523599 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove6_2" type="box" size="0.000729322 0.02 0.0005" pos="0.0172291 0 -0.00237179" euler="0 0.174533 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove6_3" type="box" size="0.000729322 0.02 0.0005" pos="0.0187709 0 -0.00237179" euler="0 -0.174533 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove6_4" type="box" size="0.000729322 0.02 0.0005" pos="0.0202196 0 -0.00184449" euler="0 -0.523599 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove6_5" type="box" size="0.000729322 0.02 0.0005" pos="0.0214006 0 -0.000853483" euler="0 -0.872665 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove7_0" type="box" size="0.000729322 0.02 0.0005" pos="0.0265994 0 -0.000853483" euler="0 0.872665 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove7_1" type="box" size="0.000729322 0.02 0.0005" pos="0.0277804 0 -0.00184449" euler="0 0.523599 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove7_2" type="box" size="0.000729322 0.02 0.0005" pos="0.0292291 0 -0.00237179" euler="0 0.174533 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove7_3" type="box" size="0.000729322 0.02 0.0005" pos="0.0307709 0 -0.00237179" euler="0 -0.174533 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove7_4" type="box" size="0.000729322 0.02 0.0005" pos="0.0322196 0 -0.00184449" euler="0 -0.523599 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove7_5" type="box" size="0.000729322 0.02 0.0005" pos="0.0334006 0 -0.000853483" euler="0 -0.872665 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove8_0" type="box" size="0.000729322 0.02 0.0005" pos="0.0385994 0 -0.000853483" euler="0 0.872665 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove8_1" type="box" size="0.000729322 0.02 0.0005" pos="0.0397804 0 -0.00184449" euler="0 0.523599 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove8_2" type="box" size="0.000729322 0.02 0.0005" pos="0.0412291 0 -0.00237179" euler="0 0.174533 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove8_3" type="box" size="0.000729322 0.02 0.0005" pos="0.0427709 0 -0.00237179" euler="0 -0.174533 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove8_4" type="box" size="0.000729322 0.02 0.0005" pos="0.0442196 0 -0.00184449" euler="0 -0.523599 0" friction="0.4 0.005 0.0001"/>
        <geom name="object_groove8_5" type="box" size="0.000729322 0.02 0.0005" pos="0.0454006 0 -0.000853483" euler="0 -0.872665 0" friction="0.4 0.005 0.0001"/>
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
