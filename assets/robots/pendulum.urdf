<?xml version="1.0"?>
<!-- lift model `pendulum`: Gymnasium Pendulum-v1's plant as a robot. A uniform rod of mass 1 kg and
     length 1 m, pivoted at one end on a revolute joint about y, pointing up (+z) at q = 0, so
     M = m l² / 3 = 1/3 kg·m² and the gravity torque is m g (l/2) sin q. Written for lift. -->
<robot name="pendulum">
  <link name="world"/>
  <link name="rod">
    <inertial>
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <mass value="1.0"/>
      <!-- about the rod's centre: m l² / 12 across it, ~0 along it -->
      <inertia ixx="0.0833333333333333" ixy="0" ixz="0" iyy="0.0833333333333333" iyz="0" izz="1e-9"/>
    </inertial>
  </link>
  <joint name="hinge" type="revolute">
    <parent link="world"/>
    <child link="rod"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1e6" upper="1e6" effort="2.0" velocity="8.0"/>
  </joint>
</robot>
