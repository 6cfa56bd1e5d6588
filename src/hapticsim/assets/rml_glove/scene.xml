<mujoco model="rml_glove_scene">
  <!-- The user's hand wearing the RML glove (glove_hand.xml), palm down over a table. -->
  <include file="glove_hand.xml"/>

  <visual>
    <global azimuth="150" elevation="-25"/>
  </visual>

  <asset>
    <texture name="grid" type="2d" builtin="checker" width="256" height="256" rgb1="0.85 0.85 0.85" rgb2="0.7 0.7 0.7"/>
    <material name="grid" texture="grid" texrepeat="8 8" reflectance="0.1"/>
  </asset>

  <worldbody>
    <light name="top" pos="0.05 0 0.6" dir="0 0 -1" directional="true"/>
    <geom name="table" type="plane" pos="0 0 -0.12" size="0.5 0.5 0.01" material="grid" contype="1" conaffinity="2"/>
  </worldbody>

  <keyframe>
    <key name="open" ctrl="0 0 0 0 0"/>
    <key name="close_cmd" ctrl="0.9599 1.3963 1.3963 1.3963 1.3963"/>
  </keyframe>
</mujoco>
