# FANUC LR Mate 200iD (7 kg, reach 717 mm): standard DH, mm/deg.
# Source: the joint origins and limits of the ROS-Industrial URDF (ros-industrial/fanuc,
#   fanuc_lrmate200id_support/urdf/lrmate200id_macro.xacro), matching FANUC's data sheet:
#   axis 2 330 mm above the mounting face and 50 mm forward of axis 1, axis 2-3 330 mm,
#   axis 4 35 mm above axis 3, axis 3 to wrist centre 335 mm, wrist centre to flange 80 mm;
#   limits (rad in the URDF) J1 +-2.965, J2 -1.745..2.531, J4 +-3.315, J5 +-2.18, J6 +-6.285,
#   i.e. +-170, -100..+145, +-190, +-125, +-360 deg. The URDF's J3 range (-140..+280 deg) is in
#   FANUC's coupled J2/J3 convention; the DH range of joint 3 below (+-140) is our choice.
# Frame 0 is the URDF base_link (mounting face); FANUC's world frame (the URDF 'base') is 330 mm
#   higher. Frame assignment is our own.
# Axes 2 and 3 are parallel (alpha2 = 0): the standard DH d2 and d3 are redundant (only
#   d2 + d3 is identifiable), which the `full` formulation must handle (issue 11).
# q here is the DH joint angle, not FANUC's coupled J3 (the DH q3 is J3 relative to J2's arm).
# Link transform: A_i = Trans_z(d_i) Rot_z(theta_i + q_i) Trans_x(a_i) Rot_x(alpha_i).
# At q = 0 the upper arm is vertical, the forearm horizontal (+x); flange at (465, 0, 695) mm.
name: fanuc-lrmate200id
convention: dh
units: {length: mm, angle: deg}
joints:
  - {type: revolute, d: 330, theta: 0,   a: 50,  alpha: -90, limits: [-170, 170]}
  - {type: revolute, d: 0,   theta: -90, a: 330, alpha: 0,   limits: [-100, 145]}
  - {type: revolute, d: 0,   theta: 0,   a: 35,  alpha: -90, limits: [-140, 140]}
  - {type: revolute, d: 335, theta: 0,   a: 0,   alpha: 90,  limits: [-190, 190]}
  - {type: revolute, d: 0,   theta: 0,   a: 0,   alpha: -90, limits: [-125, 125]}
  - {type: revolute, d: 80,  theta: 180, a: 0,   alpha: 0,   limits: [-360, 360]}
