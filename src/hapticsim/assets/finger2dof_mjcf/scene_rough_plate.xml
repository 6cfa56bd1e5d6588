<!-- Finger2dof scene: Rough plate (BA stainless, textured).
     Generated from the object table in README.md; edit both together. -->
<mujoco model="finger2dof_rough_plate">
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
        <geom name="object_geom" type="box" size="0.06 0.02 0.005" pos="-0.01 0 -0.0055" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge0" type="capsule" size="0.000464288" fromto="-0.068 -0.02 -0.000764195 -0.068 0.02 -0.000764195" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge1" type="capsule" size="0.000547212" fromto="-0.0665834 -0.02 -0.000846604 -0.0665834 0.02 -0.000846604" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge2" type="capsule" size="0.000796345" fromto="-0.0651903 -0.02 -0.000860265 -0.0651903 0.02 -0.000860265" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge3" type="capsule" size="0.000490309" fromto="-0.063869 -0.02 -0.000560261 -0.063869 0.02 -0.000560261" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge4" type="capsule" size="0.000541529" fromto="-0.0617522 -0.02 -0.000605817 -0.0617522 0.02 -0.000605817" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge5" type="capsule" size="0.000616691" fromto="-0.0604055 -0.02 -0.000737633 -0.0604055 0.02 -0.000737633" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge6" type="capsule" size="0.000511453" fromto="-0.0584156 -0.02 -0.000687363 -0.0584156 0.02 -0.000687363" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge7" type="capsule" size="0.000455163" fromto="-0.0568395 -0.02 -0.000552378 -0.0568395 0.02 -0.000552378" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge8" type="capsule" size="0.000602473" fromto="-0.0550821 -0.02 -0.000714549 -0.0550821 0.02 -0.000714549" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge9" type="capsule" size="0.000429262" fromto="-0.0532769 -0.02 -0.000639335 -0.0532769 0.02 -0.000639335" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge10" type="capsule" size="0.000475328" fromto="-0.0516736 -0.02 -0.000559096 -0.0516736 0.02 -0.000559096" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge11" type="capsule" size="0.000706785" fromto="-0.0497994 -0.02 -0.00100194 -0.0497994 0.02 -0.00100194" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge12" type="capsule" size="0.000497606" fromto="-0.0485019 -0.02 -0.000635159 -0.0485019 0.02 -0.000635159" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge13" type="capsule" size="0.000770921" fromto="-0.0472244 -0.02 -0.00106206 -0.0472244 0.02 -0.00106206" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge14" type="capsule" size="0.00070495" fromto="-0.0453924 -0.02 -0.000829697 -0.0453924 0.02 -0.000829697" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge15" type="capsule" size="0.0007441" fromto="-0.0438071 -0.02 -0.000955508 -0.0438071 0.02 -0.000955508" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge16" type="capsule" size="0.000620542" fromto="-0.0424216 -0.02 -0.000883436 -0.0424216 0.02 -0.000883436" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge17" type="capsule" size="0.000775024" fromto="-0.0411387 -0.02 -0.000932707 -0.0411387 0.02 -0.000932707" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge18" type="capsule" size="0.000680379" fromto="-0.0397154 -0.02 -0.000712382 -0.0397154 0.02 -0.000712382" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge19" type="capsule" size="0.000564324" fromto="-0.0384309 -0.02 -0.000765278 -0.0384309 0.02 -0.000765278" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge20" type="capsule" size="0.000471818" fromto="-0.0363333 -0.02 -0.000689393 -0.0363333 0.02 -0.000689393" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge21" type="capsule" size="0.000645984" fromto="-0.0350514 -0.02 -0.000884253 -0.0350514 0.02 -0.000884253" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge22" type="capsule" size="0.000497997" fromto="-0.0331792 -0.02 -0.000547035 -0.0331792 0.02 -0.000547035" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge23" type="capsule" size="0.000771309" fromto="-0.0312673 -0.02 -0.000942909 -0.0312673 0.02 -0.000942909" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge24" type="capsule" size="0.000777622" fromto="-0.0299054 -0.02 -0.000885097 -0.0299054 0.02 -0.000885097" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge25" type="capsule" size="0.000599038" fromto="-0.0277968 -0.02 -0.000667789 -0.0277968 0.02 -0.000667789" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge26" type="capsule" size="0.00053808" fromto="-0.0261041 -0.02 -0.000615197 -0.0261041 0.02 -0.000615197" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge27" type="capsule" size="0.000433035" fromto="-0.0246611 -0.02 -0.000596835 -0.0246611 0.02 -0.000596835" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge28" type="capsule" size="0.000409572" fromto="-0.023453 -0.02 -0.000493885 -0.023453 0.02 -0.000493885" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge29" type="capsule" size="0.00045953" fromto="-0.0217564 -0.02 -0.000574067 -0.0217564 0.02 -0.000574067" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge30" type="capsule" size="0.000505597" fromto="-0.0201087 -0.02 -0.000715417 -0.0201087 0.02 -0.000715417" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge31" type="capsule" size="0.000513866" fromto="-0.0181301 -0.02 -0.000792524 -0.0181301 0.02 -0.000792524" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge32" type="capsule" size="0.000512076" fromto="-0.0159975 -0.02 -0.000645876 -0.0159975 0.02 -0.000645876" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge33" type="capsule" size="0.000763382" fromto="-0.0143601 -0.02 -0.00102323 -0.0143601 0.02 -0.00102323" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge34" type="capsule" size="0.000604219" fromto="-0.0129484 -0.02 -0.000779074 -0.0129484 0.02 -0.000779074" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge35" type="capsule" size="0.000755209" fromto="-0.0112152 -0.02 -0.000852998 -0.0112152 0.02 -0.000852998" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge36" type="capsule" size="0.000711675" fromto="-0.00958323 -0.02 -0.000907054 -0.00958323 0.02 -0.000907054" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge37" type="capsule" size="0.000754474" fromto="-0.0079156 -0.02 -0.00101164 -0.0079156 0.02 -0.00101164" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge38" type="capsule" size="0.00077419" fromto="-0.00615568 -0.02 -0.000831848 -0.00615568 0.02 -0.000831848" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge39" type="capsule" size="0.000769434" fromto="-0.00443834 -0.02 -0.000791241 -0.00443834 0.02 -0.000791241" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge40" type="capsule" size="0.000446617" fromto="-0.00261421 -0.02 -0.000578314 -0.00261421 0.02 -0.000578314" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge41" type="capsule" size="0.000505556" fromto="-0.00114377 -0.02 -0.000735793 -0.00114377 0.02 -0.000735793" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge42" type="capsule" size="0.000774451" fromto="0.000203432 -0.02 -0.000843212 0.000203432 0.02 -0.000843212" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge43" type="capsule" size="0.000443303" fromto="0.00183648 -0.02 -0.000452095 0.00183648 0.02 -0.000452095" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge44" type="capsule" size="0.000777117" fromto="0.00327812 -0.02 -0.000882146 0.00327812 0.02 -0.000882146" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge45" type="capsule" size="0.000495291" fromto="0.00457131 -0.02 -0.000667877 0.00457131 0.02 -0.000667877" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge46" type="capsule" size="0.000703486" fromto="0.00622947 -0.02 -0.00098075 0.00622947 0.02 -0.00098075" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge47" type="capsule" size="0.000708091" fromto="0.00766776 -0.02 -0.000983528 0.00766776 0.02 -0.000983528" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge48" type="capsule" size="0.000522767" fromto="0.00980331 -0.02 -0.000674759 0.00980331 0.02 -0.000674759" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge49" type="capsule" size="0.000515574" fromto="0.0116073 -0.02 -0.000667999 0.0116073 0.02 -0.000667999" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge50" type="capsule" size="0.00072733" fromto="0.0132737 -0.02 -0.000991846 0.0132737 0.02 -0.000991846" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge51" type="capsule" size="0.000621441" fromto="0.0152062 -0.02 -0.000888395 0.0152062 0.02 -0.000888395" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge52" type="capsule" size="0.000666274" fromto="0.016658 -0.02 -0.000810196 0.016658 0.02 -0.000810196" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge53" type="capsule" size="0.000646047" fromto="0.0181466 -0.02 -0.000680773 0.0181466 0.02 -0.000680773" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge54" type="capsule" size="0.000690197" fromto="0.019402 -0.02 -0.00092742 0.019402 0.02 -0.00092742" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge55" type="capsule" size="0.000595158" fromto="0.021277 -0.02 -0.000892949 0.021277 0.02 -0.000892949" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge56" type="capsule" size="0.000657221" fromto="0.0227856 -0.02 -0.000773397 0.0227856 0.02 -0.000773397" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge57" type="capsule" size="0.000646169" fromto="0.0249351 -0.02 -0.000858171 0.0249351 0.02 -0.000858171" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge58" type="capsule" size="0.000450826" fromto="0.0261433 -0.02 -0.000634402 0.0261433 0.02 -0.000634402" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge59" type="capsule" size="0.000552731" fromto="0.0277953 -0.02 -0.000738711 0.0277953 0.02 -0.000738711" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge60" type="capsule" size="0.000784419" fromto="0.0298184 -0.02 -0.000952419 0.0298184 0.02 -0.000952419" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge61" type="capsule" size="0.000671501" fromto="0.0314711 -0.02 -0.000681383 0.0314711 0.02 -0.000681383" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge62" type="capsule" size="0.000672775" fromto="0.0330626 -0.02 -0.000850346 0.0330626 0.02 -0.000850346" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge63" type="capsule" size="0.000562756" fromto="0.0347845 -0.02 -0.000656147 0.0347845 0.02 -0.000656147" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge64" type="capsule" size="0.000612683" fromto="0.0367885 -0.02 -0.000683111 0.0367885 0.02 -0.000683111" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge65" type="capsule" size="0.000791441" fromto="0.0389156 -0.02 -0.000857682 0.0389156 0.02 -0.000857682" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge66" type="capsule" size="0.000604227" fromto="0.0407498 -0.02 -0.000630845 0.0407498 0.02 -0.000630845" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge67" type="capsule" size="0.000511811" fromto="0.0429494 -0.02 -0.000595485 0.0429494 0.02 -0.000595485" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge68" type="capsule" size="0.000627231" fromto="0.0442355 -0.02 -0.000802327 0.0442355 0.02 -0.000802327" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge69" type="capsule" size="0.000764003" fromto="0.0458833 -0.02 -0.00102715 0.0458833 0.02 -0.00102715" friction="0.6 0.005 0.0001"/>
        <geom name="object_ridge70" type="capsule" size="0.000575492" fromto="0.0479813 -0.02 -0.000584775 0.0479813 0.02 -0.000584775" friction="0.6 0.005 0.0001"/>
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
