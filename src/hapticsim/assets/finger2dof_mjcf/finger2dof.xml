<!-- Planar 2-DoF contact-sensing finger (platform-a of the surface-exploration paper).
     The finger alone: base welded to the world, two position-controlled hinges, a rigid
     ellipsoid tip with a 6-axis F/T site. See README.md for dimensions and sources.
     Frame: the base body is the paper's {O}: X_O = world x, Y_O = world z (up),
     Z_O = world -y, so the hinges turn about local z and theta > 0 lifts the link. -->
<mujoco model="finger2dof">
  <compiler angle="radian" autolimits="true"/>

  <option timestep="0.002" integrator="implicitfast" cone="elliptic" impratio="10"/>

  <default>
    <default class="finger">
      <geom contype="2" conaffinity="0" condim="3" friction="0.5 0.005 0.0001" rgba="0.75 0.75 0.78 1"/>
      <joint type="hinge" axis="0 0 1" damping="0.005" armature="1e-5"/>
      <position kp="2" kv="0.02"/>
      <!-- joint range and actuator ctrlrange set together (finger_kinematics.FingerGeometry) -->
      <default class="finger_j1">
        <joint range="-1.5707963 1.5707963"/>
        <position ctrlrange="-1.5707963 1.5707963" forcerange="-0.055 0.055"/>
      </default>
      <default class="finger_j2">
        <joint range="-2.3561945 0"/>
        <position ctrlrange="-2.3561945 0" forcerange="-0.04 0.04"/>
      </default>
      <default class="finger_link">
        <geom type="capsule" size="0.005" mass="0.01"/>
      </default>
      <!-- rigid tip: impedance ramps from 0 at first touch to 0.95 over 2 mm
           (FACTS-mujoco-contact.md); priority 1 wins over geoms without a priority -->
      <default class="finger_tip">
        <geom type="ellipsoid" size="0.015 0.015 0.0095" mass="0.005" priority="1"
              solimp="0 0.95 0.002" rgba="0.2 0.2 0.22 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="finger_base" pos="0 0 0.1" quat="0.70710678 0.70710678 0 0" childclass="finger">
      <geom name="finger_base_geom" type="box" size="0.008 0.006 0.008" pos="0 0.002 0" contype="0" mass="0.05"/>
      <site name="finger_base_origin" size="0.002" rgba="1 0 0 1"/>
      <body name="finger_link1" pos="0 0.01 0">
        <joint name="finger_j1" class="finger_j1"/>
        <geom name="finger_link1_geom" class="finger_link" fromto="0 0 0 0.05 0 0"/>
        <body name="finger_link2" pos="0.05 0 0">
          <joint name="finger_j2" class="finger_j2"/>
          <geom name="finger_link2_geom" class="finger_link" fromto="0 0 0 0.05 0 0"/>
          <geom name="finger_l3_geom" class="finger_link" fromto="0.05 0 0 0.05 -0.004 0" size="0.004" mass="0.001"/>
          <!-- tip frame = sensor frame of sensing/ics.py: x out of plane (-Z_O),
               y along link 2 (Y_E), z = -y of link 2 (Z_E); body origin = ellipsoid centre -->
          <body name="finger_tip" pos="0.05 -0.01 0" xyaxes="0 0 -1 1 0 0">
            <geom name="finger_tip_geom" class="finger_tip"/>
            <!-- F/T sensing origin 5 mm behind the centre: ellipsoid centre (0, 0, 5) mm -->
            <site name="finger_tip_ft" pos="0 0 -0.005" size="0.002" rgba="0 1 0 1"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="finger_j1_act" joint="finger_j1" class="finger_j1"/>
    <position name="finger_j2_act" joint="finger_j2" class="finger_j2"/>
  </actuator>

  <sensor>
    <jointpos name="finger_j1_pos" joint="finger_j1"/>
    <jointpos name="finger_j2_pos" joint="finger_j2"/>
    <jointvel name="finger_j1_vel" joint="finger_j1"/>
    <jointvel name="finger_j2_vel" joint="finger_j2"/>
    <!-- Nano17-like 6-axis F/T in the sensor frame; resolution 1/160 N is applied in code -->
    <force name="finger_tip_force" site="finger_tip_ft"/>
    <torque name="finger_tip_torque" site="finger_tip_ft"/>
  </sensor>
</mujoco>
