<?xml version="1.0"?>
<!-- The Pioneer Arm written the URDF way (joint axes of docs/arcos.md §5.1, KineCalc angle
     signs of §6.2), independently of the DH table in services/schema/pioneer_arm.toml; the
     tests check that both give the same FK. -->
<robot name="pioneer_arm_urdf">
  <link name="arm_base"/>
  <link name="turret"/>
  <link name="upper_arm"/>
  <link name="forearm_root"/>
  <link name="forearm"/>
  <link name="wrist"/>
  <link name="tool"/>
  <joint name="base_yaw" type="revolute">
    <parent link="arm_base"/>
    <child link="turret"/>
    <origin xyz="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966"/>
  </joint>
  <joint name="shoulder_pitch" type="revolute">
    <parent link="turret"/>
    <child link="upper_arm"/>
    <origin xyz="0.06875 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966"/>
  </joint>
  <joint name="elbow_pitch" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm_root"/>
    <origin xyz="0.16 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966"/>
  </joint>
  <joint name="wrist_roll" type="revolute">
    <parent link="forearm_root"/>
    <child link="forearm"/>
    <origin xyz="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966"/>
  </joint>
  <joint name="wrist_pitch" type="revolute">
    <parent link="forearm"/>
    <child link="wrist"/>
    <origin xyz="0.13775 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.5707963267948966" upper="1.5707963267948966"/>
  </joint>
  <!-- Tool frame [n, o, a] = [y, z, x] of the wrist link at q = 0. -->
  <joint name="tool_point" type="fixed">
    <parent link="wrist"/>
    <child link="tool"/>
    <origin xyz="0.11321 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/>
  </joint>
</robot>
