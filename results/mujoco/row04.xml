<!--
  tpsopt export of design: Table 2 row 4: CD~-CD~-C (e = 10%, h_a = 0.5, w_a = 2, h_c = 2)
  from: problems/paper/table2/row04.yaml
  finger: lengths [42.0, 27.0, 19.5] mm, stiffness [0.95, 0.6, 0.6] N mm/deg (exported in N m/rad), neutral [0.0, 0.0, 0.0] deg, limits [90.0, 100.0, 80.0] deg
  pulleys: A2 annular on the proximal phalanx at 21 mm, h 0.5 w 2; C1 flexible on the proximal phalanx at 35.8 mm, h 2 w 1; A4 annular on the middle phalanx at 13.5 mm, h 0.5 w 2; C3 flexible on the middle phalanx at 22.3 mm, h 2 w 1
  units: m, N, rad. Flexion is clockwise: hinge axes are -z. A pull of T newtons on a tendon is the
  control -T (a motor's positive force lengthens its tendon).
  flexible pulleys (C1, C3) cannot be slack loops in MJCF: they are exported as fixed sites where they sit in tpsopt's equilibrium at 8 N
-->
<mujoco model="tpsopt">
  <compiler angle="radian"/>
  <option gravity="0 0 0" timestep="0.0002" integrator="implicitfast"/>
  <default>
    <joint damping="0.02" armature="1e-5" solreflimit="0.001 1" solimplimit="0.9999 0.99999 0.00001"/>
    <geom contype="0" conaffinity="0" rgba="0.8 0.8 0.8 0.5"/>
    <site size="0.0005"/>
  </default>
  <worldbody>
    <site name="ground" pos="-0.0075 -0.005 0"/>
    <body name="proximal" pos="0 0 0">
      <joint name="MCP" type="hinge" axis="0 0 -1" stiffness="0.0544309905374" springref="0" limited="true" range="-1.57079632679 1.57079632679"/>
      <geom name="proximal" type="capsule" fromto="0.0025 0 0 0.0395 0 0" size="0.0035" mass="0.005"/>
      <site name="A2_Q" pos="0.02 -0.004 0"/>
      <site name="A2_S" pos="0.022 -0.004 0"/>
      <site name="C1_Q" pos="0.0340939173491 -0.0046572735149 0"/>
      <site name="C1_S" pos="0.0348392322562 -0.00532398611357 0"/>
      <body name="middle" pos="0.042 0 0">
        <joint name="PIP" type="hinge" axis="0 0 -1" stiffness="0.0343774677078" springref="0" limited="true" range="-1.57079632679 1.74532925199"/>
        <geom name="middle" type="capsule" fromto="0.0025 0 0 0.0245 0 0" size="0.0035" mass="0.005"/>
        <site name="A4_Q" pos="0.0125 -0.004 0"/>
        <site name="A4_S" pos="0.0145 -0.004 0"/>
        <site name="C3_Q" pos="0.020818955705 -0.00493405292662 0"/>
        <site name="C3_S" pos="0.0216680446464 -0.00546230283877 0"/>
        <body name="distal" pos="0.027 0 0">
          <joint name="DIP" type="hinge" axis="0 0 -1" stiffness="0.0343774677078" springref="0" limited="true" range="-1.57079632679 1.3962634016"/>
          <geom name="distal" type="capsule" fromto="0.0025 0 0 0.017 0 0" size="0.0035" mass="0.005"/>
          <site name="FDP_insertion" pos="0.00925 -0.004 0"/>
        </body>
      </body>
    </body>
  </worldbody>
  <tendon>
    <spatial name="FDP"><site site="ground"/><site site="A2_Q"/><site site="A2_S"/><site site="C1_Q"/><site site="C1_S"/><site site="A4_Q"/><site site="A4_S"/><site site="C3_Q"/><site site="C3_S"/><site site="FDP_insertion"/></spatial>
  </tendon>
  <actuator>
    <motor name="FDP" tendon="FDP" gear="1" ctrllimited="true" ctrlrange="-100 0"/>
  </actuator>
</mujoco>
