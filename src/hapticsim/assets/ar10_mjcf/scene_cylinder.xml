<mujoco model="ar10 tripod: cylinder">
  <!-- AR10 paper Sec. V-A: hard-plastic cylinder, 5 cm diameter x 6 cm height, standing
       on its base (hollow ABS shell, 3 mm wall, 38 g). It rests on the `support` pedestal
       at reset; lowering the pedestal (mocap_pos z down ~5 cm) leaves the fingers alone
       to hold it. -->
  <include file="ar10.xml"/>

  <statistic center="0.09 0.03 -0.1" extent="0.3"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <rgba haze="0.15 0.25 0.35 1"/>
    <global azimuth="150" elevation="-20"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512"
             height="3072"/>
    <texture type="2d" name="grid" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3"
             markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="table" texture="grid" texuniform="true" texrepeat="10 10" reflectance="0.1"/>
  </asset>

  <default>
    <default class="support">
      <geom type="sphere" size="0.004" rgba="0.6 0.6 0.6 1"/>
      <default class="support_visual">
        <geom type="cylinder" contype="0" conaffinity="0" group="2" rgba="0.6 0.6 0.6 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <light pos="0.1 0 0.5" dir="0 0 -1" directional="true"/>
    <geom name="table" type="plane" size="0 0 0.05" pos="0 0 -0.2" material="table"/>

    <!-- Pedestal: three bumps under the cylinder's base. -->
    <body name="support" mocap="true" pos="0.096 0.036 -0.087">
      <geom class="support" pos="0.01 0 0"/>
      <geom class="support" pos="-0.005 0.00866 0"/>
      <geom class="support" pos="-0.005 -0.00866 0"/>
      <geom class="support_visual" size="0.013 0.002" pos="0 0 -0.004"/>
      <geom class="support_visual" size="0.005 0.0535" pos="0 0 -0.0595"/>
    </body>

    <body name="object" pos="0.096 0.036 -0.053">
      <freejoint name="object_free"/>
      <inertial pos="0 0 0" mass="0.0375" diaginertia="2.506e-05 2.506e-05 1.779e-05"/>
      <geom name="object_geom" type="cylinder" size="0.025 0.03" friction="0.8 0.005 0.0001"
            rgba="0.3 0.75 0.35 1"/>
    </body>
  </worldbody>

  <sensor>
    <contact name="thumb_tip_contact" body1="thumb_tip" body2="object" reduce="netforce" data="force"/>
    <contact name="index_tip_contact" body1="index_tip" body2="object" reduce="netforce" data="force"/>
    <contact name="middle_tip_contact" body1="middle_tip" body2="object" reduce="netforce" data="force"/>
  </sensor>

  <!-- qpos: 10 hand joints (ctrl order), then object_free (pos, quat). -->
  <keyframe>
    <key name="tripod_open"
         qpos="1.540 0.495 0.568 0.580 0.586 0.666 0.170 0.170 0.170 0.170
               0.096 0.036 -0.053 1 0 0 0"
         ctrl="1.540 0.495 0.568 0.580 0.586 0.666 0.170 0.170 0.170 0.170"/>
    <key name="tripod_contact"
         qpos="1.472 0.683 0.568 0.780 0.586 0.866 0.170 0.170 0.170 0.170
               0.096 0.036 -0.053 1 0 0 0"
         ctrl="1.472 0.683 0.568 0.780 0.586 0.866 0.170 0.170 0.170 0.170"/>
  </keyframe>
</mujoco>
