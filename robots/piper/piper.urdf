<?xml version="1.0" encoding="utf-8"?>
<!-- AgileX PiPER 6-DoF arm with a gripper and an Intel RealSense D435i, for cylrun.

     Kinematics (joint origins, axes, limits) are the upstream numbers verbatim:
     agilexrobotics/piper_ros@ac41fcbcdda598f01b51cf6175ed9a24d0dacadc
     src/piper_description/urdf/piper_no_gripper_description.urdf (MIT, see LICENSE.piper_ros.MIT),
     SDK zero convention dh_is_offset=1, with joint1's upper limit corrected 2.168 -> 2.618 (as the
     SDK, the Gazebo xacro and piper-planner use).

     Collision geometry is ours: boxes and capsules fitted to the link-frame bounding boxes of
     the upstream STL meshes (no meshes are shipped). The gripper fingers are modelled open and
     fixed (prismatic finger joints are not on the inspection chain). The camera body is a
     90 x 25 x 25 mm box behind the gripper, looking along link6 +z; camera_color_optical_frame
     is its optical frame (z forward, x right, y down), the same pose as the platforms'
     tip_from_camera. Inertials are omitted: cylrun does kinematics only. -->
<robot name="piper">
  <link name="base_link">
    <collision name="base">
      <origin xyz="-0.00925 0 0.043" rpy="0 0 0"/>
      <geometry><box size="0.0985 0.08 0.086"/></geometry>
    </collision>
  </link>

  <link name="link1">
    <collision name="shoulder">
      <origin xyz="0.00005 0.00205 -0.0065" rpy="0 0 0"/>
      <geometry><box size="0.0719 0.0775 0.073"/></geometry>
    </collision>
  </link>
  <joint name="joint1" type="revolute">
    <origin xyz="0 0 0.123" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="link1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.618" upper="2.618" effort="100" velocity="5"/>
  </joint>

  <!-- link2's bounding box (x -0.0315..0.3165, y -0.0648..0.0317, z ±0.0485) is split by
       structure: the shoulder and elbow housings around the joint axes, the beam between them
       (its deep section, down to y = -0.0648, only away from the shoulder: at the rest posture
       the shoulder end sits just above the base). -->
  <link name="link2">
    <collision name="shoulder_housing">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.032" length="0.097"/></geometry>
    </collision>
    <collision name="upper_arm_root">
      <origin xyz="0.06 0 0" rpy="0 0 0"/>
      <geometry><box size="0.08 0.06 0.06"/></geometry>
    </collision>
    <collision name="upper_arm_beam">
      <origin xyz="0.1725 -0.01655 0" rpy="0 0 0"/>
      <geometry><box size="0.165 0.0965 0.06"/></geometry>
    </collision>
    <collision name="elbow_housing">
      <origin xyz="0.28503 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0315" length="0.097"/></geometry>
    </collision>
  </link>
  <joint name="joint2" type="revolute">
    <origin xyz="0 0 0" rpy="1.5708 -0.1359 -3.1416"/>
    <parent link="link1"/>
    <child link="link2"/>
    <axis xyz="0 0 1"/>
    <limit lower="0" upper="3.14" effort="100" velocity="5"/>
  </joint>

  <!-- link3's bounding box (x -0.0561..0.0299, y -0.2148..0.03, z -0.04..0.0408): the forearm
       body, then the narrower wrist connector that enters link4 (SDK limits keep joint5 clear
       of it). -->
  <link name="link3">
    <collision name="forearm">
      <origin xyz="-0.0131 -0.081 0.0004" rpy="-1.5707963267948966 0 0"/>
      <geometry><capsule radius="0.042" length="0.138"/></geometry>
    </collision>
    <collision name="wrist_connector">
      <origin xyz="-0.0131 -0.1675 0.0004" rpy="-1.5707963267948966 0 0"/>
      <geometry><capsule radius="0.03" length="0.035"/></geometry>
    </collision>
  </link>
  <joint name="joint3" type="revolute">
    <origin xyz="0.28503 0 0" rpy="0 0 -1.7939"/>
    <parent link="link2"/>
    <child link="link3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967" upper="0" effort="100" velocity="5"/>
  </joint>

  <link name="link4">
    <collision name="wrist1">
      <origin xyz="-0.00155 0.00205 -0.0038" rpy="0 0 0"/>
      <geometry><box size="0.0627 0.0611 0.0644"/></geometry>
    </collision>
  </link>
  <joint name="joint4" type="revolute">
    <origin xyz="-0.021984 -0.25075 0" rpy="1.5708 0 0"/>
    <parent link="link3"/>
    <child link="link4"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.745" upper="1.745" effort="100" velocity="5"/>
  </joint>

  <!-- link5's bounding box (x ±0.03, y -0.09..0.0235, z -0.0324..0.0285): the housing around
       joint5's axis, then the arm toward the flange. -->
  <link name="link5">
    <collision name="wrist2_housing">
      <origin xyz="0 0 -0.00195" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.0609"/></geometry>
    </collision>
    <collision name="wrist2_arm">
      <origin xyz="0 -0.0375 -0.00195" rpy="-1.5707963267948966 0 0"/>
      <geometry><capsule radius="0.03" length="0.045"/></geometry>
    </collision>
  </link>
  <joint name="joint5" type="revolute">
    <origin xyz="0 0 0" rpy="-1.5708 0 0"/>
    <parent link="link4"/>
    <child link="link5"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.22" upper="1.22" effort="100" velocity="5"/>
  </joint>

  <link name="link6">
    <collision name="flange">
      <origin xyz="0 0 -0.002" rpy="0 0 0"/>
      <geometry><cylinder radius="0.0175" length="0.004"/></geometry>
    </collision>
  </link>
  <joint name="joint6" type="revolute">
    <origin xyz="8.8259E-05 -0.091 0" rpy="1.5708 0 0"/>
    <parent link="link5"/>
    <child link="link6"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0944" upper="2.0944" effort="100" velocity="3"/>
  </joint>

  <link name="gripper_base">
    <collision name="gripper_body">
      <origin xyz="-0.00475 0 0.0315" rpy="0 0 0"/>
      <geometry><box size="0.0705 0.145 0.063"/></geometry>
    </collision>
  </link>
  <joint name="link6_to_gripper_base" type="fixed">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="link6"/>
    <child link="gripper_base"/>
  </joint>

  <link name="gripper_fingers">
    <collision name="fingers_open">
      <origin xyz="0 0 0.09755" rpy="0 0 0"/>
      <geometry><box size="0.056 0.123 0.0765"/></geometry>
    </collision>
  </link>
  <joint name="gripper_base_to_fingers" type="fixed">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="gripper_base"/>
    <child link="gripper_fingers"/>
  </joint>

  <link name="camera_link">
    <collision name="d435i">
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.025 0.09 0.025"/></geometry>
    </collision>
  </link>
  <joint name="link6_to_camera" type="fixed">
    <origin xyz="-0.0575 0 0.035" rpy="0 0 0"/>
    <parent link="link6"/>
    <child link="camera_link"/>
  </joint>

  <link name="camera_color_optical_frame"/>
  <joint name="camera_to_optical" type="fixed">
    <origin xyz="0 0 0.0125" rpy="0 0 -1.5707963267948966"/>
    <parent link="camera_link"/>
    <child link="camera_color_optical_frame"/>
  </joint>
</robot>
