convention: urdf
joints:
- axis:
  - 0.0
  - 0.0
  - 1.0
  continuous: 'yes'
  limits:
  - -6.283185307179586
  - 6.283185307179586
  name: joint_1
  rpy:
  - 0.0
  - 0.0
  - 0.0
  type: revolute
  xyz:
  - 0.0
  - 0.0
  - 0.0
- axis:
  - 0.0
  - 0.0
  - 1.0
  limits:
  - -6.283185307179586
  - 6.283185307179586
  name: joint_2
  rpy:
  - 1.5707963267948966
  - 0.0
  - 0.0
  type: revolute
  xyz:
  - 0.0
  - 0.0
  - 0.089159
- axis:
  - 0.0
  - 0.0
  - 1.0
  limits:
  - -6.283185307179586
  - 6.283185307179586
  name: joint_3
  rpy:
  - 0.0
  - 0.0
  - 0.0
  type: revolute
  xyz:
  - -0.425
  - 0.0
  - 0.0
- axis:
  - 0.0
  - 0.0
  - 1.0
  limits:
  - -6.283185307179586
  - 6.283185307179586
  name: joint_4
  rpy:
  - 0.0
  - 0.0
  - 0.0
  type: revolute
  xyz:
  - -0.39225
  - 0.0
  - 0.0
- axis:
  - 0.0
  - 0.0
  - 1.0
  limits:
  - -6.283185307179586
  - 6.283185307179586
  name: joint_5
  rpy:
  - 1.5707963267948966
  - 0.0
  - 0.0
  type: revolute
  xyz:
  - 0.0
  - 0.0
  - 0.10915
- axis:
  - 0.0
  - 0.0
  - 1.0
  limits:
  - -6.283185307179586
  - 6.283185307179586
  name: joint_6
  rpy:
  - -1.5707963267948966
  - 0.0
  - 0.0
  type: revolute
  xyz:
  - 0.0
  - 0.0
  - 0.09465
name: ur5
tool:
  rpy:
  - 0.0
  - 0.0
  - 0.0
  xyz:
  - 0.0
  - 0.0
  - 0.0823
units:
  angle: rad
  length: m
