<?xml version="1.0"?>
<!-- A small branched robot covering every supported joint type: a torso with a revolute
     two-link arm, a prismatic slider, a continuous wheel and fixed frames (one massless). -->
<robot name="branched">
  <link name="torso">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0.1 0 0"/>
      <mass value="10"/>
      <inertia ixx="0.3" ixy="0.01" ixz="0" iyy="0.25" iyz="0" izz="0.1"/>
    </inertial>
  </link>
  <link name="upper_arm">
    <inertial>
      <origin xyz="0 0 -0.15"/>
      <mass value="2"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.002"/>
    </inertial>
  </link>
  <link name="forearm">
    <inertial>
      <origin xyz="0 0.01 -0.12" rpy="0 0.2 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.01" ixy="0" ixz="0.001" iyy="0.01" iyz="0" izz="0.0015"/>
    </inertial>
  </link>
  <link name="hand">
    <inertial>
      <origin xyz="0 0 -0.03"/>
      <mass value="0.4"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0002"/>
    </inertial>
  </link>
  <link name="palm"/>
  <link name="slider">
    <inertial>
      <mass value="0.8"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/>
    </inertial>
  </link>
  <link name="wheel">
    <inertial>
      <mass value="1.2"/>
      <inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.006"/>
    </inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="torso"/>
    <child link="upper_arm"/>
    <origin xyz="0 0.2 0.3" rpy="0 0 0.3"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="50" velocity="5"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0 0 -0.3"/>
    <axis xyz="1 1 0"/>
    <limit lower="-2.5" upper="0.1" effort="30" velocity="5"/>
  </joint>
  <joint name="wrist_mount" type="fixed">
    <parent link="forearm"/>
    <child link="hand"/>
    <origin xyz="0 0 -0.25" rpy="0.1 0.2 0.3"/>
  </joint>
  <joint name="palm_frame" type="fixed">
    <parent link="hand"/>
    <child link="palm"/>
    <origin xyz="0 0 -0.08"/>
  </joint>
  <joint name="rail" type="prismatic">
    <parent link="torso"/>
    <child link="slider"/>
    <origin xyz="0.1 -0.1 0" rpy="0 1.57 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.1" upper="0.2" effort="100" velocity="1"/>
  </joint>
  <joint name="axle" type="continuous">
    <parent link="slider"/>
    <child link="wheel"/>
    <origin xyz="0 0.05 0"/>
    <axis xyz="0 1 0"/>
  </joint>
</robot>
